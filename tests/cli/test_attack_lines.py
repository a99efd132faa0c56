"""Issue 25 #8: every message stays one stderr line: a quoted YAML key or a file name
holding a newline is escaped, and the nominal-outside-bounds warning is one clean
``seatopt: warning:`` line, printed once (not Python's warning with a source path)."""

from __future__ import annotations

import subprocess

from helpers import assert_error_line, seatopt_exe

from seatopt.cli import main
from seatopt.errors import ConfigError


def test_a_quoted_yaml_key_with_a_newline_is_one_line(tmp_path, capsys):
    f = tmp_path / "k.yaml"
    f.write_text('extends: harsha9_rms_w0.5\n"bad\\nkey": 1\n')
    rc = main(["validate", str(f)])
    assert_error_line(rc, capsys.readouterr().err, "bad\\nkey", "unknown key")


def test_a_file_name_with_a_newline_is_one_line(tmp_path, capsys):
    f = tmp_path / "new\nline.yaml"
    f.write_text("x: [")
    rc = main(["validate", str(f)])
    assert_error_line(rc, capsys.readouterr().err, "new\\nline.yaml", "YAML syntax error")


def test_one_line_escapes_control_characters_only():
    from seatopt.errors import one_line

    assert one_line("naïve ü 2–3 Hz") == "naïve ü 2–3 Hz"
    assert one_line("a\nb\rc\x00d\u2028e") == "a\\nb\\rc\\x00d\\u2028e"
    assert "\n" not in str(ConfigError("x\ny", file="a\nb", field="k\n"))


NOMINAL_OUTSIDE = ("extends: harsha9_rms_w0.5\nname: nb\nvariables:\n"
                   "  k1v: {lower: 1.0, upper: 2.0, integer: false}\n"
                   "optimizer: {max_generations: 2, population: 8, seeds: [0, 1]}\n")


def test_nominal_outside_bounds_is_one_clean_warning_line_once(tmp_path):
    f = tmp_path / "nb.yaml"
    f.write_text(NOMINAL_OUTSIDE)
    p = subprocess.run([seatopt_exe(), "run", f.name, "--out", str(tmp_path / "runs")],
                       capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert p.returncode == 0, p.stderr
    lines = p.stderr.strip().splitlines()
    assert lines == ["seatopt: warning: nb.yaml: variables.k1v: nominal value 16000 lies "
                     "outside the bounds [1, 2]"], lines
    assert ".py:" not in p.stderr and "NominalOutsideBounds" not in p.stderr
