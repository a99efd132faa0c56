"""Ride simulation in the time domain.

A seeded road (or other input) history or a measured record, the seat and occupant
simulated (scipy's LTI tools for a linear model under spectra, the compiled simulator
otherwise), the ISO 2631-1 weightings applied as filters.

Steps:

1. **Input history** (:func:`seatopt.comfort.history.synthesise`): harmonic superposition on the grid
   ``f_k = k/T`` of a record of duration ``T``: amplitudes ``a_k = sqrt(2 G_z(f_k) df)``
   with ``G_z`` the displacement PSD, phases uniform and seeded (``numpy`` PCG64), summed
   exactly by an inverse real FFT. For an ISO 8608 road the road profile is synthesised and
   the quarter-vehicle filter applied to its complex amplitudes (exact periodic steady
   state). Displacement, velocity and acceleration come from the same amplitudes. The
   history is periodic with period ``T``.
2. **Seat and occupant** (:func:`simulate`): ``M q'' + C q' + K q = Kb u + Cb u'`` as a state
   space ``x = (q, q')`` driven by ``(u, u', u'')`` (``u''`` only feeds through to absolute
   accelerations), simulated by :func:`scipy.signal.lsim` (first-order hold) from rest over a
   warm-up that is the periodic continuation of the record, which is then discarded.
3. **Weighting** (:func:`seatopt.comfort.weighting.apply_weighting`): the analogue weighting
   discretised by the bilinear transform, run over the same warm-up.

A model with end stops or friction, or an input given as a record
(:mod:`seatopt.comfort.records`: read, checked, integrated with drift removal; its warm-up
is its own start), is simulated instead by the compiled simulator
(:func:`seatopt.model.timedomain.simulate`; the weightings run as its channel filters from
the start of the warm-up), which also records each nonlinear element's deflection and
stop/friction force.
4. **Metrics** (:func:`history_metrics`, ISO 2631-1:1997 clause 6): ``a_w`` (RMS), ``VDV``
   ``= (int a_w^4 dt)^(1/4)``, ``MTVV`` (the maximum 1 s running RMS, linear integration,
   as the standard defines it), crest factor ``max|a_w| / a_w``, and the Annex C comfort category
   (of a seat-surface a_w only: :func:`seatopt.comfort.exposure.category_applies`).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import numpy as np
import pandas as pd
import scipy.signal

from seatopt.comfort.exposure import category_applies
from seatopt.comfort.history import InputHistory, check_rate, synthesise
from seatopt.comfort.inputs import TimeSettings, check_span, check_steps
from seatopt.comfort.metrics import ComfortEvaluator, ComfortSpec, comfort_category
from seatopt.comfort.records import load_record, with_warmup
from seatopt.comfort.weighting import WEIGHTINGS, apply_weighting
from seatopt.errors import ConfigError, ModelError
from seatopt.model.core import Model
from seatopt.model.timedomain import Channel
from seatopt.model.timedomain import simulate as simulate_nonlinear


def state_space(model: Model, P: np.ndarray, rows: np.ndarray,
                input_rows: np.ndarray) -> scipy.signal.StateSpace:
    """Continuous state space of one design with outputs ``y = rows @ q + input_rows @ u``.

    State ``x = (q, q')``; input ``(u, u', u'')`` (each of the model's inputs); outputs: the
    displacements of every row, then their accelerations.

    Parameters
    ----------
    model : Model
    P : ndarray, shape (P,)
        One parameter row.
    rows : ndarray, shape (o, n)
        DOF coefficients of each output.
    input_rows : ndarray, shape (o, m)
        Input coefficients of each output (e.g. ``-1`` on ``z0`` for a relative motion).
    """
    mats = model.assemble(np.atleast_2d(P))
    M, C, K, Kb, Cb = (getattr(mats, k)[0] for k in ("M", "C", "K", "Kb", "Cb"))
    n, m = Kb.shape
    Mi = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Mi @ K, -Mi @ C]])
    B = np.block([[np.zeros((n, 3 * m))], [Mi @ Kb, Mi @ Cb, np.zeros((n, m))]])
    o = rows.shape[0]
    Cd = np.hstack([rows, np.zeros((o, n))])
    Dd = np.hstack([input_rows, np.zeros((o, 2 * m))])
    Ca = rows @ A[n:]
    Da = np.hstack([rows @ Mi @ Kb, rows @ Mi @ Cb, input_rows])
    return scipy.signal.StateSpace(A, B, np.vstack([Cd, Ca]), np.vstack([Dd, Da]))


def simulate(system: scipy.signal.StateSpace, histories: list[InputHistory | None], fs: float,
             warmup: float) -> np.ndarray:
    """Return the outputs of ``system`` (rows, samples) under the inputs, warm-up discarded.

    ``histories`` holds one entry per model input (``None``: that input is still), each
    with its warm-up of ``warmup`` seconds first (a periodic input's periodic
    continuation, :func:`seatopt.comfort.records.with_warmup`).
    """
    size = next(h.t.size for h in histories if h is not None)
    nw = int(round(warmup * fs))
    cols = []
    for part in ("disp", "vel", "acc"):
        for h in histories:
            cols.append(np.zeros(size) if h is None else getattr(h, part))
    U = np.column_stack(cols)
    t = np.arange(size) / fs
    _, y, _ = scipy.signal.lsim(system, U, t, interp=True)
    return np.atleast_2d(y.T if y.ndim > 1 else y[:, None].T)[:, nw:]


def running_rms(x: np.ndarray, fs: float, tau: float = 1.0) -> np.ndarray:
    """Return the running RMS, linear integration over ``tau`` [s] (ISO 2631-1), full windows."""
    w = max(1, int(round(tau * fs)))
    c = np.concatenate([[0.0], np.cumsum(np.asarray(x, float) ** 2)])
    return np.sqrt(np.maximum(c[w:] - c[:-w], 0.0) / w)


def history_metrics(aw: np.ndarray, fs: float) -> dict[str, Any]:
    """ISO 2631-1 metrics of a weighted acceleration history [m/s^2] sampled at ``fs`` [Hz].

    Returns ``a_w`` [m/s^2], ``vdv`` [m/s^1.75], ``evdv`` (1.4 a_w T^(1/4)), ``mtvv`` [m/s^2],
    ``crest_factor`` [1], the ratios ``mtvv_ratio`` (> 1.5) and ``vdv_ratio`` (> 1.75) that call
    for the standard's additional methods, and ``category`` (Annex C).
    """
    aw = np.asarray(aw, float)
    T = aw.size / fs
    a = math.sqrt(float(np.mean(aw**2)))
    vdv = float(np.sum(aw**4) / fs) ** 0.25
    mtvv = float(running_rms(aw, fs).max()) if T >= 1 else math.nan
    return {
        "a_w": a, "vdv": vdv, "evdv": 1.4 * a * T**0.25, "mtvv": mtvv,
        "crest_factor": float(np.abs(aw).max() / a) if a > 0 else math.nan,
        "mtvv_ratio": mtvv / a if a > 0 else math.nan,
        "vdv_ratio": vdv / (a * T**0.25) if a > 0 else math.nan,
        "category": str(comfort_category(a)),
    }


HISTORY_UNITS = {"a_w": "m/s^2", "vdv": "m/s^1.75", "evdv": "m/s^1.75", "mtvv": "m/s^2",
                 "crest_factor": "1", "mtvv_ratio": "1", "vdv_ratio": "1", "category": "",
                 "seat": "1", "travel_rms": "m", "travel_max": "m", "spectral": ""}


@dataclass
class RideResult:
    """Time histories (a DataFrame with units) and one summary row per measure.

    ``info["method"]`` says how the seat and occupant were simulated: ``lsim`` (a linear
    model under spectra) or ``simulate`` (end stops, friction or a record:
    :func:`seatopt.model.timedomain.simulate`).
    """

    histories: pd.DataFrame
    units: dict[str, str]
    summary: pd.DataFrame
    spectral: dict[str, float]
    info: dict[str, Any] = field(default_factory=dict)


def ride(model: Model, spec: ComfortSpec, P: np.ndarray | None = None, *,
         duration: float | None = None, fs: float | None = None, seed: int = 0,
         warmup: float = 10.0, substeps: int = 1) -> RideResult:
    """Simulate a ride of one design under the inputs of ``spec`` and evaluate its measures.

    A linear model under input spectra is simulated by :func:`scipy.signal.lsim` (the
    module docstring); a model with end stops or friction, or an input given as a record,
    by the compiled simulator (:func:`seatopt.model.timedomain.simulate`), which also
    records each nonlinear element's deflection and force.

    Parameters
    ----------
    model : Model
    spec : ComfortSpec
        Inputs (a spectrum is synthesised per input, seeds ``(seed, k)``; a record is read,
        its file relative to the spec's) and measures (``a_w``: weighted acceleration of the
        location; ``seat``: its weighted acceleration over the frame's; ``travel``:
        relative displacement, unweighted).
    P : ndarray, shape (P,) or (1, P), optional
        The design's parameter row; nominal if omitted.
    duration : float, optional
        Evaluated length [s] after the warm-up (default 60 s); a record has its own (its
        length less the warm-up), and then none may be given.
    fs : float, optional
        Sampling rate [Hz] (default 1000 Hz; a record: its own rate).
    seed : int
        Seed of the synthesised inputs' phases.
    warmup : float
        Simulated and discarded lead-in [s]: a spectrum's periodic continuation, a
        record's own start.
    substeps : int
        Integration steps per sample (the compiled simulator).

    Returns
    -------
    RideResult
        ``summary`` also holds the spectral values of the same measures (``spectral``;
        NaN where there is none: a nonlinear model, a record) for comparison.

    Raises
    ------
    ConfigError
        Bad durations or rates, a history beyond the ``time_samples`` limit, a bad record.
    """
    for name, v, low in (("duration", duration, 0.0), ("fs", fs, 0.0)):
        if v is not None and not (math.isfinite(v) and v > low):
            raise ConfigError(f"{name} must be a finite number > 0", field=f"--{name}", found=repr(v))
    if not (math.isfinite(warmup) and warmup >= 0):
        raise ConfigError("warmup must be a finite number >= 0", field="--warmup", found=repr(warmup))
    P = model.params() if P is None else np.atleast_2d(np.asarray(P, float))
    records = [u for u, s in spec.input.items() if not getattr(s, "spectral", True)]
    timed = model.is_nonlinear or bool(records)  # end stops, friction or a record: simulated
    if records and duration is not None:
        raise ConfigError(f"input {records[0]!r} is a record, which has its own length; "
                          "remove the duration", field="--duration", found=repr(duration))
    weightings = sorted({m.weighting for m in spec.measures.values() if m.weighting})
    if not records:
        duration, fs = check_span(TimeSettings(duration, warmup, fs, seed,
                                               substeps if timed else 1), "ride", weightings, "--")
    hist, fs, nw = _input_histories(model, spec, duration, fs, seed, warmup, weightings)
    warmup = nw / fs
    if timed:
        series, frames, extra, units_extra = _simulated(model, spec, P, hist, fs, warmup, substeps)
        spectral = {n: math.nan for n in spec.measures}
        method = "simulate"
    else:
        ev = ComfortEvaluator(model, spec)
        series, frames = _lsim(model, spec, ev, P, hist, fs, warmup)
        extra, units_extra = {}, {}
        spectral = {k: float(v[0]) for k, v in ev.evaluate(P).items()}
        method = "lsim"
    N = next(h.t.size for h in hist if h is not None) - nw
    cols: dict[str, np.ndarray] = {"t": np.arange(N) / fs}
    units = {"t": "s"}
    for u, h in zip(model.inputs, hist, strict=True):
        if h is None:
            continue
        cols[f"{u}_disp"], cols[f"{u}_acc"] = h.disp[nw:], h.acc[nw:]
        units[f"{u}_disp"], units[f"{u}_acc"] = "m", "m/s^2"
        if h.road is not None:
            cols[f"{u}_road"], units[f"{u}_road"] = h.road[nw:], "m"
    rows_out = []
    for name, meas in spec.measures.items():
        row: dict[str, Any] = {"measure": name, "metric": meas.metric, "spectral": spectral[name]}
        x = series[name]
        if meas.metric == "travel":
            cols[name], units[name] = x, "m"
            row.update(travel_rms=math.sqrt(float(np.mean(x ** 2))),
                       travel_max=float(np.abs(x).max()))
        else:
            cols[name], units[name] = x, "m/s^2"
            row.update(history_metrics(x, fs))
            if not category_applies(meas.metric, meas.location):
                row["category"] = ""  # Annex C: the overall value at the seat surface only
            if meas.metric == "seat":
                ref = frames[name]
                cols[f"{name}_frame"], units[f"{name}_frame"] = ref, "m/s^2"
                power = float(np.mean(ref**2))
                if not power > 0:  # SEAT would be 0/0
                    raise ConfigError(f"measure {name}: the frame input has no power in the "
                                      "simulated history, so SEAT is undefined (a road at a speed "
                                      "--speed so low that its spectrum lies below the band?)",
                                      field=f"measures.{name}", found=f"mean square {power:g}")
                row["seat"] = row["a_w"] / math.sqrt(power)
        rows_out.append(row)
    cols.update(extra)
    units.update(units_extra)
    info = {"duration_s": N / fs, "fs_hz": fs, "warmup_s": warmup, "seed": seed,
            "method": method, "substeps": substeps if timed else None,
            "inputs": {u: s.describe() for u, s in spec.input.items()}}
    return RideResult(pd.DataFrame(cols), units, pd.DataFrame(rows_out), spectral, info)


def _input_histories(model: Model, spec: ComfortSpec, duration: float | None, fs: float | None,
                     seed: int, warmup: float, weightings: list[str] | None = None
                     ) -> tuple[list[InputHistory | None], float, int]:
    """Return one history per model input (None: still), the rate [Hz], the warm-up's samples.

    Each history has its warm-up first. Records first (they set the length and, unless
    ``fs`` is given, the rate); spectra are synthesised to the same length.
    """
    m = len(model.inputs)
    hist: list[InputHistory | None] = [None] * m
    length = None
    for u, s in spec.input.items():
        if getattr(s, "spectral", True):
            continue
        h = load_record(s, None, fs=fs, warmup=warmup, weightings=weightings or ())
        fs = h.fs
        if length is not None and h.t.size != length:
            raise ConfigError(f"the records of one ride must have one length: input {u!r} has "
                              f"{h.t.size} samples, another {length}", field=f"input.{u}")
        length = h.t.size
        hist[model.inputs.index(u)] = h
    assert fs is not None  # a record's own rate, else ride()'s (given or the default)
    nw = int(round(warmup * fs))
    if length is not None:
        if length - nw < 2:
            raise ConfigError("the record is too short for the warm-up", field="--warmup")
        duration = (length - nw) / fs
        for w in weightings or ():
            check_rate(fs, w, "ride", "--fs")
        check_steps(length, "ride", "--warmup")
    assert duration is not None  # the records' length, else ride()'s (given or the default)
    for k, (u, s) in enumerate(spec.input.items()):
        if getattr(s, "spectral", True):
            hist[model.inputs.index(u)] = with_warmup(
                synthesise(s, duration, fs, (seed, k), field="--fs"), warmup, fs)
    return hist, fs, nw


def _location_rows(model: Model, spec: ComfortSpec, ev: ComfortEvaluator, P: np.ndarray
                   ) -> tuple[np.ndarray, np.ndarray]:
    n, m = len(model.dofs), len(model.inputs)
    rows, irows = np.zeros((len(spec.measures), n)), np.zeros((len(spec.measures), m))
    values = dict(zip(model.param_names, P[0], strict=True))
    for j, name in enumerate(spec.measures):
        for i, mono in ev.rows[name]:
            rows[j, i] += mono.value(values)
        for u, mono in ev.input_coef[name].items():
            irows[j, u] += mono.value(values)
    return rows, irows


def _lsim(model: Model, spec: ComfortSpec, ev: ComfortEvaluator, P: np.ndarray,
          hist: list[InputHistory | None], fs: float, warmup: float
          ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray]]:
    """Simulate the linear path: every measure's history, and each seat's weighted frame history.

    A measure's history is its weighted acceleration [m/s^2] or displacement [m] after the
    warm-up.
    """
    names = list(spec.measures)
    rows, irows = _location_rows(model, spec, ev, P)
    nw = int(round(warmup * fs))
    y = simulate(state_space(model, P[0], rows, irows), hist, fs, warmup)
    disp, acc = y[: len(names)], y[len(names):]
    series, frames = {}, {}
    for j, (name, meas) in enumerate(spec.measures.items()):
        if meas.metric == "travel":
            series[name] = disp[j]
            continue
        assert meas.weighting is not None  # Measure: a_w and seat have a weighting
        series[name] = _weighted(meas.weighting, acc[j], fs, nw)
        if meas.metric == "seat":
            h = hist[model.inputs.index(ev.inputs[ev.seat_input(name)])]
            assert h is not None  # ev.inputs are the spec's inputs, each given a history
            frames[name] = _weighted(meas.weighting, h.acc[nw:], fs, nw)
    return series, frames


def _simulated(model: Model, spec: ComfortSpec, P: np.ndarray, hist: list[InputHistory | None],
               fs: float, warmup: float, substeps: int
               ) -> tuple[dict[str, np.ndarray], dict[str, np.ndarray], dict[str, np.ndarray],
                          dict[str, str]]:
    """Simulate the compiled simulator's path.

    Returns every measure's history, each seat measure's weighted frame history, and each
    nonlinear element's deflection [m] and force [N] as extra columns (with their units).
    """
    chans = []
    for name, meas in spec.measures.items():
        where: dict[str, Any] = {"output": meas.output, "of": meas.of}  # Measure: exactly one
        if meas.metric == "travel":
            chans.append(Channel(name, "displacement", **where))
            continue
        assert meas.weighting is not None  # Measure: a_w and seat have a weighting
        sos = WEIGHTINGS[meas.weighting].sos(fs)
        chans.append(Channel(name, "acceleration", sos=sos, **where))
        if meas.metric == "seat":
            if meas.output is not None and meas.output not in model.spec.outputs:
                raise ConfigError(f"comfort spec {spec.name!r}: model {model.name!r} has no output "
                                  f"{meas.output!r}", field=f"measures.{name}.output")
            ref = meas.input or (model.spec.outputs[meas.output].input if meas.output else None)
            if ref not in spec.input:
                raise ConfigError(f"comfort spec {spec.name!r}: the seat reference input "
                                  f"{ref!r} has no input", field=f"measures.{name}.input",
                                  expected=f"one of {', '.join(spec.input)}")
            chans.append(Channel(f"{name}_frame", "acceleration", of={ref: 1}, sos=sos))
    for e in model.nonlinear_elements:
        chans += [Channel(f"{e}_deflection", "deflection", element=e),
                  Channel(f"{e}_force", "force", element=e)]
    given = {u: h for u, h in zip(model.inputs, hist, strict=True) if h is not None}
    res = simulate_nonlinear(model, P[:1], given, fs, chans, warmup=warmup, substeps=substeps,
                             histories=True)
    assert res.histories is not None  # asked for with histories=True
    H = {c: v[0] for c, v in res.histories.items()}
    bad = [c for c, x in H.items() if not np.isfinite(x).all()]
    if bad:  # never a NaN written as a result
        raise ModelError(f"the simulation of this design is not finite (channel {bad[0]!r}; "
                         f"{int(res.unconverged[0])} steps whose stop or friction forces could "
                         "not be solved): it diverged; check the stops' and friction's values",
                         file=model.source)
    series = {n: H[n] for n in spec.measures}
    frames = {n: H[f"{n}_frame"] for n, m in spec.measures.items() if m.metric == "seat"}
    extra = {c: H[c] for e in model.nonlinear_elements for c in (f"{e}_deflection", f"{e}_force")}
    units = {c: res.units[c] for c in extra}
    return series, frames, extra, units


def _weighted(name: str, a: np.ndarray, fs: float, nw: int) -> np.ndarray:
    """Return the weighted history, the filter warmed up on its periodic continuation.

    The filter runs over ``nw`` samples of the history's periodic continuation before
    t = 0 (an input history is periodic; a simulated output's own warm-up was discarded),
    then those samples are dropped.
    """
    N = a.size
    return apply_weighting(name, a[np.arange(-nw, N) % N], fs)[nw:]
