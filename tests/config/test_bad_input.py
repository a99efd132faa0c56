"""Bad input: every user error exits with status 2 and one line naming the file, the field
path, the line (where the YAML parser knows it), what was expected and what was found; no
traceback; nothing written.

Each case writes its bad file(s) into ``tmp_path`` and runs the CLI in-process
(``seatopt.cli.main``) with ``validate`` and/or ``run``; a few run again as real
subprocesses of the console script, end to end.
"""

from __future__ import annotations

import subprocess
from dataclasses import dataclass
from pathlib import Path

import pytest
from helpers import assert_error_line, seatopt_exe

import seatopt
from seatopt.cli import main

CONFIGS = Path(seatopt.__file__).resolve().parent.parent / "configs"
BASE9 = CONFIGS / "experiments" / "base" / "harsha9.yaml"
SEAT_OCC = CONFIGS / "experiments" / "harsha9_rms_w0.5_seat_occupants.yaml"  # constraints, occupants

# Every experiment case starts with these three lines; the case's own text starts on line 4.
HEAD = "extends: {base}\nname: bad\noutput: {out}\n"
SEAT_HEAD = "extends: {seat}\nname: bad\noutput: {out}\n"  # the same, over a base with constraints
MODEL_REF = "model: {name: ./model.yaml}\n"  # line 4: the model file of a model case


@dataclass(frozen=True)
class Case:
    id: str
    body: str  # experiment text after HEAD (the whole file when head=False)
    field: str | None  # the dotted field path the message must name
    line: int | None  # the line the message must give as ``<file>:<line>``
    says: tuple[str, ...] = ()  # what was expected / found, as the message must say it
    model: str | None = None  # text of ./model.yaml, for model-file cases
    files: tuple[tuple[str, str], ...] = ()  # further files: (name, text)
    head: bool = True
    target: str | None = "exp.yaml"  # the file the message must name (basename); None: no file
    config: str = "exp.yaml"  # what is given on the command line
    commands: tuple[str, ...] = ("validate", "run")
    args: tuple[str, ...] = ()
    xfail: str | None = None

    @property
    def marks(self):
        return [pytest.mark.xfail(strict=True, reason=self.xfail)] if self.xfail else []


def model_case(id: str, model: str, field: str | None, line: int | None, says=(), **kw) -> Case:
    return Case(id, MODEL_REF, field, line, says, model=model, target="model.yaml", **kw)


VARIANT = "extends: harsha9\nname: m\n"  # a model variant file; its own text starts on line 3

CASES = [
    # ------------------------------------------------------------------ files and YAML
    Case("yaml-syntax-error", "name: [unclosed\noutput: x\n", None, 2, ("YAML syntax error",), head=False),
    Case("yaml-tab-indent", "optimizer:\n\tpopulation: 4\n", None, 5, ("YAML syntax error",)),
    Case("empty-file", "", None, None, ("empty", "expected a YAML mapping"), head=False),
    Case("only-comments", "# nothing but a comment\n", None, None, ("empty",), head=False),
    Case("not-a-mapping", "- a\n- b\n", None, None, ("mapping", "found list"), head=False),
    Case("directory-as-config", "", None, None, ("is a directory", "expected a YAML file"),
         config="adir", target="adir"),
    Case("missing-config", "", None, None, ("does not exist",), config="missing.yaml", target="missing.yaml"),
    Case("duplicate-top-key", "name: again\n", "name", 4, ("duplicate key", "first written on line 2")),
    # ------------------------------------------------------------------ keys and types
    Case("unknown-key", "nmae: x\n", "nmae", 4, ("unknown key", "allowed here", "name")),
    Case("misspelled-nested-key", "optimizer:\n  populaton: 8\n", "optimizer.populaton", 5,
         ("unknown key", "population")),
    Case("wrong-type-list-for-number", "objective:\n  w1: [0.5]\n  w2: 0.5\n", "objective.w1", 5,
         ("valid number", "found [0.5]")),
    Case("wrong-type-number-for-mapping", "optimizer: 12\n", "optimizer", 4, ("mapping", "found 12")),
    Case("wrong-type-string-for-list", "optimizer: {seeds: '0,1'}\n", "optimizer.seeds", 4,
         ("list", "found '0,1'")),
    Case("wrong-type-bool-for-number", "objective: {w1: true, w2: 0}\n", "objective.w1", 4,
         ("number", "found True")),
    Case("wrong-type-string-for-int", "optimizer: {population: '16'}\n", "optimizer.population", 4,
         ("integer", "found '16'")),
    Case("wrong-type-bool-for-int", "optimizer: {seeds: [true]}\n", "optimizer.seeds.0", 4,
         ("integer", "found True")),
    Case("wrong-type-string-for-number", "objective: {w1: '0.5', w2: 0.5}\n", "objective.w1", 4,
         ("number", "found '0.5'")),
    Case("unknown-enum-value", "optimizer: {engine: fast}\n", "optimizer.engine", 4,
         ("'vectorized'", "'fast'")),
    Case("unknown-aggregate", "objective: {aggregate: mean}\n", "objective.aggregate", 4,
         ("'rms'", "'mean'")),
    # ------------------------------------------------------------------ numbers
    Case("nan-weight", "objective: {w1: .nan, w2: 0.5}\n", "objective.w1", 4, ("finite", "nan")),
    Case("infinite-bound", "variables:\n  k1v: {lower: 1600, upper: .inf}\n", "variables.k1v.upper", 5,
         ("finite", "inf")),
    Case("infinite-parameter-override", "model:\n  name: harsha9\n  parameters: {k21: -.inf}\n",
         "model.parameters.k21", 6, ("finite", "-inf")),
    Case("zero-mass", "model:\n  name: harsha9\n  parameters: {m1: 0}\n", "model.parameters", 6,
         ("m1", "must be > 0", "found 0")),
    Case("negative-mass", "model:\n  name: harsha9\n  parameters: {m2: -3}\n", "model.parameters", 6,
         ("m2", "must be > 0", "found -3")),
    Case("negative-stiffness", "model:\n  name: harsha9\n  parameters: {k21: -3}\n", "model.parameters", 6,
         ("k21", "must be >= 0", "found -3")),
    Case("negative-damping", "model:\n  name: harsha9\n  parameters: {c21: -1}\n", "model.parameters", 6,
         ("c21", "must be >= 0", "found -1")),
    Case("unknown-parameter-override", "model:\n  name: harsha9\n  parameters: {zz: 1}\n", "model.parameters",
         6, ("unknown parameter", "zz", "expected one of")),
    # ------------------------------------------------------------------ variables and bounds
    Case("lower-above-upper", "variables:\n  k1v: {lower: 2000, upper: 1000}\n", "variables.k1v", 5,
         ("lower bound 2000", "below upper bound 1000")),
    Case("lower-equals-upper", "variables:\n  k1v: {lower: 1000, upper: 1000}\n", "variables.k1v", 5,
         ("must be below",)),
    Case("negative-lower-bound",
         "optimizer: {encoding: linear}\nvariables:\n  k1v: {lower: -5, upper: 1000}\n",
         "variables.k1v", 6, (">= 0", "-5")),
    Case("zero-lower-bound-log-encoding", "variables:\n  k1v: {lower: 0, upper: 1000}\n", "variables.k1v", 5,
         ("log encoding", "found 0")),
    Case("no-integer-within-bounds", "variables:\n  k1v: {lower: 1.2, upper: 1.8}\n", "variables.k1v", 5,
         ("no integer",)),
    Case("bounds-and-scale", "variables:\n  k1v: {scale: [0.5, 2]}\n", "variables.k1v", 5, ("not both",)),
    Case("variable-not-in-model", "variables:\n  kzz: {lower: 1, upper: 1000}\n", "variables.kzz", 5,
         ("not a parameter of model 'harsha9'", "expected one of", "k1v")),
    Case("duplicate-variable", "variables:\n  k1v: {lower: 1, upper: 1000}\n  k1v: {lower: 2, upper: 1000}\n",
         "variables.k1v", 6, ("duplicate key 'k1v'", "first written on line 5")),
    # ------------------------------------------------------------------ objective
    Case("negative-weight", "objective:\n  w1: -0.5\n  w2: 1.5\n", "objective.w1", 5,
         ("greater than or equal to 0", "found -0.5")),
    Case("weights-not-summing-to-1", "objective:\n  w1: 0.5\n  w2: 0.6\n", "objective", 4,
         ("w1 + w2 must be 1", "1.1")),
    Case("band-outside-grid", "objective:\n  bands:\n    vertical: {output: sth, fmin: 4, fmax: 30}\n",
         "objective", 4, ("bands.vertical", "outside the grid")),
    Case("band-without-grid-point",
         "objective:\n  grid: {fmin: 0.5, fmax: 20, df: 1.0}\n  bands:\n"
         "    horizontal: {output: sth_x, fmin: 1.1, fmax: 1.2}\n",
         "objective.bands.horizontal", 7, ("holds no point of the grid",)),
    Case("band-fmin-above-fmax", "objective:\n  bands:\n    vertical: {output: sth, fmin: 8, fmax: 4}\n",
         "objective.bands.vertical", 6, ("fmin 8.0 must be below fmax 4.0",)),
    Case("band-fmin-equals-fmax", "objective:\n  bands:\n    vertical: {output: sth, fmin: 4, fmax: 4}\n",
         "objective.bands.vertical", 6, ("must be below",)),
    Case("grid-fmin-above-fmax", "objective:\n  grid: {fmin: 20, fmax: 0.5}\n", "objective.grid", 5,
         ("fmin 20.0 must be below fmax 0.5",)),
    Case("grid-step-zero", "objective:\n  grid: {df: 0}\n", "objective.grid.df", 5,
         ("greater than 0", "found 0")),
    Case("band-unknown-output", "objective:\n  bands:\n    vertical: {output: sth_z, fmin: 4, fmax: 8}\n",
         "objective.bands.vertical.output", 6, ("no output 'sth_z'", "expected one of sth, sth_x")),
    Case("band-unknown-direction", "objective:\n  bands:\n    lateral: {output: sth, fmin: 4, fmax: 8}\n",
         "objective.bands.lateral", 6, ("'horizontal' or 'vertical'", "'lateral'")),
    # ------------------------------------------------------------------ model reference
    Case("unknown-model-name", "model: {name: harsha99}\n", "model.name", 4,
         ("unknown model name 'harsha99'", "expected one of", "harsha9")),
    Case("missing-model-file", "model: {name: ./nothere.yaml}\n", "model.name", 4, ("nothere.yaml",)),
    # ------------------------------------------------------------------ optimizer
    Case("population-below-2", "optimizer: {population: 1}\n", "optimizer.population", 4,
         ("greater than or equal to 2", "found 1")),
    Case("zero-generations", "optimizer: {max_generations: 0}\n", "optimizer.max_generations", 4,
         ("greater than or equal to 1", "found 0")),
    Case("no-seeds", "optimizer: {seeds: []}\n", "optimizer.seeds", 4, ("at least 1 item", "found []")),
    Case("duplicate-seeds", "optimizer: {seeds: [1, 1]}\n", "optimizer.seeds", 4, ("distinct",)),
    Case("negative-seed", "optimizer: {seeds: [-1]}\n", "optimizer.seeds", 4, (">= 0",)),
    Case("islands-too-small", "optimizer: {population: 16, islands: {count: 10}}\n",
         "optimizer.islands.count", 4, ("fewer than 2 individuals per island",)),
    # ------------------------------------------------------------------ optimizer config (issue 20)
    Case("optimizer-old-flat-name", "optimizer:\n  population: 20\n  polish_method: cma\n",
         "optimizer.polish_method", 6, ("moved to optimizer.polish.method",)),
    Case("optimizer-old-flat-number", "optimizer: {polish: 0}\n", "optimizer.polish", 4,
         ("moved to optimizer.polish.budget", "mapping of method, budget, share")),
    Case("optimizer-old-flat-flag", "optimizer: {decompose: false}\n", "optimizer.decompose", 4,
         ("moved to optimizer.decompose.enabled",)),
    Case("optimizer-old-niche-name", "optimizer: {niche_radius: 0.2}\n", "optimizer.niche_radius", 4,
         ("moved to optimizer.niching.radius",)),
    Case("optimizer-removed-field", "optimizer: {elite_count: 3}\n", "optimizer.elite_count", 4,
         ("removed", "no effect")),
    Case("optimizer-unknown-algorithm", "optimizer: {algorithm: cmaes}\n", "optimizer.algorithm", 4,
         ("unknown algorithm 'cmaes'", "known: ga, nsga2")),
    Case("optimizer-field-of-another-algorithm", "optimizer: {algorithm: nsga2, stall_generations: 5}\n",
         "optimizer.stall_generations", 4, ("applies to algorithm ga only, not nsga2",)),
    Case("optimizer-nested-typo", "optimizer: {polish: {metod: cma}}\n", "optimizer.polish.metod", 4,
         ("unknown key", "allowed here: budget, method, share")),
    Case("optimizer-unknown-polisher", "optimizer: {polish: {method: nelder-mead}}\n",
         "optimizer.polish.method", 4, ("'compass', 'orthogonal' or 'cma'", "found 'nelder-mead'")),
    # ------------------------------------------------------------------ extends
    Case("extends-cycle", "extends: exp.yaml\nname: loop\n", "extends", None, ("cycle",), head=False),
    Case("extends-not-a-string", "extends: 3\nname: x\n", "extends", 1,
         ("names an experiment file", "found 3"), head=False),
    Case("extends-missing-file", "extends: nothere.yaml\nname: x\n", "extends", 1, ("nothere.yaml",),
         head=False),
    Case("error-in-extended-file", "extends: mybase.yaml\nname: child\n", "optimizer.population", 3,
         ("greater than or equal to 2",), head=False, target="mybase.yaml",
         files=(("mybase.yaml", "extends: {base}\nname: mybase\noptimizer: {population: 1}\n"),)),
    # ------------------------------------------------------------------ remove: inherited entries
    Case("extends-empty-mapping-changes-nothing", SEAT_HEAD + "constraints: {}\n", "constraints", 4,
         ("an empty mapping here keeps everything the base has",
          "remove: {constraints: [sag, torso_braking]}"), head=False),
    Case("extends-null-is-not-a-removal", SEAT_HEAD + "occupants: null\n", "occupants", 4,
         ("remove: {occupants: [female_5th, male_50th, male_95th]}",), head=False),
    Case("remove-a-name-the-base-has-not", SEAT_HEAD + "remove: {constraints: [sag, travel]}\n",
         "remove.constraints.1", 4, ("cannot remove 'travel'", "it has: sag, torso_braking"), head=False),
    Case("remove-an-unknown-section", SEAT_HEAD + "remove:\n  constraint: [sag]\n", "remove.constraint",
         5, ("one of variables, outputs, load_cases, constraints, occupants, objective.terms",), head=False),
    Case("remove-not-a-list", SEAT_HEAD + "remove: {occupants: male_50th}\n", "remove.occupants", 4,
         ("not a list of entry names", "'male_50th'"), head=False),
    Case("remove-and-write-the-same-entry",
         SEAT_HEAD + "remove: {load_cases: [gravity]}\nload_cases:\n  gravity: {gravity: 9.8}\n",
         "remove.load_cases.0", 4, ("both removed and written",), head=False),
    Case("remove-a-term-of-the-shorthand", "remove: {objective.terms: [rms_sth]}\n",
         "remove.objective.terms.0", 4, ("cannot remove 'rms_sth'", "w1/w2/bands"),),
    Case("remove-without-extends", "name: x\nremove: {constraints: [sag]}\n", "remove", 2,
         ("'remove' needs 'extends'",), head=False),
    Case("remove-a-load-case-a-constraint-uses", SEAT_HEAD + "remove: {load_cases: [gravity]}\n",
         "constraints.sag.load", None, ("no load case 'gravity'", "defined in load_cases: braking"),
         head=False, target="harsha9_rms_w0.5_seat.yaml"),
    # ------------------------------------------------------------------ command line
    Case("set-not-a-number", "", "objective.w1", None, ("valid number", "'abc'"),
         args=("--set", "objective.w1=abc")),
    Case("set-unknown-field", "", "nosuch", None, ("unknown key",), args=("--set", "nosuch=1")),
    Case("set-yaml-syntax-error", "", "--set", None, ("objective.w1",), target=None,
         args=("--set", "objective.w1=[unclosed")),
    Case("seeds-option-not-a-number", "", "--seeds", None, ("'x'",), target=None, commands=("run",),
         args=("--seeds", "x")),
    Case("output-folder-not-writable",
         "extends: {base}\nname: bad\noptimizer: {seeds: [0]}\noutput: {tmp}/afile/sub\n", "output", 4,
         ("cannot be written",), head=False, commands=("run",)),
    # ------------------------------------------------------------------ model files
    model_case("model-undefined-dof", VARIANT + "elements:\n  1v: {k: k1v, c: c1v, delta: {z9: 1, z0: -1}}\n",
               "elements.1v.delta.z9", 4, ("'z9' is not a defined DOF or input", "defined:")),
    model_case("model-undefined-input", VARIANT + "outputs:\n  sth: {response: {z5: 1}, input: y0}\n",
               "outputs.sth.input", 4, ("'y0' is not a defined input", "defined:")),
    model_case("model-undefined-parameter",
               VARIANT + "elements:\n  1v: {k: k1vv, c: c1v, delta: {z1: 1, z0: -1}}\n",
               "elements.1v.k", 4, ("undefined parameter", "k1vv")),
    model_case("model-inertia-on-undefined-dof",
               VARIANT + "inertia:\n  m1_z: {coefficient: m1, of: {q1: 1}}\n",
               "inertia.m1_z.of.q1", 4, ("'q1' is not a defined DOF",)),
    model_case("model-singular-mass-matrix", VARIANT + "remove: {inertia: [m1_z]}\n", "inertia", None,
               ("singular mass matrix", "z1")),
    model_case("model-mass-matrix-not-positive-definite",
               VARIANT + "inertia:\n  m1_z: {coefficient: m1, of: {z1: 1, z2: 1}}\n"
               "  m2_z: {coefficient: m1, of: {z1: 1, z2: 1}}\n",
               "inertia", None, ("not positive definite",)),
    model_case("model-zero-mass", VARIANT + "parameters:\n  m1: 0\n", "parameters.m1", 4,
               ("must be > 0", "found 0")),
    model_case("model-negative-stiffness", VARIANT + "parameters:\n  k21: {value: -1, kind: stiffness}\n",
               "parameters.k21", 4, ("must be >= 0", "found -1")),
    model_case("model-nan-parameter", VARIANT + "parameters:\n  m1: .nan\n", "parameters.m1.value", 4,
               ("finite", "nan")),
    model_case("model-unknown-key", VARIANT + "element: {}\n", "element", 3, ("unknown key", "elements")),
    model_case("model-yaml-syntax-error", VARIANT + "parameters: {m1: 3\n", None, 4, ("YAML syntax error",)),
    model_case("model-duplicate-key", VARIANT + "parameters:\n  m1: 3\n  m1: 4\n", "parameters.m1", 5,
               ("duplicate key 'm1'", "first written on line 4")),
    model_case("model-extends-unknown", "extends: harsha99\nname: m\n", "extends", 1,
               ("unknown model name 'harsha99'",)),
    model_case("model-remove-missing-entry", VARIANT + "remove: {elements: [nope]}\n", "remove.elements.0", 3,
               ("cannot remove 'nope'",)),
    model_case("model-unknown-parameter-kind", VARIANT + "parameters:\n  kx: {value: 1, kind: spring}\n",
               "parameters.kx.kind", 4, ("'stiffness'", "'spring'")),
    model_case("model-name-clash", VARIANT + "parameters:\n  z1: {value: 1, kind: mass}\n",
               "parameters.z1", 4, ("used in both dofs and parameters",)),
    model_case("model-empty-section-changes-nothing", VARIANT + "elements: {}\n", "elements", 3,
               ("an empty mapping here keeps everything", "remove: {elements: [1v, 1h, 2v, 2h, ...]}")),
    model_case("model-element-moves-no-dof", VARIANT + "elements:\n  zz: {k: k1v, delta: {z0: 1}}\n",
               "elements.zz.delta", 4, ("moves no DOF",)),
]


def fill(text: str, tmp_path: Path) -> str:
    """Put the absolute paths into a case's text ({base}, {seat}, {out}, {tmp})."""
    for key, value in {"base": BASE9, "seat": SEAT_OCC, "out": tmp_path / "out", "tmp": tmp_path}.items():
        text = text.replace("{" + key + "}", str(value))
    return text


def write_case(case: Case, tmp_path: Path) -> list[str]:
    """Write the case's files into tmp_path; return the command-line config argument."""
    (tmp_path / "afile").write_text("a file where a folder is expected\n")
    (tmp_path / "adir").mkdir()
    if case.config == "exp.yaml":
        (tmp_path / "exp.yaml").write_text(fill((HEAD if case.head else "") + case.body, tmp_path))
    if case.model is not None:
        (tmp_path / "model.yaml").write_text(case.model)
    for name, body in case.files:
        (tmp_path / name).write_text(fill(body, tmp_path))
    return [str(tmp_path / case.config)]


def command_line(command: str, config: list[str], case: Case) -> list[str]:
    argv = [command, *config]
    if command == "run":
        argv += ["--workers", "1", "--seeds", "1"]  # seed 0 only, should a bad file slip through
    return argv + list(case.args)


def snapshot(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


def check_message(case: Case, rc: int, out: str, err: str) -> str:
    msg = assert_error_line(rc, err, out=out)
    if case.target is not None:
        assert case.target in msg, f"the message does not name {case.target}: {msg}"
    if case.line is not None:
        assert f"{case.target}:{case.line}:" in msg, f"the message does not give line {case.line}: {msg}"
    if case.field is not None:
        assert f" {case.field}" in msg, f"the message does not name the field {case.field}: {msg}"
    for text in case.says:
        assert text in msg, f"the message does not say {text!r}: {msg}"
    return msg


@pytest.mark.filterwarnings("ignore::seatopt.design.experiment.NominalOutsideBounds")
@pytest.mark.parametrize("case", [pytest.param(c, id=c.id, marks=c.marks) for c in CASES])
def test_bad_input_in_process(case: Case, tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)  # a relative `runs/` would land here, and be seen
    config = write_case(case, tmp_path)
    for command in case.commands:
        before = snapshot(tmp_path)
        rc = main(command_line(command, config, case))
        out, err = capsys.readouterr()
        check_message(case, rc, out, err)
        assert snapshot(tmp_path) == before, f"`{command}` wrote files"
        assert not (tmp_path / "out").exists()


def test_there_are_at_least_30_distinct_cases():
    ids = [c.id for c in CASES]
    assert len(set(ids)) == len(ids)
    assert len(ids) >= 30
    assert len({(c.body, c.model, c.args, c.files, c.config) for c in CASES}) == len(CASES)


# Six cases end to end, through the console script, one command each.
SUBPROCESS = {"yaml-syntax-error": "validate", "unknown-key": "run", "negative-mass": "run",
              "model-undefined-dof": "validate", "missing-config": "run",
              "extends-empty-mapping-changes-nothing": "run"}


@pytest.mark.parametrize("case", [c for c in CASES if c.id in SUBPROCESS], ids=lambda c: c.id)
def test_bad_input_subprocess(case: Case, tmp_path):
    config = write_case(case, tmp_path)
    before = snapshot(tmp_path)
    proc = subprocess.run([seatopt_exe(), *command_line(SUBPROCESS[case.id], config, case)], cwd=tmp_path,
                          capture_output=True, text=True, timeout=120)
    check_message(case, proc.returncode, proc.stdout, proc.stderr)
    assert proc.stdout == ""
    assert snapshot(tmp_path) == before


def test_nothing_written_when_a_later_job_is_bad(tmp_path, monkeypatch, capsys):
    monkeypatch.chdir(tmp_path)
    (tmp_path / "afile").write_text("a file where a folder is expected\n")
    good, bad = tmp_path / "good.yaml", tmp_path / "bad.yaml"
    good.write_text(f"extends: {BASE9}\nname: good\noutput: {tmp_path / 'out'}\n"
                    "optimizer: {population: 4, max_generations: 2, seeds: [0]}\n")
    bad.write_text(f"extends: {BASE9}\nname: bad\noutput: {tmp_path / 'afile' / 'sub'}\n")
    before = snapshot(tmp_path)
    rc = main(["run", str(good), str(bad), "--workers", "1"])
    out, err = capsys.readouterr()
    assert rc == 2 and "cannot be written" in err and "Traceback" not in err
    assert snapshot(tmp_path) == before, sorted(snapshot(tmp_path) - before)


# ---------------------------------------------------------------------- a warning, not an error

NOMINAL_OUTSIDE = "variables:\n  k1v: {lower: 20000, upper: 30000}\n"


def test_nominal_outside_bounds_is_a_warning_in_validate(tmp_path, capsys):
    exp = tmp_path / "exp.yaml"
    exp.write_text(fill(HEAD, tmp_path) + NOMINAL_OUTSIDE)
    assert main(["validate", str(exp)]) == 0
    out, err = capsys.readouterr()
    warning = [line for line in out.splitlines() if line.startswith("warning: ")]
    assert len(warning) == 1, out
    assert "variables.k1v" in warning[0] and "16000" in warning[0] and "outside the bounds" in warning[0]
    assert "valid experiment 'bad'" in out
    assert "k1v    [20000, 30000]" in out
    assert "error" not in err


def test_nominal_outside_bounds_warns_from_the_api(tmp_path):
    from seatopt.design.experiment import NominalOutsideBounds, load_experiment

    exp = tmp_path / "exp.yaml"
    exp.write_text(fill(HEAD, tmp_path) + NOMINAL_OUTSIDE)
    with pytest.warns(NominalOutsideBounds, match="k1v"):
        resolved = load_experiment(exp)
    assert resolved.lower[resolved.names.index("k1v")] == 20000


def test_nominal_outside_bounds_does_not_stop_a_run(tmp_path, capsys):
    exp = tmp_path / "exp.yaml"
    exp.write_text(fill(HEAD, tmp_path) + NOMINAL_OUTSIDE
                   + "optimizer: {population: 4, max_generations: 2, seeds: [0]}\n")
    assert main(["run", str(exp), "--workers", "1"]) == 0
    notices = [x for x in capsys.readouterr().err.splitlines() if "outside the bounds" in x]
    assert len(notices) == 1 and notices[0].startswith("seatopt: warning: "), notices
    assert len(list((tmp_path / "out" / "bad").glob("*/optima.parquet"))) == 1


def test_validate_refuses_an_output_folder_that_run_would_refuse(tmp_path, capsys):
    """`validate` checks the output folder as `run` does, and creates nothing."""
    blocker = tmp_path / "afile"
    blocker.write_text("not a folder")
    configs = Path(seatopt.__file__).resolve().parent.parent / "configs"
    base = configs / "experiments" / "base" / "harsha9.yaml"
    exp = tmp_path / "exp.yaml"
    exp.write_text(f"extends: {base}\nname: blocked\noutput: {blocker}/sub\n")
    rc = main(["validate", str(exp)])
    assert_error_line(rc, capsys.readouterr().err, "exp.yaml:3: output", "is a file")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["afile", "exp.yaml"]
