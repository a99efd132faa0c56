"""A finished run as an object: optima, history, curves, folder, config.

Modelled on pymoo's ``minimize`` / ``Result`` (``X``, ``F``, ``history``, ``exec_time``):
:func:`run_experiment` runs (or resumes) one experiment and returns a :class:`RunResult`;
:meth:`RunResult.load` reads a run folder back, so nobody re-reads Parquet by hand.
"""

from __future__ import annotations

import json
import shutil
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seatopt.design.experiment import Resolved, objective_text
from seatopt.design.export import Design, design_from_row
from seatopt.model.frequency_response import FrequencyResponse
from seatopt.run.runner import CURVE_GRID, Job, finished_seeds, run_jobs


@dataclass(eq=False, repr=False)
class RunResult:
    """The results of one experiment's run folder.

    Attributes
    ----------
    experiment : Resolved
        The resolved experiment (config, model, variables, bands).
    folder : Path
        The run folder ``<output>/<experiment>/<run-id>``.
    optima : DataFrame
        One row per seed: variables [SI units], objective and band metrics, GA counts.
    history : DataFrame
        Best and mean objective per generation per seed.
    curves : DataFrame
        The stored curves: ``design``, ``seed``, ``is_best``, ``freq_hz``, one column per
        output (0.1–20 Hz, nominal seat and every seed's optimum).
    info : dict
        ``run.json``: provenance, seeds, start and end times.
    reused : int
        Seeds that were already finished in the folder (not recomputed) by this call.
    """

    experiment: Resolved
    folder: Path
    optima: pd.DataFrame
    history: pd.DataFrame
    curves: pd.DataFrame
    info: dict[str, Any]
    reused: int = 0

    @classmethod
    def load(cls, folder: str | Path, *, reused: int = 0) -> RunResult:
        """Read a complete run folder (one with ``run.json``)."""
        from seatopt.errors import ConfigError
        from seatopt.studies.regression import resolve_run

        folder = Path(folder)
        if not (folder / "run.json").is_file():
            raise ConfigError("not a finished run folder (no run.json)", file=folder,
                              expected="runs/<experiment>/<run-id>/ as written by `seatopt run`")
        return cls(resolve_run(folder), folder, pd.read_parquet(folder / "optima.parquet"),
                   pd.read_parquet(folder / "history.parquet"),
                   pd.read_parquet(folder / "curves.parquet"),
                   json.loads((folder / "run.json").read_text()), reused)

    # ----------------------------------------------------------------- pymoo-like
    @property
    def config(self):
        """The validated experiment config (:class:`seatopt.config.schema.Experiment`)."""
        return self.experiment.config

    @property
    def name(self) -> str:
        return self.experiment.config.name

    @property
    def best(self) -> pd.Series:
        """The optima row of the best seed (lowest objective; the first seed on a tie)."""
        return self.optima.loc[self.optima["objective"].idxmin()]

    @property
    def X(self) -> dict[str, float]:  # noqa: N802 - pymoo's name
        """The best design's variables [SI units], by name."""
        b = self.best
        return {n: float(b[n]) for n in self.experiment.names}

    @property
    def F(self) -> float:  # noqa: N802 - pymoo's name
        """The best objective value."""
        return float(self.best["objective"])

    @property
    def seeds(self) -> list[int]:
        return [int(s) for s in self.optima["seed"]]

    @property
    def exec_time(self) -> float:
        """Sum of the seeds' wall times [s]."""
        return float(self.optima["wall_s"].sum()) if "wall_s" in self.optima else float("nan")

    def design(self, seed: int | None = None) -> Design:
        """The optimum of ``seed`` (default: the best) as a :class:`Design` (YAML export)."""
        if seed is None:
            row = self.best
        else:
            rows = self.optima[self.optima["seed"] == seed]
            if rows.empty:
                raise KeyError(f"no seed {seed} in {self.folder}; seeds are {self.seeds}")
            row = rows.iloc[0]
        return design_from_row(self.experiment, row, run_dir=self.folder)

    def frequency_response(self, seeds: list[int] | None = None, *, nominal: bool = True,
                           freq_hz=None) -> FrequencyResponse:
        """Complex response of the nominal seat and of the optima of ``seeds`` (default:
        the best), on the stored curves' grid (0.1–20 Hz) unless ``freq_hz`` is given."""
        exp = self.experiment
        f = CURVE_GRID.points() if freq_hz is None else np.asarray(freq_hz, float)
        chosen = [int(self.best["seed"])] if seeds is None else list(seeds)
        rows = [self.optima[self.optima["seed"] == s].iloc[0] for s in chosen]
        X = [exp.base[[exp.model.param_index[n] for n in exp.names]]] if nominal else []
        X += [r[exp.names].to_numpy(float) for r in rows]
        y0 = ""
        if nominal:
            from seatopt.design.problem import Problem

            obj = Problem(exp)
            y0 = f", y = {float(obj(np.asarray(X[0], float)[None, :])[0]):.4g}"
        labels = ([f"nominal{y0}"] if nominal else []) + [
            f"seed {s}, y = {float(r['objective']):.4g}" for s, r in zip(chosen, rows, strict=True)]
        params = pd.DataFrame(np.vstack(X), columns=exp.names)
        overrides = {**{k: float(v) for k, v in exp.config.model.parameters.items()},
                     **{c: params[c].to_numpy() for c in params.columns}}
        return exp.model.frequency_response(f, overrides, designs=labels)

    def plot(self, path: str | Path | None = None, seeds: list[int] | None = None):
        """Nominal against optimum curves (0.1–20 Hz, bands shaded); PNG if ``path``."""
        from seatopt.plots import Band, response_figure

        obj = self.config.objective
        bands = [Band(b.output, b.fmin, b.fmax, f"{d} band {b.fmin:g}–{b.fmax:g} Hz")
                 for d, b in obj.bands.items()]
        fr = self.frequency_response(seeds)
        return response_figure([(self.name, fr)], path, bands=bands,
                               title=f"{self.name}: {objective_text(obj)}")

    def __repr__(self) -> str:
        y = self.optima["objective"]
        b = self.best
        xs = ", ".join(f"{n}={b[n]:.10g}" for n in self.experiment.names)
        reused = f", {self.reused} reused" if self.reused else ""
        return (f"RunResult({self.name!r}, {len(y)} seeds{reused}, folder={str(self.folder)!r})\n"
                f"  objective  {objective_text(self.config.objective)}\n"
                f"  best       {y.min():.6g} (seed {int(b['seed'])}), median {y.median():.6g}, "
                f"worst {y.max():.6g}\n"
                f"  X          {xs}")


def run_experiment(source: str | Path | dict, *, seeds: list[int] | tuple[int, ...] | None = None,
                   overrides: dict[str, Any] | None = None, out: str | Path | None = None,
                   fresh: bool = False, workers: int = 1,
                   progress: Callable[[str], None] | None = print) -> RunResult:
    """Run (or resume) one experiment and return its :class:`RunResult`.

    Parameters
    ----------
    source : str, Path or dict
        Experiment name, file or mapping (as :func:`seatopt.load_experiment`).
    seeds : sequence of int, optional
        Seeds to run (default: the file's).
    overrides : dict, optional
        Dotted field paths to values, e.g. ``{"objective.w1": 0.3}``.
    out : path, optional
        Root of the run folders (default: the config's ``output``, ``runs``).
    fresh : bool
        Delete the run folder first: recompute every seed.
    workers : int
        Processes; results do not depend on it.
    """
    ov = dict(overrides or {})
    if out is not None:
        ov["output"] = str(out)
    job = Job(source if isinstance(source, dict) else str(source), overrides=ov or None,
              seeds=tuple(seeds) if seeds is not None else None)
    exp = job.resolve()
    if fresh:
        shutil.rmtree(exp.run_dir, ignore_errors=True)
    reused = len(finished_seeds(exp))
    (exp,) = run_jobs([job], workers=workers, progress=progress)
    return RunResult.load(exp.run_dir, reused=reused)


def load_run(folder: str | Path) -> RunResult:
    """Read a finished run folder back as a :class:`RunResult`."""
    return RunResult.load(folder)
