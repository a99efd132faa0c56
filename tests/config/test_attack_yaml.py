"""Attack suite, hostile YAML: every hostile or broken file gives exit status 2 with one
line naming the file, quickly (a 2 s alarm), without a traceback or a hang; YAML 1.2
numbers are numbers.

Each case is tried as an experiment file (``seatopt validate``) and as a model file
(``seatopt describe``), in-process.
"""

from __future__ import annotations

import os
import socket
from pathlib import Path

import pytest
from helpers import assert_error_line, run_quickly

import seatopt
from seatopt.config.yamlio import dump_yaml, parse_yaml
from seatopt.errors import ConfigError

ROOT = Path(seatopt.__file__).resolve().parent.parent
BASE9 = ROOT / "configs" / "experiments" / "base" / "harsha9.yaml"
MODEL9 = ROOT / "configs" / "models" / "harsha9.yaml"




def one_line(rc: int, capsys, name: str | None = None) -> str:
    out, err = capsys.readouterr()
    return assert_error_line(rc, err, *([name] if name else []), out=out)


def experiment(body: str) -> str:
    return f"extends: {BASE9}\nname: hostile\n" + body


def model(body: str) -> str:
    return "extends: harsha9\nname: hostile\n" + body


# (id, bytes of the file after the common head, words expected in the message)
HOSTILE: list[tuple[str, bytes, str]] = [
    ("nul-in-value", b"description: a\x00b\n", "U+0000"),
    ("nul-in-key", b"desc\x00ription: x\n", "U+0000"),
    ("bell", b"description: \x07\n", "U+0007"),
    ("escape-sequence", b"description: \x1b[2J\x1b[31mred\n", "U+001B"),
    ("delete", b"description: \x7f\n", "U+007F"),
    ("c1-control", "description: \u0090\n".encode(), "U+0090"),
    ("noncharacter", "description: \ufffe\n".encode(), "U+FFFE"),
    ("invalid-utf8", b"description: \xff\xfe\xfa\n", "not UTF-8"),
    ("latin1", b"description: caf\xe9\n", "not UTF-8"),
    ("complex-key-seq", b"? [a, b]\n: 1\n", "key must be plain text"),
    ("complex-key-map", b"? {a: 1}\n: 2\n", "key must be plain text"),
    ("flow-complex-key", b"{[1, 2]: 3}: 4\n", "key must be plain text"),
    ("nested-complex-key", b"optimizer: {[1]: 2}\n", "key must be plain text"),
    ("int-key", b"1: x\n", "key must be plain text"),
    ("bool-key", b"true: x\n", "key must be plain text"),
    ("null-key", b"~: x\n", "key must be plain text"),
    ("empty-key", b"?\n: x\n", "key must be plain text"),
    ("float-key", b"1.5e3: x\n", "key must be plain text"),
    ("deep-flow-list", b"description: " + b"[" * 5000 + b"]" * 5000 + b"\n", "nested deeper"),
    ("deep-flow-map", b"description: " + b"{a: " * 3000 + b"1" + b"}" * 3000 + b"\n", "nested deeper"),
    ("deep-block", b"".join(b"  " * i + b"k%d:\n" % i for i in range(60)) + b"  " * 60 + b"v: 1\n",
     "nested deeper"),
    ("just-too-deep", b"description: " + b"[" * 40 + b"]" * 40 + b"\n", "nested deeper"),
    ("merge-key", b"<<: {description: merged}\n", ""),
    ("binary-tag", b"description: !!binary aGVsbG8=\n", "tag"),
    ("timestamp-tag", b"description: !!timestamp 2001-12-14\n", "tag"),
    ("set-tag", b"description: !!set {a, b}\n", "tag"),
    ("omap-tag", b"description: !!omap [a: 1]\n", "tag"),
    ("pairs-tag", b"description: !!pairs [a: 1]\n", "tag"),
    ("local-tag", b"description: !local x\n", "tag"),
    ("python-tag", b"description: !!python/object/apply:os.getcwd []\n", "tag"),
    ("verbatim-tag", b"description: !<tag:example.com,2000:x> y\n", "tag"),
    ("alias-list", b"a: &x [1, 2]\nb: *x\n", "aliases"),
    ("alias-bomb", b"a: &a [x, x, x, x, x, x, x, x, x]\nb: &b [*a, *a, *a, *a, *a, *a, *a, *a]\n"
     b"c: &c [*b, *b, *b, *b, *b, *b, *b, *b]\nd: [*c, *c, *c, *c, *c, *c, *c, *c]\n", "aliases"),
    ("two-documents", b"description: x\n---\ndescription: y\n", "YAML"),
    ("unterminated-quote", b"description: 'abc\n", "YAML syntax error"),
    ("tab-indent", b"optimizer:\n\tpopulation: 10\n", "YAML syntax error"),
    ("bad-indent", b"optimizer:\n  population: 10\n   seeds: [1]\n", "YAML syntax error"),
    ("unclosed-flow", b"optimizer: {population: 10\n", "YAML syntax error"),
    ("duplicate-key", b"name: again\n", "duplicate key"),
    ("huge-int", b"optimizer: {population: " + b"9" * 5000 + b"}\n", "too large"),
    ("int-overflow-seed", b"optimizer: {seeds: [99999999999999999999]}\n", "2**63"),
    ("float-overflow", b"optimizer: {function_tolerance: 1e400}\n", ""),
    ("nan", b"optimizer: {function_tolerance: .nan}\n", ""),
    ("long-key", b"k" * 20000 + b": 1\n", ""),
    # an explicit tag on text that is not of its type (a traceback before)
    ("int-tag-bare-prefix", b"description: !!int 0x\n", "not an integer"),
    ("int-tag-text", b"description: !!int abc\n", "not an integer"),
    ("int-tag-bad-octal", b"description: !!int 0o9\n", "not an integer"),
    ("int-tag-decimal", b"description: !!int 1.5\n", "not an integer"),
    ("float-tag-text", b"description: !!float abc\n", "not a number"),
    ("float-tag-trailing", b"description: !!float 1e5x\n", "not a number"),
]
HOSTILE_IDS = [c[0] for c in HOSTILE]
EXPERIMENT_ONLY = {"int-overflow-seed", "float-overflow", "nan", "nested-complex-key"}


@pytest.mark.parametrize("case", HOSTILE, ids=HOSTILE_IDS)
@pytest.mark.parametrize("kind", ["experiment", "model"])
def test_hostile_file_content(kind, case, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    _, body, words = case
    head = (experiment("") if kind == "experiment" else model("")).encode()
    text = head + body
    if kind == "model" and case[0] in EXPERIMENT_ONLY:
        words = ""  # a model file has no optimizer: the unknown key is reported first
    path = tmp_path / f"{kind}.yaml"
    path.write_bytes(text)
    argv = ["validate", str(path)] if kind == "experiment" else ["describe", str(path)]
    line = one_line(run_quickly(argv), capsys, str(path))
    assert words.lower() in line.lower(), line


@pytest.mark.parametrize("case", HOSTILE, ids=HOSTILE_IDS)
def test_hostile_content_in_an_extended_base_names_the_base(case, tmp_path, capsys):
    """The hostile part sits in the base file; the error names the base, not the child."""
    _, body, words = case
    base = tmp_path / "base.yaml"
    base.write_bytes(BASE9.read_bytes() + b"\n" + body)
    child = tmp_path / "child.yaml"
    child.write_text("extends: base.yaml\nname: child\n")
    line = one_line(run_quickly(["validate", str(child)]), capsys)
    assert "base.yaml" in line, line


# --------------------------------------------------------------------------- paths

def _fifo(tmp: Path) -> Path:
    p = tmp / "fifo.yaml"
    os.mkfifo(p)
    return p


def _socket(tmp: Path) -> Path:
    p = tmp / "sock.yaml"
    s = socket.socket(socket.AF_UNIX)
    s.bind(str(p))
    return p


def _loop(tmp: Path) -> Path:
    (tmp / "a.yaml").symlink_to(tmp / "b.yaml")
    (tmp / "b.yaml").symlink_to(tmp / "a.yaml")
    return tmp / "a.yaml"


def _self_loop(tmp: Path) -> Path:
    (tmp / "self.yaml").symlink_to(tmp / "self.yaml")
    return tmp / "self.yaml"


def _dangling(tmp: Path) -> Path:
    (tmp / "dangling.yaml").symlink_to(tmp / "nowhere.yaml")
    return tmp / "dangling.yaml"


def _directory(tmp: Path) -> Path:
    (tmp / "dir.yaml").mkdir()
    return tmp / "dir.yaml"


def _huge(tmp: Path) -> Path:
    p = tmp / "huge.yaml"
    with open(p, "wb") as fh:
        fh.write(b"name: huge\ndescription: '")
        fh.seek(64 * 2**20)  # a 64 MiB sparse file
        fh.write(b"'\n")
    return p


def _long_name(tmp: Path) -> Path:
    return tmp / ("x" * 300 + ".yaml")


def _not_a_dir_parent(tmp: Path) -> Path:
    (tmp / "file").write_text("x")
    return tmp / "file" / "exp.yaml"


PATHS = {
    "fifo": (_fifo, "not a regular file"), "socket": (_socket, "not a regular file"),
    "dev-null": (lambda t: Path("/dev/null"), "not a regular file"),
    "dev-zero": (lambda t: Path("/dev/zero"), "not a regular file"),
    "dev-urandom": (lambda t: Path("/dev/urandom"), "not a regular file"),
    "dev-full": (lambda t: Path("/dev/full"), "not a regular file"),
    "proc-self-mem": (lambda t: Path("/proc/self/mem"), ""),
    "symlink-loop": (_loop, "symlink loop"), "self-symlink": (_self_loop, "symlink loop"),
    "dangling-symlink": (_dangling, ""), "directory": (_directory, "directory"),
    "huge-file": (_huge, "too large"), "name-too-long": (_long_name, ""),
    "parent-is-a-file": (_not_a_dir_parent, ""),
}


@pytest.mark.parametrize("what", list(PATHS))
@pytest.mark.parametrize("role", ["experiment", "model", "extends", "model-name"])
def test_hostile_paths(role, what, tmp_path, capsys):
    make, words = PATHS[what]
    target = make(tmp_path)
    if role == "experiment":
        argv = ["validate", str(target)]
    elif role == "model":
        argv = ["describe", str(target)]
    else:
        exp = tmp_path / "exp.yaml"
        if role == "extends":
            exp.write_text(f"extends: {target}\nname: x\n")
        else:
            exp.write_text(f"extends: {BASE9}\nname: x\nmodel: {{name: {target}}}\n")
        argv = ["validate", str(exp)]
    line = one_line(run_quickly(argv), capsys)
    assert words in line, line


def test_a_nul_byte_in_a_path_argument(capsys):
    one_line(run_quickly(["validate", "exp\x00.yaml"]), capsys)


def test_the_size_limit_can_be_lifted(tmp_path, capsys, monkeypatch):
    p = tmp_path / "big.yaml"
    p.write_text(f"extends: {BASE9}\nname: big\ndescription: '{'x' * 5000}'\n")
    monkeypatch.setenv("SEATOPT_MAX_YAML_BYTES", "1000")
    assert "SEATOPT_MAX_YAML_BYTES" in one_line(run_quickly(["validate", str(p)]), capsys)
    monkeypatch.setenv("SEATOPT_MAX_YAML_BYTES", "100000")
    assert run_quickly(["validate", str(p)]) == 0


def test_a_bad_limit_variable_is_a_user_error(tmp_path, capsys, monkeypatch):
    monkeypatch.setenv("SEATOPT_MAX_YAML_BYTES", "lots")
    assert "SEATOPT_MAX_YAML_BYTES" in one_line(run_quickly(["validate", str(BASE9)]), capsys)


# --------------------------------------------------------------------------- YAML 1.2 numbers

NUMBERS = {"1e-7": 1e-7, "1.6e5": 1.6e5, "1E3": 1000.0, "-2.5e-3": -2.5e-3, "+1e2": 100.0, ".5": 0.5,
           "5.": 5.0, "1_000": "1_000", "010": 10, "0o17": 15, "0x1F": 31, "1e+5": 1e5,
           ".inf": float("inf"), "-.Inf": float("-inf"), "yes": "yes", "no": "no", "on": "on",
           "off": "off", "y": "y", "n": "n", "True": True, "FALSE": False, "~": None, "null": None,
           "2001-12-14": "2001-12-14", "1:30": "1:30", "0b101": "0b101"}


@pytest.mark.parametrize("text", list(NUMBERS))
def test_yaml_1_2_core_scalars(text):
    assert parse_yaml(f"v: {text}")[0] == {"v": NUMBERS[text]}


@pytest.mark.parametrize("value", ["1e-7", "1.0e-7", "1e-07"])
def test_exponent_numbers_in_an_experiment_are_numbers(value, tmp_path, capsys):
    p = tmp_path / "exp.yaml"
    p.write_text(experiment(f"optimizer: {{function_tolerance: {value}}}\n"
                            "variables: {k1v: {lower: 1.6e3, upper: 1.6e5}}\n"
                            f"output: {tmp_path / 'runs'}\n"))
    assert run_quickly(["validate", str(p)]) == 0, capsys.readouterr().err
    out = capsys.readouterr().out
    assert "tol 1e-07" in out and "[1600, 160000]" in out


def test_exponent_numbers_in_a_model_file_are_numbers(tmp_path):
    p = tmp_path / "m.yaml"
    p.write_text(model("parameters:\n  k1v: {value: 1.6e5}\n  c1v: 3.0e2\n"))
    m = seatopt.load_model(p)
    assert m.nominal[m.param_index["k1v"]] == 1.6e5 and m.nominal[m.param_index["c1v"]] == 300.0


@pytest.mark.parametrize("value", ["1e-7", "1.6e5", "yes", "0123", "1234567e89", "9a93110357bb82e4",
                                   "true", "null", "0x1F", ".inf", "", "-"])
def test_dump_yaml_quotes_what_would_read_back_as_another_type(value):
    data = {"s": value, "n": 1e-7}
    assert parse_yaml(dump_yaml(data))[0] == data


@pytest.mark.parametrize("value", ["1e-7", "1.6e5", "2.5e-3"])
def test_set_values_follow_yaml_1_2(value, tmp_path, capsys):
    p = tmp_path / "exp.yaml"
    p.write_text(experiment(f"output: {tmp_path / 'runs'}\n"))
    assert run_quickly(["validate", str(p), "--set", f"optimizer.function_tolerance={value}"]) == 0
    assert f"tol {float(value):g}" in capsys.readouterr().out


def test_parse_yaml_errors_are_config_errors():
    with pytest.raises(ConfigError):
        parse_yaml("a: [")
