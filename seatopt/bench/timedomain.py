"""Speed and accuracy of the time-domain simulator against scipy's ``solve_ivp``.

:func:`bench_timedomain` times :func:`seatopt.model.timedomain.simulate` and the code a
user would write instead (the equations of motion from ``Model.assemble``, the end stops
and friction by hand, ``scipy.integrate.solve_ivp``) on the same designs of the shipped
``suspension_seat`` under the same input, and compares the head's ISO 2631-1 a_w (Wk) of
the two. The two sides run alternately, ``repeats`` times, and the best time of each is
kept, in CPU time of this process (``time.process_time``: the time other processes take
from the core does not count), so that the ratio holds on a shared, loaded machine.

The input is the record chosen for one GA seed of the suspension seat (:data:`GA_RECORD`):
an ISO 8608 class D road at 20 m/s under the Golden Car quarter vehicle (it drives the
nominal seat into its end stops), 20 s evaluated after a 5 s warm-up (the periodic
continuation of the synthesised road), at 500 Hz: 12,500 steps per design.
"""

from __future__ import annotations

import math
import time
from typing import Any

import numpy as np

from seatopt.comfort import spectra as sp
from seatopt.comfort.history import InputHistory
from seatopt.comfort.records import with_warmup
from seatopt.comfort.ride import synthesise
from seatopt.comfort.weighting import WEIGHTINGS, apply_weighting
from seatopt.model.core import Model, load_model
from seatopt.model.timedomain import Channel, simulate

GA_RECORD: dict[str, Any] = {"road_class": "D", "speed": 20.0, "vehicle": "golden_car",
                             "duration": 20.0, "warmup": 5.0, "fs": 500.0, "seed": 0}


def bench_input(record: dict[str, Any] | None = None) -> InputHistory:
    """Return the synthesised floor history of ``record``, warm-up prepended.

    ``record`` updates :data:`GA_RECORD`; the history is an
    :class:`~seatopt.comfort.history.InputHistory`.
    """
    r = {**GA_RECORD, **(record or {})}
    road = sp.RoadSpectrum(kind="iso8608", road_class=r["road_class"], speed=r["speed"],
                           vehicle=r["vehicle"])
    return with_warmup(synthesise(road, r["duration"], r["fs"], r["seed"]), r["warmup"], r["fs"])


def bench_designs(model: Model, n: int, seed: int = 0) -> np.ndarray:
    """Return ``n`` suspension designs (parameter rows), seeded.

    Spring and damper log-uniform in [0.5, 2] x nominal, friction uniform in [0, 2] x
    nominal; the rest nominal.
    """
    rng = np.random.default_rng(seed)
    nom = dict(zip(model.param_names, model.nominal, strict=True))
    return model.params({"ks": nom["ks"] * 2.0 ** rng.uniform(-1, 1, n),
                         "cs": nom["cs"] * 2.0 ** rng.uniform(-1, 1, n),
                         "ffric": nom["ffric"] * rng.uniform(0, 2, n)})


def head_channel(fs: float) -> list[Channel]:
    """Return the channels recorded: the head's Wk-weighted acceleration, the travel."""
    return [Channel("head", "acceleration", output="sth", sos=WEIGHTINGS["Wk"].sos(fs)),
            Channel("travel", "displacement", output="susp_travel")]


def _setup(record: dict[str, Any] | None) -> tuple[Model, InputHistory, float, float, list[Channel]]:
    """Return the suspension seat, its input, sampling rate [Hz], warm-up [s] and channels.

    The input of ``record`` (:func:`bench_input`), the channels of :func:`head_channel`.
    """
    r = {**GA_RECORD, **(record or {})}
    return load_model("suspension_seat"), bench_input(r), r["fs"], r["warmup"], head_channel(r["fs"])


def solve_ivp_head(model: Model, row: np.ndarray, h: InputHistory, fs: float, warmup: float,
                   dofs: list[str], *, method: str = "RK45", rtol: float = 1e-6, max_step: float = math.inf
                   ) -> dict[str, float]:
    """Simulate the user's code: one design of the suspension seat by ``solve_ivp``.

    ``M q'' + C q' + K q + a f(delta, delta') = Kb u + Cb u'`` on the DOFs ``dofs`` (the
    vertical block the simulator integrates too), ``u, u'`` linearly interpolated between
    the samples, the stop and friction force of element ``susp`` written out; the head's
    acceleration at the samples from the equations of motion, Wk-weighted as the simulator
    weights it. Returns ``a_w`` [m/s^2], ``vdv`` [m/s^1.75] and the peak travel [m] after
    the warm-up.
    """
    import scipy.integrate


    mats = model.assemble(np.atleast_2d(row))
    keep = [model.dofs.index(d) for d in dofs]
    ix = np.ix_(keep, keep)
    M, C, K = mats.M[0][ix], mats.C[0][ix], mats.K[0][ix]
    kb, cb = mats.Kb[0][keep, 0], mats.Cb[0][keep, 0]
    m_inv = np.linalg.inv(M)
    n, zs, z5 = len(keep), dofs.index("zs"), dofs.index("z5")
    p = dict(zip(model.param_names, np.atleast_2d(row)[0], strict=True))
    lo, hi = -p["stroke"] / 2, p["stroke"] / 2
    t = h.t

    def rhs(tt: float, x: np.ndarray) -> np.ndarray:
        q, w = x[:n], x[n:]
        z0, w0 = np.interp(tt, t, h.disp), np.interp(tt, t, h.vel)
        d, r = q[zs] - z0, w[zs] - w0
        f = p["ffric"] * math.tanh(r / p["vfric"])
        if d > hi:
            f += p["kstop"] * (d - hi) + p["cstop"] * r
        elif d < lo:
            f += p["kstop"] * (d - lo) + p["cstop"] * r
        g = np.zeros(n)
        g[zs] = f
        return np.concatenate([w, m_inv @ (kb * z0 + cb * w0 - C @ w - K @ q - g)])

    x0 = np.concatenate([np.linalg.solve(K, kb * h.disp[0]), np.linalg.solve(K, kb * h.vel[0])])
    sol = scipy.integrate.solve_ivp(rhs, (t[0], t[-1]), x0, method=method, t_eval=t, rtol=rtol,
                                    atol=rtol * 1e-3, max_step=max_step)
    if not sol.success:
        raise RuntimeError(f"solve_ivp failed: {sol.message}")
    acc = np.array([rhs(tt, sol.y[:, i])[n + z5] for i, tt in enumerate(t)])
    nw = int(round(warmup * fs))
    aw = apply_weighting("Wk", acc, fs)[nw:]
    travel = (sol.y[zs] - h.disp)[nw:]
    return {"a_w": float(np.sqrt(np.mean(aw**2))), "vdv": float(np.sum(aw**4) / fs) ** 0.25,
            "travel_peak": float(np.abs(travel).max()), "nfev": int(sol.nfev)}


def bench_timedomain(designs: int = 2, repeats: int = 3, *, seed: int = 0, rtol: float = 1e-6,
                     record: dict[str, Any] | None = None) -> str:
    """Time the simulator against ``solve_ivp``; one line of figures.

    The line: ``bench timedomain suspension_seat designs=N seconds=T steps_per_s=S
    ratio_vs_solve_ivp=R max_rel_diff=E``.

    ``T``: the simulator's best CPU time [s] for the ``N`` designs (compilation excluded: a
    first call compiles); ``S``: integration steps per CPU second (designs x steps / T);
    ``R``: solve_ivp's best CPU time (RK45, ``rtol``, ``atol = rtol * 1e-3``) over ``T``,
    the two timed alternately ``repeats`` times; ``E``: the largest relative difference of
    the head a_w of the two over the designs.
    """
    model, h, fs, warm, chans = _setup(record)
    P = bench_designs(model, designs, seed)
    ours = simulate(model, P[:1], {"z0": h}, fs, chans, warmup=warm)  # compiles, if needed
    best_ours = best_ivp = math.inf
    ivp: list[dict[str, float]] = []
    for _ in range(repeats):  # the two sides alternate; the best CPU time of each
        t0 = time.process_time()
        ours = simulate(model, P, {"z0": h}, fs, chans, warmup=warm)
        best_ours = min(best_ours, time.process_time() - t0)
        t0 = time.process_time()
        ivp = [solve_ivp_head(model, P[b], h, fs, warm, ours.info["dofs"], rtol=rtol)
               for b in range(designs)]
        best_ivp = min(best_ivp, time.process_time() - t0)
    steps = designs * (h.t.size - 1) * ours.info["step_s"] ** -1 / fs
    E = max(abs(ours.rms["head"][b] / ivp[b]["a_w"] - 1) for b in range(designs))
    return (f"bench timedomain suspension_seat designs={designs} seconds={best_ours:.4g} "
            f"steps_per_s={steps / best_ours:.4g} ratio_vs_solve_ivp={best_ivp / best_ours:.4g} "
            f"max_rel_diff={E:.3g}")


def accuracy_table(substeps: tuple[int, ...] = (1, 2, 4, 8), *, seed: int = 0,
                   record: dict[str, Any] | None = None, rtol_ref: float = 1e-9
                   ) -> list[dict[str, float]]:
    """Tabulate step size against error, and the simulator's time per step.

    The nominal suspension seat under the GA record, simulated with ``substeps`` steps per
    sample, against solve_ivp (RK45, ``rtol_ref``, steps no
    longer than a sample interval), and the simulator's time per step. One row per
    step: ``h_ms``, relative errors of ``a_w``, ``vdv``, ``travel_peak``, ``us_per_step``.
    """
    model, h, fs, warm, chans = _setup(record)
    P = model.params()
    dofs = simulate(model, P, {"z0": h}, fs, chans, warmup=warm).info["dofs"]
    ref = solve_ivp_head(model, P[0], h, fs, warm, dofs, rtol=rtol_ref, max_step=1 / fs)
    rows = []
    batch = np.repeat(np.asarray(P), 20, axis=0)  # timed on 20 designs: per-call costs shared
    for sub in substeps:
        best = math.inf
        for _ in range(3):
            t0 = time.perf_counter()
            res = simulate(model, batch, {"z0": h}, fs, chans, warmup=warm, substeps=sub)
            best = min(best, time.perf_counter() - t0)
        mine = {"a_w": res.rms["head"][0], "vdv": res.vdv["head"][0],
                "travel_peak": res.peak("travel")[0]}
        rows.append({"h_ms": 1e3 / (fs * sub),
                     **{f"err_{k}": abs(mine[k] / ref[k] - 1) for k in mine},
                     "us_per_step": 1e6 * best / (batch.shape[0] * (h.t.size - 1) * sub)})
    return rows
