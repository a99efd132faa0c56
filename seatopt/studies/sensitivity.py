"""Sensitivity and tolerance of a design: local elasticities and a tolerance Monte Carlo.

For a design ``x`` (one value per design variable) and a problem-like object with
``evaluate(X) -> (F, G)`` (pymoo's convention, ``G <= 0`` feasible),
``values(X, names) -> {name: (B,)}``, ``objective_names`` and ``constraint_names``
(:class:`seatopt.design.problem.Problem` has them):

* **Elasticities** ``e = d ln y / d ln x_i`` of every objective column and every
  constraint value, per variable, by central differences in log space:
  ``e = (y(x_i e^h) - y(x_i e^-h)) / (2 h y(x))`` with the step ``h`` (default
  :data:`STEP` = 1e-3, stored with every row). The truncation error is ``O(h^2)``
  (about 1e-6 relative for a smooth ``y``); rounding ``O(eps / h)``. ``dy_dlnx``, the
  numerator over ``2 h``, is stored too. A variable at 0 has no log-space neighbour and a
  value at 0 no relative change: both rows carry ``elasticity`` NaN and a ``status`` that
  says which (never a silent inf/NaN); a non-finite evaluation is reported the same way.
* **One-at-a-time tolerance** (for the tornado figure): ``y`` at ``x_i (1 - t)`` and
  ``x_i (1 + t)``, the others nominal, as ``minus_tol`` / ``plus_tol``.
* **Tolerance Monte Carlo**: every variable varied independently and uniformly within
  ``x_i (1 +- t)`` (``t`` relative, default 0.1), ``N`` samples drawn at once from
  ``numpy.random.default_rng(seed)`` (one ``uniform(-1, 1, (N, n_var))`` call, so the
  samples do not depend on the batch size), evaluated in batches of ``batch`` rows. Per
  quantity: mean, standard deviation, p5, p50, p95 (``numpy.percentile``, linear), min,
  max; per constraint the share of samples with ``G > 0`` (it breaks), and the share
  breaking any.

Integer variables (the GA's are integers) are evaluated at the perturbed, non-integer
values: the model is continuous in every parameter, and a manufactured spring or damper
varies continuously.

:class:`SensitivityResult` holds both studies; :meth:`SensitivityResult.to_pandas` gives
the two tables, :meth:`SensitivityResult.write` the file ``sensitivity.parquet`` (both
tables, a ``table`` column telling them apart, units in the Parquet metadata),
:meth:`SensitivityResult.read` reads it back and :func:`tornado_figure` draws the tornado
chart.

Of a run or a design file (``seatopt sensitivity``): :func:`run_design` (the optimum of a
seed of a :class:`~seatopt.run.result.RunResult`) and :func:`design_point` (a
:class:`~seatopt.design.export.Design` under an experiment) give the design vector and its
label; :func:`study` computes and :func:`write_outputs` writes ``sensitivity.parquet`` and
``tornado.png`` into a folder.
"""

from __future__ import annotations

import textwrap
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any, Protocol

import numpy as np
import pandas as pd

from seatopt.config import limits
from seatopt.design.diagnostics import best_position
from seatopt.design.problem import Problem
from seatopt.errors import ConfigError
from seatopt.io import read_metadata, write_parquet
from seatopt.plots import maybe_save, plt
from seatopt.run.runner import units as run_units

if TYPE_CHECKING:
    from matplotlib.figure import Figure

STEP = 1e-3  # log-space step h of the central differences
TOLERANCE = 0.1  # relative manufacturing tolerance +-t
SAMPLES = 1000
BATCH = 256


class ProblemLike(Protocol):
    """What the studies need of a design problem (:class:`~seatopt.design.problem.Problem`)."""

    objective_names: list[str]
    constraint_names: list[str]

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return the objectives F (B, n_obj) and the constraints G (B, n_constr) of ``X``."""
        ...

    def values(self, X: np.ndarray, names: list[str] | None = None) -> dict[str, np.ndarray]:
        """Return every named term, report entry and constraint of ``X`` (B,) by name."""
        ...


def _quantities(problem: ProblemLike, X: np.ndarray) -> tuple[dict[str, np.ndarray], np.ndarray]:
    """Every objective column and constraint value of designs ``X``, and G."""
    F, G = problem.evaluate(X)
    out = {n: np.asarray(F[:, j], float) for j, n in enumerate(problem.objective_names)}
    if problem.constraint_names:
        vals = problem.values(X, list(problem.constraint_names))
        out.update({n: np.asarray(vals[n], float) for n in problem.constraint_names})
    return out, np.asarray(G, float)


def _kinds(problem: ProblemLike) -> dict[str, str]:
    return {**{n: "objective" for n in problem.objective_names},
            **{n: "constraint" for n in problem.constraint_names}}


def _elasticity_row(y0: float, ym: float, yp: float, x: float, h: float) -> tuple[float, float, str]:
    if x == 0:
        return float("nan"), float("nan"), "variable at 0: no log-space step, elasticity undefined"
    if not (np.isfinite(ym) and np.isfinite(yp) and np.isfinite(y0)):
        return float("nan"), float("nan"), "not finite at the design or a neighbour"
    d = (yp - ym) / (2 * h)
    if y0 == 0:
        return d, float("nan"), "value is 0: elasticity undefined (see dy_dlnx)"
    return d, d / y0, "ok"


def elasticities(problem: ProblemLike, x: Sequence[float] | np.ndarray, names: Sequence[str], *,
                 step: float = STEP, tolerance: float = TOLERANCE) -> pd.DataFrame:
    """Local elasticities ``d ln y / d ln x_i`` and the one-at-a-time +-tolerance values.

    Parameters
    ----------
    problem : ProblemLike
    x : sequence of float
        The design [SI units], in ``names`` order (the problem's variable order).
    names : sequence of str
        The variable names.
    step : float
        Log-space step ``h`` (the design is evaluated at ``x_i e^{+-h}``).
    tolerance : float
        Relative tolerance ``t`` of the one-at-a-time values ``y(x_i (1 +- t))``.

    Returns
    -------
    DataFrame
        One row per (quantity, variable): ``quantity``, ``kind`` (objective/constraint),
        ``variable``, ``x``, ``step``, ``nominal`` (y at x), ``minus``/``plus`` (y at
        ``x_i e^{-+h}``), ``dy_dlnx``, ``elasticity``, ``tolerance``, ``minus_tol``,
        ``plus_tol``, ``status``.
    """
    x0 = np.asarray(x, float)
    n = x0.size
    if len(names) != n:
        raise ValueError(f"{len(names)} names for {n} variables")
    if not step > 0:
        raise ValueError("the step h must be > 0")
    # One batch: the design, then for each variable e^-h, e^+h, (1 - t), (1 + t).
    factors = np.array([np.exp(-step), np.exp(step), 1 - tolerance, 1 + tolerance])
    X = np.repeat(x0[None, :], 1 + 4 * n, axis=0)
    for i in range(n):
        X[1 + 4 * i:5 + 4 * i, i] = x0[i] * factors
    q, _ = _quantities(problem, X)
    kinds = _kinds(problem)
    rows = []
    for name, y in q.items():
        y0 = float(y[0])
        for i, var in enumerate(names):
            ym, yp, yl, yh = (float(v) for v in y[1 + 4 * i:5 + 4 * i])
            d, e, status = _elasticity_row(y0, ym, yp, float(x0[i]), step)
            rows.append({"quantity": name, "kind": kinds[name], "variable": var, "x": float(x0[i]),
                         "step": step, "nominal": y0, "minus": ym, "plus": yp, "dy_dlnx": d,
                         "elasticity": e, "tolerance": tolerance, "minus_tol": yl, "plus_tol": yh,
                         "status": status})
    return pd.DataFrame(rows)


def tolerance_samples(x: Sequence[float] | np.ndarray, *, tolerance: float = TOLERANCE,
                      samples: int = SAMPLES, seed: int = 0) -> np.ndarray:
    """Draw the Monte Carlo designs: ``x_i (1 + t u)``, ``u ~ U(-1, 1)`` independent.

    Shape (samples, n_var), from one draw of ``numpy.random.default_rng(seed)``.
    """
    x0 = np.asarray(x, float)
    if samples < 1:
        raise ValueError("samples must be >= 1")
    if not 0 <= tolerance < 1:
        raise ValueError("the tolerance is relative: 0 <= t < 1")
    u = np.random.default_rng(seed).uniform(-1.0, 1.0, size=(samples, x0.size))
    return x0[None, :] * (1.0 + tolerance * u)


def tolerance_study(problem: ProblemLike, x: Sequence[float] | np.ndarray, *, tolerance: float = TOLERANCE,
                    samples: int = SAMPLES, seed: int = 0,
                    batch: int = BATCH) -> tuple[pd.DataFrame, dict[str, np.ndarray]]:
    """Run the tolerance Monte Carlo (see the module docstring).

    Parameters
    ----------
    problem : ProblemLike
    x : sequence of float
        The nominal design [SI units].
    tolerance : float
        Relative half-width ``t`` of the uniform distribution of every variable.
    samples : int
    seed : int
        Seed of ``numpy.random.default_rng``.
    batch : int
        Designs per evaluation call (the results do not depend on it).

    Returns
    -------
    table : DataFrame
        One row per quantity: ``quantity``, ``kind``, ``nominal``, ``mean``, ``std``,
        ``p5``, ``p50``, ``p95``, ``min``, ``max``, ``share_broken`` (constraints; NaN for
        objectives), ``n_finite``, ``tolerance``, ``samples``, ``seed``; then a row
        ``quantity="any constraint"`` with the share breaking any (when there are
        constraints).
    values : dict
        The sampled designs ``"X"`` (samples, n_var), every quantity's values (samples,)
        and ``"G"`` (samples, n_constr).
    """
    if batch < 1:
        raise ValueError("batch must be >= 1")
    X = tolerance_samples(x, tolerance=tolerance, samples=samples, seed=seed)
    q0, _ = _quantities(problem, np.asarray(x, float)[None, :])
    parts: list[tuple[dict[str, np.ndarray], np.ndarray]] = [
        _quantities(problem, X[i:i + batch]) for i in range(0, samples, batch)]
    values = {n: np.concatenate([p[0][n] for p in parts]) for n in q0}
    G = np.concatenate([p[1] for p in parts], axis=0)
    kinds = _kinds(problem)
    rows = []
    cidx = {n: j for j, n in enumerate(problem.constraint_names)}
    for name, v in values.items():
        fin = v[np.isfinite(v)]
        stats = dict(mean=float(fin.mean()), std=float(fin.std()),
                     **{f"p{p}": float(np.percentile(fin, p)) for p in (5, 50, 95)},
                     min=float(fin.min()), max=float(fin.max())) if fin.size else \
            dict.fromkeys(("mean", "std", "p5", "p50", "p95", "min", "max"), float("nan"))
        share = float(np.mean(G[:, cidx[name]] > 0)) if name in cidx else float("nan")
        rows.append({"quantity": name, "kind": kinds[name], "nominal": float(q0[name][0]), **stats,
                     "share_broken": share, "n_finite": int(fin.size), "tolerance": tolerance,
                     "samples": samples, "seed": seed})
    if problem.constraint_names:
        rows.append({"quantity": "any constraint", "kind": "constraint",
                     "share_broken": float(np.mean(np.any(G > 0, axis=1))), "n_finite": samples,
                     "tolerance": tolerance, "samples": samples, "seed": seed})
    return pd.DataFrame(rows), {"X": X, "G": G, **values}


@dataclass
class SensitivityResult:
    """Elasticities and the tolerance study of one design.

    Attributes
    ----------
    elasticity : DataFrame
        :func:`elasticities`.
    tolerance : DataFrame
        :func:`tolerance_study`'s table.
    names : list of str
        The variables, in the problem's order.
    x : ndarray
        The design [SI units].
    units : dict
        Unit per variable and quantity (``{"k1v": "N/m", "head_a_w": "m/s^2"}``).
    label : str
        What the design is (``"harsha9_comfort_roadC seed 0 optimum"``).
    """

    elasticity: pd.DataFrame
    tolerance: pd.DataFrame
    names: list[str]
    x: np.ndarray
    units: dict[str, str] = field(default_factory=dict)
    label: str = ""

    def to_pandas(self) -> dict[str, pd.DataFrame]:
        """Return the two tables of ``sensitivity.parquet``: ``{"elasticity": ..., "tolerance": ...}``.

        Each has a ``unit`` column (the quantity's) and, for elasticities, ``x_unit``.
        """
        e = self.elasticity.copy()
        e.insert(3, "x_unit", [self.units.get(v, "") for v in e["variable"]])
        e.insert(2, "unit", [self.units.get(q, "") for q in e["quantity"]])
        t = self.tolerance.copy()
        t.insert(2, "unit", [self.units.get(q, "1" if q == "any constraint" else "") for q in t["quantity"]])
        return {"elasticity": e, "tolerance": t}

    def write(self, path: str | Path, metadata: Mapping[str, Any] | None = None) -> Path:
        """Write ``sensitivity.parquet`` atomically: both tables stacked.

        The column ``table`` names each row's table. Columns of one unit carry it in their
        field metadata; the value columns (``nominal``, ``minus``, ``mean``, ...) are in the
        row's ``unit``.
        """
        tables = self.to_pandas()
        frame = pd.concat([t.assign(table=k) for k, t in tables.items()], ignore_index=True)
        frame = frame[["table", *[c for c in frame.columns if c != "table"]]]
        units = {"step": "1", "elasticity": "1", "tolerance": "1", "share_broken": "1",
                 "n_finite": "1", "samples": "1"}
        per_row = ["nominal", "minus", "plus", "minus_tol", "plus_tol", "dy_dlnx", "mean", "std",
                   "p5", "p50", "p95", "min", "max"]
        units.update({c: "see column unit" for c in per_row})
        units["x"] = "see column x_unit"
        meta = {"label": self.label, "variables": self.names, "x": self.x.tolist(),
                "units_of": self.units, **(metadata or {})}
        return write_parquet(frame, path, units=units, metadata=meta)

    @classmethod
    def read(cls, path: str | Path) -> SensitivityResult:
        """Read back a ``sensitivity.parquet`` written by :meth:`write`.

        The tables come without their ``unit`` columns; the units, variables, design and
        label from the metadata.
        """
        path = Path(path)
        try:
            frame, meta = pd.read_parquet(path), read_metadata(path)
            tables = {k: frame[frame["table"] == k].drop(columns=["table", "unit", "x_unit"], errors="ignore")
                      .dropna(axis=1, how="all").reset_index(drop=True) for k in ("elasticity", "tolerance")}
            names, x, units = list(meta["variables"]), np.asarray(meta["x"], float), dict(meta["units_of"])
        except (OSError, ValueError, KeyError) as exc:
            raise ConfigError(f"not a sensitivity table written by seatopt ({type(exc).__name__})",
                              file=path, expected="sensitivity.parquet from `seatopt sensitivity`") from None
        return cls(tables["elasticity"], tables["tolerance"], names, x, units, str(meta.get("label", "")))


def sensitivity(problem: ProblemLike, x: Sequence[float] | np.ndarray, names: Sequence[str], *,
                units: Mapping[str, str] | None = None, label: str = "", step: float = STEP,
                tolerance: float = TOLERANCE, samples: int = SAMPLES, seed: int = 0,
                batch: int = BATCH) -> SensitivityResult:
    """Elasticities and the tolerance study of design ``x`` (see the module docstring).

    Parameters
    ----------
    problem : ProblemLike
    x : sequence of float
        The design [SI units], in ``names`` order.
    names : sequence of str
    units : mapping, optional
        Unit per variable and quantity, for tables and figure labels.
    label : str
    step, tolerance, samples, seed, batch
        As :func:`elasticities` and :func:`tolerance_study`.

    Returns
    -------
    SensitivityResult
    """
    e = elasticities(problem, x, names, step=step, tolerance=tolerance)
    t, _ = tolerance_study(problem, x, tolerance=tolerance, samples=samples, seed=seed, batch=batch)
    return SensitivityResult(e, t, list(names), np.asarray(x, float), dict(units or {}), label)


def tornado_figure(result: SensitivityResult, path: str | Path | None = None, *,
                   max_variables: int = 12) -> Figure:
    """Draw a tornado chart: per quantity (objective, then each constraint) one panel.

    Per variable one bar pair, the change of the quantity [%] with that variable at
    ``x (1 - t)`` and ``x (1 + t)``, the others nominal; variables sorted by the
    objective's largest change (largest at the top). Written as PNG to ``path`` when given.

    Returns
    -------
    matplotlib.figure.Figure
    """
    e = result.elasticity
    quantities = list(dict.fromkeys(e["quantity"]))
    t = float(e["tolerance"].iloc[0])
    first = e[e["quantity"] == quantities[0]]
    with np.errstate(divide="ignore", invalid="ignore"):
        swing = np.maximum(abs(first["minus_tol"] / first["nominal"] - 1),
                           abs(first["plus_tol"] / first["nominal"] - 1)).to_numpy()
    order = [first["variable"].iloc[i] for i in np.argsort(-np.nan_to_num(swing, nan=-1.0), kind="stable")]
    order = order[:max_variables]
    n = len(quantities)
    fig, axes = plt.subplots(1, n, figsize=(max(7.0, 3.6 * n + 1.2), 0.36 * len(order) + 2.0), sharey=True,
                             squeeze=False)
    ypos = np.arange(len(order))[::-1]
    for ax, qn in zip(axes[0], quantities, strict=True):
        rows = e[e["quantity"] == qn].set_index("variable").loc[order]
        y0 = rows["nominal"].iloc[0]
        with np.errstate(divide="ignore", invalid="ignore"):
            lo = 100 * (rows["minus_tol"].to_numpy() / y0 - 1)
            hi = 100 * (rows["plus_tol"].to_numpy() / y0 - 1)
        if y0 == 0 or not np.isfinite(y0):
            ax.text(0.5, 0.5, "nominal value 0:\nrelative change undefined", ha="center", va="center",
                    transform=ax.transAxes, fontsize=8.5, color="0.35")
            lo = hi = np.zeros(len(order))
        ax.barh(ypos, lo, height=0.38, align="edge", color="#4c72b0",
                label=f"variable × {1 - t:g}, the others nominal")
        ax.barh(ypos - 0.38, hi, height=0.38, align="edge", color="#dd8452",
                label=f"variable × {1 + t:g}, the others nominal")
        ax.axvline(0, color="0.3", lw=0.8)
        unit = result.units.get(qn, "")
        unit_text = f" {unit}" if unit and unit != "1" else ""
        kind = rows["kind"].iloc[0]
        head = qn if qn == kind else f"{qn} ({kind})"
        ax.set_title(f"{head}\nnominal {y0:.4g}{unit_text}", fontsize=9)
        ax.set_xlabel(f"change of {qn} [%]", fontsize=9)
        ax.grid(axis="x", alpha=0.3)
        lim = np.nanmax(np.abs(np.r_[lo, hi]))
        lim = lim if np.isfinite(lim) and lim > 0 else 1.0
        ax.set_xlim(-1.15 * lim, 1.15 * lim)
    labels = [f"{v} [{result.units[v]}]" if result.units.get(v) else v for v in order]
    axes[0][0].set_yticks(ypos)
    axes[0][0].set_yticklabels(labels, fontsize=9)
    handles, names = axes[0][0].get_legend_handles_labels()
    fig.legend(handles, names,
               loc="lower center", ncol=2, fontsize=8, frameon=False)
    label = f": {result.label}" if result.label else ""
    # wrapped to the figure's width (about 12 characters per inch at 10 pt): a long run name
    # must not run off the page
    title = textwrap.fill(f"One-at-a-time ±{t:.0%} tolerance{label}", width=int(fig.get_figwidth() * 12))
    fig.suptitle(title, fontsize=10)
    fig.tight_layout(rect=(0, 0.07, 1, 1))
    return maybe_save(fig, path)


# --------------------------------------------------------------------------- of a run or a design

FILES = ("sensitivity.parquet", "tornado.png")


def check_options(*, tolerance: float, samples: int, step: float = STEP, seed: int = 0) -> None:
    """Refuse a tolerance outside ``0 < t < 1``, a bad sample count, step or seed (one line each).

    The sample count lies in 1 .. the resource limit ``samples``; the step in 0 < h < 0.5;
    the seed of the Monte Carlo stream in 0 .. 2**63 - 1 (stored as int64, as a run's seeds).
    """
    if isinstance(seed, bool) or not isinstance(seed, (int, np.integer)) or not 0 <= seed <= limits.INT64_MAX:
        raise ConfigError("the Monte Carlo seed must be a whole number in 0 .. 2**63 - 1", field="--seed",
                          found=str(seed))
    if not (np.isfinite(tolerance) and 0 < tolerance < 1):
        raise ConfigError("the tolerance is relative: 0 < t < 1 (0.1 is +-10%)", field="--tolerance",
                          found=str(tolerance))
    cap = limits.get("samples")
    if isinstance(samples, bool) or not isinstance(samples, (int, np.integer)):
        raise ConfigError("--samples must be a whole number", field="--samples", found=repr(samples))
    if not 1 <= samples <= cap:
        raise ConfigError(f"--samples must lie in 1 .. {cap}" + (
            f" (a resource limit; lift it with the environment variable {limits.env('samples')}=N)"
            if samples > cap else ""), field="--samples", found=str(samples))
    if not (np.isfinite(step) and 0 < step < 0.5):
        raise ConfigError("the log-space step must lie in 0 < h < 0.5", field="--step", found=str(step))


def seed_position(optima: pd.DataFrame, seed: int | None, field: str = "--seed") -> int:
    """Return the position of ``seed``'s row of ``optima`` (default: the best row).

    The best row is :func:`~seatopt.design.diagnostics.best_position`'s; a seed the run
    does not have is one line naming the option ``field``.
    """
    if seed is None:
        return best_position(optima)
    hits = np.flatnonzero(optima["seed"].to_numpy() == seed)
    if hits.size == 0:
        raise ConfigError(f"the run has no seed {seed}", field=field,
                          expected=f"one of {sorted(int(s) for s in optima['seed'])}")
    return int(hits[0])


def run_design(run: Any, seed: int | None = None) -> tuple[Any, np.ndarray, str]:
    """Return ``(experiment, design vector [SI units], label)`` of a run's optimum.

    The optimum of ``seed`` (default: the best,
    :func:`~seatopt.design.diagnostics.best_position`) of a
    :class:`~seatopt.run.result.RunResult`.
    """
    row = run.optima.iloc[seed_position(run.optima, seed, "--run-seed")]
    exp = run.experiment
    x = row[exp.names].to_numpy(float)
    if not np.isfinite(x).all():  # a tampered optima.parquet: name it, not "design 0"
        bad = exp.names[int(np.flatnonzero(~np.isfinite(x))[0])]
        raise ConfigError(f"the optimum of seed {int(row['seed'])} has {bad} = {x[exp.names.index(bad)]}",
                          file=Path(run.folder) / "optima.parquet", field=bad,
                          expected="a finite value (the table seatopt wrote)")
    return exp, x, f"{exp.config.name} seed {int(row['seed'])} optimum"


def design_point(design: Any, exp: Any) -> tuple[np.ndarray, str]:
    """Return ``(design vector [SI units], label)`` of a design under an experiment.

    ``design`` is a :class:`~seatopt.design.export.Design`, ``exp`` a resolved experiment;
    the vector holds the design's values of the experiment's variables (a variable it
    does not set keeps the experiment's value). The design must be of the
    experiment's model, and every other parameter it sets must equal the experiment's value
    (the problem would not see it otherwise).
    """
    m = exp.model
    own = design.load_model()
    if own.name != m.name or not set(own.param_names) <= set(m.param_names):
        raise ConfigError(f"the design is of model {own.name!r}, the experiment "
                          f"{exp.config.name!r} of {m.name!r}", file=design.file, field="model",
                          expected=f"a design of {m.name!r}")
    for n, v in design.parameters.items():
        if n not in exp.names and not np.isclose(v, exp.base[m.param_index[n]], rtol=1e-12, atol=0):
            raise ConfigError(f"the design sets {n} = {v:g} {m.parameter_unit(n)}, which experiment "
                              f"{exp.config.name!r} fixes at {exp.base[m.param_index[n]]:g}",
                              file=design.file, field=f"parameters.{n}",
                              expected=f"an experiment with {n} as a variable or at this value")
    x = np.array([design.parameters.get(n, exp.base[m.param_index[n]]) for n in exp.names], float)
    return x, design.label


def study(exp: Any, x: Sequence[float] | np.ndarray, *, label: str = "", tolerance: float = TOLERANCE,
          samples: int = SAMPLES, seed: int = 0, step: float = STEP) -> SensitivityResult:
    """Run :func:`sensitivity` of design ``x`` [SI units] under the resolved experiment ``exp``.

    With its :class:`~seatopt.design.problem.Problem` and the run's units.
    """
    check_options(tolerance=tolerance, samples=samples, step=step, seed=seed)
    x = _design_vector(exp, x)
    return sensitivity(Problem(exp), x, exp.names, units=run_units(exp), label=label, step=step,
                       tolerance=tolerance, samples=samples, seed=seed)


def _design_vector(exp: Any, x: Any) -> np.ndarray:
    """``x`` as the experiment's design vector [SI units], refused unless the model can hold it."""
    try:
        v = np.asarray(x, dtype=float)
    except (TypeError, ValueError):
        raise ConfigError("the design is not numbers", field="x", found=repr(x)[:60]) from None
    if v.shape != (len(exp.names),):
        raise ConfigError(f"the design has shape {v.shape}, the experiment {len(exp.names)} variables",
                          field="x", expected=f"shape ({len(exp.names)},): {', '.join(exp.names)}")
    exp.model.params({n: v[j] for j, n in enumerate(exp.names)})  # admissible, or a ModelError
    return v


def write_outputs(result: SensitivityResult, folder: str | Path,
                  metadata: Mapping[str, Any] | None = None) -> list[Path]:
    """Write ``sensitivity.parquet`` and ``tornado.png`` into ``folder`` (atomically)."""
    folder = Path(folder)
    out = [result.write(folder / FILES[0], metadata)]
    tornado_figure(result, folder / FILES[1])  # written and closed
    return [*out, folder / FILES[1]]
