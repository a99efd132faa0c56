"""Seat tests on a model: the laboratory procedure of ISO 10326-1 (``seatopt seat-test``).

A seat-test spec (``configs/seat_tests/``, :class:`SeatTestSpec`) names a model (or a design
file) and two tests, simulated in the time domain by the compiled simulator
(:func:`seatopt.model.timedomain.simulate`), so that a seat with end stops and friction is
tested as it is, never linearised:

* **SEAT** for each test person: ``SEAT = a_w(seat surface) / a_w(floor)``, both the
  weighted RMS accelerations (the same frequency weighting, the one the spec names for
  the input's axis) over the simulated run after its warm-up, under the spec's floor input
  (a spectrum table, any input kind a comfort spec accepts, or a record). A test person is
  the model's occupant with its body's segment masses (the spec's ``persons.masses``)
  scaled by ``body_mass / reference_body_mass``. The body masses are the spec's: the
  application standards (ISO 7096, EN 13490, ISO 5007) give them and their tolerances, and
  seatopt does not invent them.
* **The damping test**: the seat loaded by an inert mass (a rig model, the spec's
  ``damping.model``, with the mass parameter set to the spec's mass and the tested design's
  suspension parameters passed by name), the platform moved sinusoidally at the spec's
  displacement amplitude at each frequency of a range around the suspension's resonance.
  At each frequency ``settle`` cycles are simulated and discarded, then ``cycles`` whole
  cycles are measured (``samples_per_cycle`` samples each, so every window holds whole
  cycles); the transmissibility is the ratio of the unweighted RMS accelerations of the
  mass and of the platform over that window. The peak transmissibility is the largest
  value on the frequency grid (as measured, against its limit); its frequency is refined
  by the parabola through that point and its two neighbours (:func:`peak_frequency`; the
  grid's frequency at an end of the grid).

Acceptance limits are the spec's (``limits``: SEAT at most, peak transmissibility at most,
travel peak at most); a value without a limit is reported without a verdict.

Outputs (:func:`write_seat_test`): ``seat_test.parquet`` (one row per reported value, its
unit in a column), ``damping.parquet`` (the transmissibility curve, units in the field
metadata), ``seat_test.md`` (the pass/fail table), ``seat_test.png`` and ``seat_test.json``,
in ``runs/seat_test/<spec>/<content hash>``: the hash of everything that determines the
numbers (the spec, its input file's content, the models, the design, the code).
"""

from __future__ import annotations

import math
from collections.abc import Collection, Iterator
from contextlib import contextmanager, nullcontext
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd
from pydantic import Field, model_validator

from seatopt.comfort.history import InputHistory
from seatopt.comfort.inputs import check_steps, input_history
from seatopt.comfort.terms import TimeOptions
from seatopt.comfort.weighting import WEIGHTINGS
from seatopt.config import paths
from seatopt.config.base import Strict, folder_name, validate
from seatopt.config.modelspec import Coef, ParameterKind
from seatopt.config.yamlio import Lines, load_yaml, locate
from seatopt.design.experiment import mass_parameters
from seatopt.design.export import resolve_design
from seatopt.errors import ConfigError, ModelError, SeatoptError
from seatopt.io import config_hash, file_problem, provenance, write_json, write_parquet, write_text
from seatopt.model.core import Model, load_model
from seatopt.model.timedomain import Channel, simulate

MAX_FREQUENCIES = 1000  # points of a damping-test sweep
OUTPUTS = ("seat_test.parquet", "damping.parquet", "seat_test.md", "seat_test.json", "seat_test.png")


class Point(Strict):
    """Where an acceleration is taken: a model output or a combination of coordinates."""

    output: str | None = None
    of: dict[str, Coef] | None = None

    @model_validator(mode="after")
    def _one(self) -> Point:
        if (self.output is None) == (self.of is None):
            raise ValueError("give exactly one of output (a model output) and of (a combination)")
        return self

    def where(self) -> dict[str, Any]:
        """Return the :class:`~seatopt.model.timedomain.Channel` keyword naming this point."""
        return {"output": self.output} if self.output is not None else {"of": dict(self.of or {})}


class TestPerson(Strict):
    """One test person: a body mass [kg]."""

    body_mass: float = Field(gt=0, description="[kg] the test person's body mass")
    description: str = ""


class Persons(Strict):
    """The test persons, as body masses of the model's occupant."""

    reference_body_mass: float = Field(gt=0, description="[kg] the body mass the model's "
                                       "nominal segment masses stand for")
    masses: list[str] = Field(min_length=1, description="the occupant's mass parameters "
                              "body_mass scales (not the seat's own masses)")
    members: dict[str, TestPerson] = Field(min_length=1)
    source: str = Field(default="", description="where the body masses come from")


class SeatRun(TimeOptions):
    """The SEAT test's floor input (``spectrum``: any input kind) and its time settings."""


class Frequencies(Strict):
    """A frequency grid ``start, start + step, ..., stop`` [Hz]."""

    start: float = Field(gt=0, description="[Hz]")
    stop: float = Field(gt=0, description="[Hz]")
    step: float = Field(gt=0, description="[Hz]")

    @model_validator(mode="after")
    def _order(self) -> Frequencies:
        if self.stop <= self.start:
            raise ValueError("stop must be greater than start")
        if (self.stop - self.start) / self.step + 1 > MAX_FREQUENCIES:
            raise ValueError(f"the grid has more than {MAX_FREQUENCIES} frequencies; take a larger step")
        return self

    def values(self) -> np.ndarray:
        """Return the grid [Hz] (stop included when it lies on it)."""
        n = int(math.floor((self.stop - self.start) / self.step + 1e-9)) + 1
        return self.start + self.step * np.arange(n)


class Damping(Strict):
    """The damping test: an inert mass on the seat, a sinusoidal platform motion."""

    model: str = Field(description="the rig: a model (name or .yaml, relative to the spec) "
                       "with the seat's suspension under an inert mass")
    mass_parameter: str = Field(description="the rig's parameter of the inert mass")
    mass: float = Field(gt=0, description="[kg] the inert mass")
    response: Point = Field(description="the point of the rig whose acceleration is measured "
                            "(the inert mass)")
    amplitude: float = Field(gt=0, le=1, description="[m] peak displacement of the platform")
    frequencies: Frequencies
    settle: int = Field(default=10, ge=1, le=1000, description="cycles simulated and discarded")
    cycles: int = Field(default=5, ge=1, le=1000, description="whole cycles measured")
    samples_per_cycle: int = Field(default=400, ge=20, le=100000)
    travel: str | None = Field(default=None, description="an element of the rig whose peak "
                               "deflection is reported (e.g. the suspension)")


class Limits(Strict):
    """Acceptance limits (each optional; at least one)."""

    seat: float | None = Field(default=None, gt=0, description="SEAT of every test person at most")
    transmissibility: float | None = Field(default=None, gt=0, description="peak "
                                           "transmissibility of the damping test at most")
    travel: float | None = Field(default=None, gt=0, description="[m] peak deflection of the "
                                 "travel elements at most")

    @model_validator(mode="after")
    def _some(self) -> Limits:
        if self.seat is None and self.transmissibility is None and self.travel is None:
            raise ValueError("give at least one limit (seat, transmissibility, travel)")
        return self


class SeatTestSpec(Strict):
    """A seat-test spec (``configs/seat_tests/<name>.yaml``)."""

    name: str
    description: str = ""
    model: str = Field(description="the seat and occupant: a model name or .yaml, or a design "
                       "file (seatopt export), relative to the spec")
    input: str = Field(description="the model's floor input the platform drives, e.g. z0")
    weighting: str = Field(description="the ISO 2631-1 weighting of the input's axis, e.g. Wk")
    seat_surface: Point = Field(description="the seat surface (the interface with the person)")
    travel: str | None = Field(default=None, description="an element whose peak deflection "
                               "is reported in the SEAT test (e.g. the suspension)")
    persons: Persons
    seat: SeatRun
    damping: Damping | None = None
    limits: Limits

    @model_validator(mode="after")
    def _check(self) -> SeatTestSpec:
        folder_name(self.name)
        if self.weighting not in WEIGHTINGS:
            raise ValueError(f"unknown weighting {self.weighting!r}; one of {', '.join(WEIGHTINGS)}")
        if self.limits.transmissibility is not None and self.damping is None:
            raise ValueError("limits.transmissibility needs a damping test (damping:)")
        return self


@dataclass
class SeatTest:
    """A spec resolved: the models, the design's parameter rows, the input history."""

    spec: SeatTestSpec
    file: Path | None
    model: Model
    label: str
    design: dict[str, float]
    persons: np.ndarray  # (persons, P) parameter rows
    rig: Model | None
    rig_row: np.ndarray | None
    history: InputHistory
    fs: float
    warmup: float
    substeps: int
    digests: dict[str, str]


@dataclass
class SeatTestResult:
    """What :func:`run_seat_test` computed.

    ``table``: one row per value (``test``, ``case``, ``quantity``, ``value``, ``unit``,
    ``limit``, ``passed``); ``curve``: the damping test's ``frequency_hz`` [Hz],
    ``transmissibility`` [1] (and ``travel_peak`` [m]); ``passed``: every limited value within
    its limit.
    """

    table: pd.DataFrame
    curve: pd.DataFrame | None
    passed: bool
    info: dict[str, Any] = field(default_factory=dict)


def _fail(file: Path | None, lines: Lines, loc: tuple, message: str, **kw: Any) -> ConfigError:
    where = locate(lines, loc)
    return ConfigError(message, file=(where[0] or file) if where else file,
                       field=".".join(map(str, loc)), line=where[1] if where else None, **kw)


@contextmanager
def _spec_field(file: Path, lines: Lines, loc: tuple, *, expected: bool = True) -> Iterator[None]:
    """Report an error that names no file as the spec's field ``loc`` (with its ``expected``)."""
    try:
        yield
    except SeatoptError as exc:
        if exc.file is not None:
            raise
        raise _fail(file, lines, loc, exc.message, expected=exc.expected if expected else None) from None


def _beside(name: str, folder: Path | None) -> str | Path:
    """Resolve a path relative to the spec's folder; a bare name stays (a configs/ name)."""
    if folder is not None and paths.looks_like_path(name) and not Path(name).is_absolute():
        return folder / name
    return name


def load_seat_test(source: str | Path, *, design: str | None = None) -> SeatTest:
    """Read, validate and resolve a seat-test spec (a name in ``configs/seat_tests`` or a path).

    Parameters
    ----------
    source : str or Path
        The spec.
    design : str, optional
        Test this model or design file (``seatopt export``) instead of the spec's ``model``.

    Returns
    -------
    SeatTest

    Raises
    ------
    ConfigError
        One located line: an unknown key, a bad value, a name the model does not have, a
        bad input file, a simulation beyond the ``time_samples`` limit.
    """
    path = paths.resolve(source, "seat_tests")
    why = file_problem(path)
    if why:
        raise ConfigError(f"seat-test spec {why}", file=path)
    data, lines = load_yaml(path)
    spec = validate(SeatTestSpec, data, file=path, lines=lines)
    folder = path.parent
    with _spec_field(path, lines, ("seat", "spectrum"), expected=False):
        digests = spec.seat.prepare(folder)
    target = design if design is not None else _beside(spec.model, folder)
    with _spec_field(path, lines, ("model",)) if design is None else nullcontext():
        model, values, label = resolve_design(str(target))
    row = model.params(values or None)[0]
    persons = _person_rows(spec, model, row, path, lines)
    _check_names(spec, model, path, lines)
    hist, fs = _history(spec, path, lines)
    rig, rig_row = _rig(spec, model, row, folder, path, lines) if spec.damping else (None, None)
    warmup = round(spec.seat.warmup * fs) / fs
    return SeatTest(spec, path, model, label, values, persons, rig, rig_row, hist, fs, warmup,
                    spec.seat.substeps, digests)


def _person_rows(spec: SeatTestSpec, model: Model, row: np.ndarray, file: Path,
                 lines: Lines) -> np.ndarray:
    known = mass_parameters(model)
    for j, p in enumerate(spec.persons.masses):
        if p not in known:
            raise _fail(file, lines, ("persons", "masses", j), f"{p!r} is not a mass parameter of "
                        f"model {model.name!r}", expected="one of " + ", ".join(known))
    idx = [model.param_index[p] for p in spec.persons.masses]
    if len(set(idx)) != len(idx):
        raise _fail(file, lines, ("persons", "masses"), "a mass parameter is named twice")
    rows = np.repeat(row[None, :], len(spec.persons.members), axis=0)
    for b, (name, person) in enumerate(spec.persons.members.items()):
        rows[b, idx] = row[idx] * (person.body_mass / spec.persons.reference_body_mass)
        try:  # the scaled masses must be admissible parameter values: say which person
            model.params(pd.DataFrame(rows[b:b + 1], columns=model.param_names))
        except SeatoptError as exc:
            raise _fail(file, lines, ("persons", "members", name, "body_mass"),
                        f"test person {name!r}: body mass {person.body_mass:g} kg over the "
                        f"reference {spec.persons.reference_body_mass:g} kg scales the occupant "
                        f"out of range ({exc.message})") from None
    return model.params(pd.DataFrame(rows, columns=model.param_names))


def _need(name: str, known: Collection[str], owner: str, kind: str, file: Path, lines: Lines,
          loc: tuple) -> None:
    """Refuse a ``name`` that is not one of ``known``: "<owner> has no <kind> <name>"."""
    if name not in known:
        raise _fail(file, lines, loc, f"{owner} has no {kind} {name!r}",
                    expected=f"one of {', '.join(known)}")


def _check_names(spec: SeatTestSpec, model: Model, file: Path, lines: Lines) -> None:
    _need(spec.input, model.inputs, f"model {model.name!r}", "input", file, lines, ("input",))
    _check_point(spec.seat_surface, model, file, lines, ("seat_surface",))
    if spec.travel is not None:
        _need(spec.travel, model.spec.elements, f"model {model.name!r}", "element", file, lines, ("travel",))
    if spec.limits.travel is not None and spec.travel is None and \
            (spec.damping is None or spec.damping.travel is None):
        raise _fail(file, lines, ("limits", "travel"), "a travel limit needs travel: (an element) "
                    "in the spec or in damping:")


def _check_point(point: Point, model: Model, file: Path, lines: Lines, loc: tuple) -> None:
    if point.output is not None:
        _need(point.output, model.spec.outputs, f"model {model.name!r}", "output", file, lines,
              (*loc, "output"))
    for name in point.of or {}:
        _need(name, [*model.dofs, *model.inputs], f"model {model.name!r}", "DOF or input", file, lines,
              (*loc, "of", name))


def _history(spec: SeatTestSpec, file: Path, lines: Lines) -> tuple[InputHistory, float]:
    try:  # the rate (a record's own too) must cover the weighting's range
        h, fs = input_history(spec.seat.spectrum, spec.seat.settings, base=spec.seat._base,
                              what="seat-test input", weighting=spec.weighting)
    except SeatoptError as exc:
        if exc.file is None:
            raise _fail(file, lines, ("seat", *(exc.field or "spectrum").split(".")),
                        exc.message, expected=exc.expected) from None
        raise
    return h, fs


def _rig(spec: SeatTestSpec, model: Model, row: np.ndarray, folder: Path, file: Path,
         lines: Lines) -> tuple[Model, np.ndarray]:
    d = spec.damping
    assert d is not None
    with _spec_field(file, lines, ("damping", "model")):
        rig = load_model(_beside(d.model, folder))
    if d.mass_parameter not in rig.param_index or \
            rig.kinds[rig.param_index[d.mass_parameter]] != ParameterKind.mass:
        raise _fail(file, lines, ("damping", "mass_parameter"), f"{d.mass_parameter!r} is not a "
                    f"mass parameter of the rig {rig.name!r}")
    _need(spec.input, rig.inputs, f"the rig {rig.name!r}", "input", file, lines, ("damping", "model"))
    _check_point(d.response, rig, file, lines, ("damping", "response"))
    if d.travel is not None:
        _need(d.travel, rig.spec.elements, f"the rig {rig.name!r}", "element", file, lines,
              ("damping", "travel"))
    shared = {p: float(row[model.param_index[p]]) for p in rig.param_names if p in model.param_index}
    steps = d.frequencies.values().size * (d.settle + d.cycles) * d.samples_per_cycle
    check_steps(steps, "seat-test damping", "damping.samples_per_cycle")
    top = float(d.frequencies.values()[-1])
    with np.errstate(over="ignore"):
        peak_acc = d.amplitude * np.square(2 * np.pi * top)
    if not (math.isfinite(top * d.samples_per_cycle) and np.isfinite(peak_acc)):
        raise _fail(file, lines, ("damping", "frequencies", "stop"), f"a sine at {top:g} Hz "
                    "cannot be sampled: its rate or its acceleration is beyond the floating-point "
                    "range")
    try:
        return rig, rig.params({**shared, d.mass_parameter: d.mass})
    except SeatoptError as exc:
        raise _fail(file, lines, ("damping", "mass"), exc.message) from None


# --------------------------------------------------------------------------- the tests

def _seat(t: SeatTest) -> tuple[list[dict[str, Any]], dict[str, np.ndarray]]:
    s = t.spec
    sos = WEIGHTINGS[s.weighting].sos(t.fs)
    chans = [Channel("seat", "acceleration", sos=sos, **s.seat_surface.where()),
             Channel("floor", "acceleration", of={s.input: 1}, sos=sos)]
    if s.travel is not None:
        chans.append(Channel("travel", "deflection", element=s.travel))
    res = simulate(t.model, t.persons, {s.input: t.history}, t.fs, chans, warmup=t.warmup,
                   substeps=t.substeps)
    seat = res.rms["seat"] / res.rms["floor"]
    lim = s.limits
    rows = []
    for b, (name, person) in enumerate(s.persons.members.items()):
        case = f"{name} ({person.body_mass:g} kg)"
        rows += [_row("seat", case, "a_w_floor", res.rms["floor"][b], "m/s^2"),
                 _row("seat", case, "a_w_seat", res.rms["seat"][b], "m/s^2"),
                 _row("seat", case, "vdv_seat", res.vdv["seat"][b], "m/s^1.75"),
                 _row("seat", case, "SEAT", seat[b], "1", lim.seat)]
        if s.travel is not None:
            rows.append(_row("seat", case, f"{s.travel}_travel_peak", res.peak("travel")[b], "m",
                             lim.travel))
    return rows, {"seat": seat, "floor_a_w": res.rms["floor"]}


def sine_history(f: float, amplitude: float, fs: float, n: int) -> InputHistory:
    """Sample a sine of the platform: displacement, velocity and acceleration.

    ``n`` samples at ``fs`` [Hz] of ``amplitude sin(2 pi f t)`` [m] (``f`` [Hz]), its
    velocity [m/s] and acceleration [m/s^2].
    """
    t = np.arange(n) / fs
    w = 2 * np.pi * f
    s, c = np.sin(w * t), np.cos(w * t)
    return InputHistory(t, amplitude * s, amplitude * w * c, -amplitude * w * w * s, None, fs)


def damping_curve(t: SeatTest) -> pd.DataFrame:
    """Compute the damping test's transmissibility at every frequency of the spec's grid.

    Returns
    -------
    DataFrame
        ``frequency_hz`` [Hz], ``transmissibility`` [1] (RMS acceleration of the mass over
        that of the platform, over ``cycles`` whole cycles after ``settle``), and
        ``travel_peak`` [m] where the spec names a travel element.
    """
    d, s = t.spec.damping, t.spec
    assert d is not None and t.rig is not None
    chans = [Channel("mass", "acceleration", **d.response.where()),
             Channel("platform", "acceleration", of={s.input: 1})]
    if d.travel is not None:
        chans.append(Channel("travel", "deflection", element=d.travel))
    out: dict[str, list[float]] = {"frequency_hz": [], "transmissibility": [], "travel_peak": []}
    for f in d.frequencies.values():
        fs = f * d.samples_per_cycle
        n = (d.settle + d.cycles) * d.samples_per_cycle + 1
        res = simulate(t.rig, t.rig_row, {s.input: sine_history(f, d.amplitude, fs, n)}, fs, chans,
                       warmup=d.settle * d.samples_per_cycle / fs)
        out["frequency_hz"].append(float(f))
        out["transmissibility"].append(float(res.rms["mass"][0] / res.rms["platform"][0]))
        out["travel_peak"].append(float(res.peak("travel")[0]) if d.travel else math.nan)
    df = pd.DataFrame(out)
    return df if d.travel else df.drop(columns="travel_peak")


def peak_frequency(f: np.ndarray, y: np.ndarray) -> float:
    """Return the frequency of the largest ``y`` on the uniform grid ``f``, refined.

    The vertex of the parabola through the largest grid value and its two neighbours
    (three-point quadratic interpolation); the grid frequency itself at either end of the
    grid or where the three points do not bend down. On the closed-form transmissibility
    of a mass on a spring and damper (damping ratios 0.03-0.3) it lies within 0.25 grid
    steps of the true peak, where the grid's own frequency is up to half a step off
    (``tests/studies/test_attack_seat_test.py``).

    Parameters
    ----------
    f : ndarray, shape (F,)
        Evenly spaced frequencies [Hz].
    y : ndarray, shape (F,)
        The values at ``f`` (e.g. a transmissibility [1]).

    Returns
    -------
    float
        [Hz].
    """
    k = int(np.argmax(y))
    if k == 0 or k == len(y) - 1:
        return float(f[k])
    a, b, c = float(y[k - 1]), float(y[k]), float(y[k + 1])
    bend = a - 2 * b + c
    if not bend < 0:
        return float(f[k])
    return float(f[k] + 0.5 * (a - c) / bend * (f[k + 1] - f[k]))


def _row(test: str, case: str, quantity: str, value: float, unit: str,
         limit: float | None = None) -> dict[str, Any]:
    value = float(value)
    return {"test": test, "case": case, "quantity": quantity, "value": value, "unit": unit,
            "limit": math.nan if limit is None else float(limit),
            "passed": None if limit is None else bool(value <= limit)}


def run_seat_test(t: SeatTest) -> SeatTestResult:
    """Run the SEAT test for every test person and the damping test (if the spec has one).

    Parameters
    ----------
    t : SeatTest
        From :func:`load_seat_test`.

    Returns
    -------
    SeatTestResult
    """
    rows, seat = _seat(t)
    curve = None
    d, lim = t.spec.damping, t.spec.limits
    if d is not None:
        curve = damping_curve(t)
        k = int(np.argmax(curve["transmissibility"].to_numpy()))
        case = f"inert mass {d.mass:g} kg, {d.amplitude * 1e3:g} mm"
        rows += [_row("damping", case, "peak_transmissibility", curve["transmissibility"][k], "1",
                      lim.transmissibility),
                 _row("damping", case, "peak_frequency",
                      peak_frequency(curve["frequency_hz"].to_numpy(),
                                     curve["transmissibility"].to_numpy()), "Hz")]
        if d.travel is not None:
            rows.append(_row("damping", case, f"{d.travel}_travel_peak",
                             curve["travel_peak"].max(), "m", lim.travel))
    table = pd.DataFrame(rows)
    bad = table[~np.isfinite(table["value"].to_numpy(float))]
    if len(bad):  # a diverged simulation: never a NaN written as a result
        r = bad.iloc[0]
        raise ModelError(f"seat test {t.spec.name!r}: the {r.test} test's {r.quantity} of "
                         f"{r.case} is not finite: the simulation diverged (stop or friction "
                         "forces that could not be solved); check the design's stops and friction",
                         file=t.model.source)
    verdicts = [v for v in table["passed"] if v is not None]
    info = {"spec": t.spec.name, "design": t.label, "model": t.model.name, "fs_hz": t.fs,
            "warmup_s": t.warmup, "duration_s": (t.history.t.size / t.fs) - t.warmup,
            "input": t.spec.seat.spectrum.describe(), "seat": seat}
    return SeatTestResult(table, curve, bool(verdicts) and all(verdicts), info)


def seat_test_id(t: SeatTest) -> str:
    """Return the content hash of a seat test (its output folder's name).

    The spec, its input file's content, the models, the design's parameters and the code:
    two tests that could differ never share a folder.
    """
    return config_hash({
        "spec": t.spec.model_dump(mode="json"), "files": t.digests,
        "model_spec": t.model.spec.model_dump(mode="json"),
        "persons": [[float(v).hex() for v in r] for r in np.asarray(t.persons)],
        "rig_spec": t.rig.spec.model_dump(mode="json") if t.rig is not None else None,
        "rig": [float(v).hex() for v in np.asarray(t.rig_row)[0]] if t.rig_row is not None else None,
        "code": provenance.code_identity()})


# --------------------------------------------------------------------------- outputs

def report_markdown(t: SeatTest, res: SeatTestResult) -> str:
    """``seat_test.md``: what was tested, on what, the pass/fail table and the verdict."""
    s = t.spec
    lines = [f"# Seat test {s.name}: {'PASS' if res.passed else 'FAIL'}", "",
             s.description.strip() or "(no description)", "",
             f"* Seat and occupant: {t.label} (model `{t.model.name}`)",
             f"* Floor input `{s.input}`: {res.info['input']}; {res.info['duration_s']:g} s evaluated "
             f"at {t.fs:g} Hz after a {t.warmup:g} s warm-up, seed {s.seat.seed}",
             f"* SEAT = a_w(seat surface) / a_w(floor), weighting {s.weighting}, simulated in the "
             "time domain (end stops and friction as modelled)",
             "* Test persons: " + ", ".join(f"{n} {p.body_mass:g} kg" for n, p in
                                             s.persons.members.items())
             + f" (segment masses {', '.join(s.persons.masses)} scaled from "
             f"{s.persons.reference_body_mass:g} kg)" + (f"; {s.persons.source}" if s.persons.source else "")]
    if s.damping is not None:
        d = s.damping
        f = d.frequencies
        lines.append(f"* Damping test: inert mass {d.mass:g} kg on rig `{t.rig.name if t.rig else ''}`, "
                     f"sine of {d.amplitude * 1e3:g} mm amplitude, {f.start:g} to {f.stop:g} Hz in "
                     f"{f.step:g} Hz steps; transmissibility = RMS acceleration of the mass over the "
                     f"platform's over {d.cycles} cycles after {d.settle}")
    lines += ["", "| test | case | quantity | value | unit | limit | result |",
              "|---|---|---|---:|---|---:|---|"]
    for r in res.table.itertuples():
        verdict = "" if r.passed is None else ("pass" if r.passed else "**FAIL**")
        limit = "" if math.isnan(r.limit) else f"<= {r.limit:.4g}"
        lines.append(f"| {r.test} | {r.case} | {r.quantity} | {r.value:.4g} | {r.unit} | {limit} | "
                     f"{verdict} |")
    lines += ["", "Values of a model, not of a laboratory measurement; the limits are the spec's."]
    return "\n".join(lines) + "\n"


def seat_test_figure(path: Path, t: SeatTest, res: SeatTestResult) -> Path:
    """Draw SEAT per test person and the damping test's transmissibility curve.

    Each against its limit; the curve with its peak and the travel peak beside it.
    """
    from seatopt.plots import plt, save_figure  # deferred: matplotlib's start-up, for the figure only

    s, tab = t.spec, res.table
    panels = 2 if res.curve is not None else 1
    fig, axes = plt.subplots(1, panels, figsize=(6 * panels, 4.4), squeeze=False)
    ax = axes[0, 0]
    seat = tab[(tab.test == "seat") & (tab.quantity == "SEAT")]
    colours = ["tab:green" if p in (None, True) else "tab:red" for p in seat["passed"]]
    ax.bar(seat["case"], seat["value"], color=colours, width=0.5)
    for x, v in enumerate(seat["value"]):
        ax.text(x, v, f"{v:.3f}", ha="center", va="bottom")
    if s.limits.seat is not None:
        ax.axhline(s.limits.seat, color="k", ls="--", label=f"limit {s.limits.seat:g}")
        ax.legend(loc="lower right")
    ax.set_ylabel(f"SEAT = a_w seat / a_w floor ({s.weighting}) [-]")
    ax.set_ylim(0, 1.2 * max(float(seat["value"].max()), s.limits.seat or 0))
    ax.set_title(f"SEAT per test person\n{res.info['input']}", fontsize=9)
    if res.curve is not None:
        d = s.damping
        assert d is not None
        ax = axes[0, 1]
        c = res.curve
        ax.plot(c["frequency_hz"], c["transmissibility"], "o-", ms=3, label="transmissibility")
        k = int(np.argmax(c["transmissibility"].to_numpy()))
        refined = peak_frequency(c["frequency_hz"].to_numpy(), c["transmissibility"].to_numpy())
        ax.plot(c["frequency_hz"][k], c["transmissibility"][k], "r*", ms=12,
                label=f"peak {c['transmissibility'][k]:.3f}; refined frequency {refined:.3g} Hz")
        if s.limits.transmissibility is not None:
            ax.axhline(s.limits.transmissibility, color="k", ls="--",
                       label=f"limit {s.limits.transmissibility:g}")
        ax.set_xlabel("frequency [Hz]")
        ax.set_ylabel("RMS acceleration, mass / platform [-]")
        ax.set_ylim(0, 1.15 * max(float(c["transmissibility"].max()), s.limits.transmissibility or 0))
        ax.grid(alpha=0.3)
        if "travel_peak" in c:
            tw = ax.twinx()
            tw.plot(c["frequency_hz"], c["travel_peak"] * 1e3, color="tab:gray", lw=1,
                    label=f"{d.travel} travel peak")
            tw.set_ylabel(f"{d.travel} travel peak [mm]", color="tab:gray")
            tw.set_ylim(bottom=0)
            tw.legend(loc="center right", fontsize=8)
        ax.legend(loc="upper left", fontsize=8)
        ax.set_title(f"damping test: inert mass {d.mass:g} kg, {d.amplitude * 1e3:g} mm sine",
                     fontsize=9)
    fig.suptitle(f"seat test {s.name}: {t.label} - {'PASS' if res.passed else 'FAIL'}", fontsize=11)
    fig.tight_layout()
    return save_figure(fig, path)


def write_seat_test(out: Path, t: SeatTest, res: SeatTestResult) -> list[str]:
    """Write the outputs into folder ``out`` (atomically); the names written."""
    meta = {"spec": t.spec.model_dump(mode="json"), "spec_file": str(t.file), "design": t.label,
            "model": t.model.name, "model_file": str(t.model.source), "passed": res.passed,
            **{k: v for k, v in res.info.items() if k != "seat"}, **provenance.record()}
    write_parquet(res.table, out / "seat_test.parquet",
                  units={"value": "see the unit column", "limit": "see the unit column"}, metadata=meta)
    names = ["seat_test.parquet"]
    if res.curve is not None:
        units = {"frequency_hz": "Hz", "transmissibility": "1", "travel_peak": "m"}
        write_parquet(res.curve, out / "damping.parquet",
                      units={k: v for k, v in units.items() if k in res.curve}, metadata=meta)
        names.append("damping.parquet")
    write_text(out / "seat_test.md", report_markdown(t, res))
    write_json(out / "seat_test.json", {**meta, "table": res.table.to_dict(orient="records")})
    seat_test_figure(out / "seat_test.png", t, res)
    return [*names, "seat_test.md", "seat_test.json", "seat_test.png"]
