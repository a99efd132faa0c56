"""Safety: YAML is read with a safe loader (no tag builds a Python object, nothing is
executed), coefficients in model files are parsed and never evaluated, parameter names are
looked up and never evaluated, and outputs stay inside the chosen output folder."""

from __future__ import annotations

import builtins
import signal
import subprocess
from pathlib import Path

import numpy as np
import pytest
from helpers import assert_error_line, seatopt_exe

import seatopt
from seatopt import ModelError, load_model
from seatopt.cli import main
from seatopt.config.expr import parse_coefficient

CONFIGS = Path(seatopt.__file__).resolve().parent.parent / "configs"
BASE9 = CONFIGS / "experiments" / "base" / "harsha9.yaml"
HARSHA9 = CONFIGS / "models" / "harsha9.yaml"


def snapshot(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def one_error_line(rc: int, out: str, err: str) -> str:
    return assert_error_line(rc, err, out=out)  # in the order of capsys.readouterr()


# ---------------------------------------------------------------------- safe YAML

def tags(marker: Path) -> dict[str, str]:
    cmd = f"touch {marker}"
    return {
        "object-apply-os-system": f"!!python/object/apply:os.system [{cmd!r}]",
        "object-new-os-system": f"!!python/object/new:os.system [{cmd!r}]",
        "object-apply-subprocess": f"!!python/object/apply:subprocess.check_call [[touch, {str(marker)!r}]]",
        "python-name": "!!python/name:os.system",
        "python-module": "!!python/module:os",
        "local-tag": "!custom 1",
    }


TAG_IDS = list(tags(Path("x")))


@pytest.mark.parametrize("tag", TAG_IDS)
@pytest.mark.parametrize("where", ["experiment", "model"])
def test_python_tags_are_rejected_and_not_executed(tag, where, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    marker = tmp_path / "EXECUTED"
    value = tags(marker)[tag]
    exp = tmp_path / "exp.yaml"
    if where == "experiment":
        exp.write_text(f"extends: {BASE9}\nname: {value}\noutput: {tmp_path / 'out'}\n")
        target = "exp.yaml:2:"
    else:
        (tmp_path / "model.yaml").write_text(f"extends: harsha9\nname: m\ndescription: {value}\n")
        exp.write_text(f"extends: {BASE9}\nname: x\noutput: {tmp_path / 'out'}\n"
                       "model: {name: ./model.yaml}\n")
        target = "model.yaml:3:"
    before = snapshot(tmp_path)
    for command in (["validate", str(exp)], ["run", str(exp), "--workers", "1", "--seeds", "1"]):
        msg = one_error_line(main(command), *capsys.readouterr())
        assert target in msg, msg
        assert "tag" in msg
        assert not marker.exists(), "the YAML tag was executed"
        assert snapshot(tmp_path) == before


def test_python_tag_rejected_end_to_end(tmp_path):
    marker = tmp_path / "EXECUTED"
    exp = tmp_path / "exp.yaml"
    exp.write_text(f"extends: {BASE9}\nname: !!python/object/apply:os.system ['touch {marker}']\n"
                   f"output: {tmp_path / 'out'}\n")
    proc = subprocess.run([seatopt_exe(), "validate", str(exp)], cwd=tmp_path, capture_output=True, text=True,
                          timeout=120)
    msg = one_error_line(proc.returncode, proc.stdout, proc.stderr)
    assert "exp.yaml:1:" in msg or "exp.yaml:2:" in msg
    assert not marker.exists()


def run_guarded(argv: list[str]) -> int | str:
    """main(argv), turning any escaping exception into its name (to check a side effect)."""
    try:
        return main(argv)
    except BaseException as exc:  # noqa: BLE001 - the test wants to go on and look
        return type(exc).__name__


def test_python_tag_in_a_set_value_is_not_executed(tmp_path, capsys):
    marker = tmp_path / "EXECUTED"
    exp = tmp_path / "exp.yaml"
    exp.write_text(f"extends: {BASE9}\nname: x\noutput: {tmp_path / 'out'}\n")
    run_guarded(["validate", str(exp), "--set", f"name=!!python/object/apply:os.system ['touch {marker}']"])
    capsys.readouterr()
    assert not marker.exists()


def test_python_tag_in_a_set_value_is_a_user_error(tmp_path, capsys):
    exp = tmp_path / "exp.yaml"
    exp.write_text(f"extends: {BASE9}\nname: x\noutput: {tmp_path / 'out'}\n")
    rc = run_guarded(["validate", str(exp), "--set", "name=!!python/object/apply:os.system ['true']"])
    msg = one_error_line(rc, *capsys.readouterr())
    assert "--set" in msg


def billion_laughs(depth: int) -> str:
    lines = ["a0: &a0 [x, x, x, x, x, x, x, x, x, x]"]
    lines += [f"a{i}: &a{i} [" + ", ".join([f"*a{i - 1}"] * 10) + "]" for i in range(1, depth + 1)]
    return "\n".join(lines) + "\nname: bomb\n"


class Alarm(Exception):  # noqa: N818 - a timer signal, not an error
    pass


def test_yaml_alias_bomb_is_rejected_quickly(tmp_path, capsys):
    path = tmp_path / "bomb.yaml"
    path.write_text(billion_laughs(6))

    def on_alarm(signum, frame):
        raise Alarm

    old = signal.signal(signal.SIGALRM, on_alarm)
    signal.setitimer(signal.ITIMER_REAL, 2.0)
    try:
        rc = main(["validate", str(path)])
    except Alarm:
        pytest.fail("reading an 8-line YAML file took more than 2 s")
    finally:
        signal.setitimer(signal.ITIMER_REAL, 0)
        signal.signal(signal.SIGALRM, old)
    one_error_line(rc, *capsys.readouterr())


# ---------------------------------------------------------------------- no evaluation

CODE = [
    "__import__('os').system('touch EXECUTED')",
    "eval('1')",
    "exec('x=1')",
    "k1v**2",
    "k1v+",
    "k1v-",
    "(k1v",
    "k1v; import os",
    "lambda: 0",
    "k1v.__class__",
    "[1]",
    "k1v if k1v else 0",
    "open('/etc/passwd')",
    "1e400",
    "k1v/0",
    "k1v*",
    "",
    "   ",
]


@pytest.mark.parametrize("text", CODE, ids=[f"code{i}" for i in range(len(CODE))])
def test_coefficient_strings_with_code_are_rejected(text):
    with pytest.raises(ValueError):
        parse_coefficient(text)


@pytest.mark.parametrize("value", [True, None, [1], {"a": 1}, float("nan"), float("inf")], ids=repr)
def test_coefficients_that_are_not_numbers_or_expressions_are_rejected(value):
    with pytest.raises(ValueError):
        parse_coefficient(value)


@pytest.fixture
def no_eval(monkeypatch):
    """Make eval and exec explode: nothing in loading a model may use them."""

    def boom(*args, **kwargs):
        raise AssertionError("eval/exec called")

    monkeypatch.setattr(builtins, "eval", boom)
    monkeypatch.setattr(builtins, "exec", boom)


@pytest.mark.parametrize("text", CODE[:13], ids=[f"code{i}" for i in range(13)])
def test_model_files_with_code_in_a_coefficient_are_rejected(text, tmp_path, monkeypatch, no_eval):
    monkeypatch.chdir(tmp_path)
    path = tmp_path / "model.yaml"
    path.write_text("extends: harsha9\nname: m\nelements:\n"
                    f"  1v: {{k: {text!r}, c: c1v, delta: {{z1: 1, z0: -1}}}}\n")
    with pytest.raises(ModelError) as info:
        load_model(path)
    assert info.value.field == "elements.1v.k"
    assert info.value.line == 4
    assert not (tmp_path / "EXECUTED").exists()


def test_a_valid_model_loads_and_evaluates_without_eval(no_eval):
    model = load_model("headrest10")
    H = model.frequency_response(np.array([1.0, 5.0]), model.params({"k5h": 8000})).response
    assert np.isfinite(H).all()


@pytest.mark.parametrize("name", ["__import__('os')", "k1v; import os", "__class__", "k1v ", "K1V", "eval"])
def test_parameter_names_are_looked_up_not_evaluated(name, no_eval):
    model = load_model("harsha9")
    with pytest.raises(ModelError, match="unknown parameter"):
        model.frequency_response(np.array([1.0, 2.0]), params={name: 1}).to_pandas()


def test_curves_set_with_code_is_a_user_error(tmp_path, capsys):
    out = tmp_path / "c.parquet"
    rc = main(["curves", "harsha9", "--set", "__import__('os').system('true')=1", "--out", str(out)])
    msg = one_error_line(rc, *capsys.readouterr())
    assert "unknown parameter" in msg
    assert not out.exists()


# ---------------------------------------------------------------------- outputs stay inside

ESCAPES = ["../evil", "a/b", "..", ".", "/tmp/evil", "a\\b", "", " evil", "evil/", "-rf"]


@pytest.mark.parametrize("name", ESCAPES, ids=[f"name{i}" for i in range(len(ESCAPES))])
def test_experiment_names_that_leave_the_output_folder_are_rejected(name, tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    exp = work / "exp.yaml"
    exp.write_text(f"extends: {BASE9}\nname: {name!r}\noutput: {work / 'out'}\n")
    before = snapshot(tmp_path)
    for command in (["validate", str(exp)], ["run", str(exp), "--workers", "1", "--seeds", "1"]):
        msg = one_error_line(main(command), *capsys.readouterr())
        assert "exp.yaml:2:" in msg and " name:" in msg, msg
        assert snapshot(tmp_path) == before


@pytest.mark.parametrize("name", ["../evil", "a/b"])
def test_experiment_names_from_set_that_leave_the_output_folder_are_rejected(name, tmp_path, monkeypatch,
                                                                             capsys):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    exp = work / "exp.yaml"
    exp.write_text(f"extends: {BASE9}\nname: ok\noutput: {work / 'out'}\n")
    before = snapshot(tmp_path)
    rc = main(["run", str(exp), "--workers", "1", "--seeds", "1", "--set", f"name={name}"])
    msg = one_error_line(rc, *capsys.readouterr())
    assert "name" in msg
    assert snapshot(tmp_path) == before


def test_a_run_writes_only_inside_its_run_folder(tmp_path, monkeypatch, capsys):
    work = tmp_path / "work"
    work.mkdir()
    monkeypatch.chdir(work)
    exp = work / "exp.yaml"
    exp.write_text(f"extends: {BASE9}\nname: tidy\noutput: {work / 'out'}\n"
                   "optimizer: {population: 4, max_generations: 2, seeds: [0, 1]}\n")
    before = snapshot(tmp_path)
    assert main(["run", str(exp), "--workers", "1"]) == 0
    capsys.readouterr()
    new = snapshot(tmp_path) - before
    run_dirs = list((work / "out" / "tidy").iterdir())
    assert len(run_dirs) == 1
    prefix = str(run_dirs[0].relative_to(tmp_path))
    assert new - {"work/out", "work/out/tidy", prefix} == {p for p in new if p.startswith(prefix + "/")}
    names = {Path(p).name for p in new if p.startswith(prefix + "/")}
    assert {"optima.parquet", "history.parquet", "curves.parquet", "run.json", "seeds"} <= names
    assert not any(n.startswith(".") for n in names), f"temporary files left behind: {names}"
