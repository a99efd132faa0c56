"""A finished run as an object: optima, history, curves, folder, config.

Modelled on pymoo's ``minimize`` / ``Result`` (``X``, ``F``, ``history``, ``exec_time``):
:func:`seatopt.run.runner.run_experiment` runs (or resumes) one experiment and returns a
:class:`RunResult` built from what it computed; :func:`load_run` reads a run folder back
in a later session, so nobody re-reads Parquet by hand.
"""

from __future__ import annotations

from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd

from seatopt.config import limits
from seatopt.config.optimizer import upgrade_optimizer
from seatopt.config.terms import Grid
from seatopt.design.diagnostics import Diagnostics, VariableSpace, best_position, diagnose
from seatopt.design.experiment import Resolved, load_experiment, objective_text
from seatopt.design.export import Design, design_from_row
from seatopt.design.problem import Problem
from seatopt.design.terms import unit_suffix
from seatopt.errors import ConfigError
from seatopt.model.frequency_response import FrequencyResponse
from seatopt.run.stored import read_record, read_table

if TYPE_CHECKING:
    from matplotlib.figure import Figure
    from numpy.typing import ArrayLike

    from seatopt.config.experiment import Experiment


# The curves stored with every run (Figs. 3-8): from 0.1 Hz, below the bands, so that a
# resonance an optimum pushes under them is seen. A grid of the code, not of a config: built
# with the limits lifted, so that a bad SEATOPT_MAX_GRID_POINTS breaks no command at import.
with limits.lifted():
    CURVE_GRID = Grid(fmin=0.1, fmax=20.0, df=0.01)


def resolve_run(run_dir: str | Path, record: str = "run.json") -> Resolved:
    """Rebuild the experiment of a stored run folder from its ``run.json``.

    Another record with the same ``config`` and ``model_file`` serves too (a Pareto
    front's ``pareto.json``). A relative model path resolves to the model file the run
    recorded, when it is still there; an optimizer block stored in an older form is
    upgraded (:func:`~seatopt.config.optimizer.upgrade_optimizer`).

    Parameters
    ----------
    run_dir : str or Path
        The run folder ``<output>/<experiment>/<run-id>``.
    record : str
        The JSON record in it that holds ``config`` and ``model_file``.

    Returns
    -------
    Resolved
        The experiment the folder was run with.
    """
    info = read_record(Path(run_dir) / record)
    cfg = dict(info["config"])
    cfg["optimizer"] = upgrade_optimizer(cfg.get("optimizer", {}))
    cfg["output"] = str(Path(run_dir).parent.parent)
    model_file = info.get("model_file")
    keep = model_file is not None and Path(model_file).is_file()
    return load_experiment(cfg, model_file=model_file if keep else None)


@dataclass(eq=False, repr=False)
class RunResult:
    """The results of one experiment's run folder.

    Attributes
    ----------
    experiment : Resolved
        The resolved experiment (config, model, variables, terms).
    folder : Path
        The run folder ``<output>/<experiment>/<run-id>``.
    optima : DataFrame
        One row per seed: variables [SI units], the objective, every term, report entry and
        constraint, GA counts; ``attrs["units"]`` the columns' units.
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
    def read(cls, experiment: Resolved, folder: str | Path, *, reused: int = 0) -> RunResult:
        """Read the complete run folder ``folder`` (one with ``run.json``) of ``experiment``."""
        folder = Path(folder)
        need = {"optima": ["seed", "objective", *experiment.names], "history": [], "curves": []}
        frames = {name: read_table(folder / f"{name}.parquet", cols, min_rows=0, limit=False)
                  for name, cols in need.items()}
        return cls(experiment, folder, frames["optima"], frames["history"], frames["curves"],
                   read_record(folder / "run.json", keys=()), reused)

    @classmethod
    def load(cls, folder: str | Path, *, reused: int = 0) -> RunResult:
        """Read a complete run folder (one with ``run.json``), its experiment rebuilt from it."""
        folder = Path(folder)
        if not (folder / "run.json").is_file():
            raise ConfigError("not a finished run folder (no run.json)", file=folder,
                              expected="runs/<experiment>/<run-id>/ as written by `seatopt run`")
        return cls.read(resolve_run(folder), folder, reused=reused)

    # ----------------------------------------------------------------- pymoo-like
    @property
    def config(self) -> Experiment:
        """The validated experiment config (:class:`seatopt.config.experiment.Experiment`)."""
        return self.experiment.config

    @property
    def name(self) -> str:
        """The experiment's name."""
        return self.experiment.config.name

    @property
    def best(self) -> pd.Series:
        """The optima row of the best seed.

        A feasible seed comes first (a constrained run), then the lowest objective, then
        the lowest seed (:func:`~seatopt.design.diagnostics.best_position`).
        """
        return self.optima.iloc[best_position(self.optima)]

    @cached_property
    def diagnostics(self) -> Diagnostics:
        """What the best optimum presses against and where the optimum is flat.

        Active bounds, every constraint's margin and the flat variables
        (:func:`~seatopt.design.diagnostics.diagnose`; ``.lines()`` the text).
        """
        exp = self.experiment
        units = exp.units()
        # every constraint has a limit (the experiment config requires max: or min:)
        limits = {n: t.limit for n, t in exp.constraints.items() if t.limit is not None}
        space = VariableSpace.of(exp, units={n: units.get(n, "") for n in exp.names})
        return diagnose(self.optima, space, limits=limits, units=units)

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
        """The run's seeds, in the order of the optima table."""
        return [int(s) for s in self.optima["seed"]]

    @property
    def exec_time(self) -> float:
        """Sum of the seeds' wall times [s]."""
        return float(self.optima["wall_s"].sum()) if "wall_s" in self.optima else float("nan")

    def design(self, seed: int | None = None) -> Design:
        """Return the optimum of ``seed`` (default: the best) as a :class:`Design` (YAML export)."""
        if seed is None:
            row = self.best
        else:
            rows = self.optima[self.optima["seed"] == seed]
            if rows.empty:
                raise ConfigError(f"the run has no seed {seed}", file=self.folder, field="--seed",
                                  expected=f"one of {self.seeds}")
            row = rows.iloc[0]
        # the run id the folder was written under (the code may have changed since)
        return design_from_row(self.experiment, row, run_dir=self.folder,
                               extra={"run_id": self.info.get("run_id", self.experiment.hash)})

    def frequency_response(self, seeds: list[int] | None = None, *, nominal: bool = True,
                           freq_hz: ArrayLike | None = None) -> FrequencyResponse:
        """Compute the complex response of the nominal seat and of the optima of ``seeds``.

        Parameters
        ----------
        seeds : list of int, optional
            The seeds whose optima to include (default: the best).
        nominal : bool
            Include the nominal seat (the model's parameters) first.
        freq_hz : array_like, optional
            Frequencies [Hz]; default the stored curves' grid (0.1–20 Hz).

        Returns
        -------
        FrequencyResponse
            One design per curve, labelled with its objective value.
        """
        exp = self.experiment
        f = CURVE_GRID.points() if freq_hz is None else np.asarray(freq_hz, float)
        chosen = [int(self.best["seed"])] if seeds is None else list(seeds)
        rows = [self.optima[self.optima["seed"] == s].iloc[0] for s in chosen]
        X = [exp.base[[exp.model.param_index[n] for n in exp.names]]] if nominal else []
        X += [r[exp.names].to_numpy(float) for r in rows]
        y0, u = "", unit_suffix(exp.objective_unit)
        if nominal:
            y0 = f", y = {float(Problem(exp).evaluate(np.asarray(X[0], float)[None, :])[0][0, 0]):.4g}{u}"
        labels = ([f"nominal{y0}"] if nominal else []) + [
            f"seed {s}, y = {float(r['objective']):.4g}{u}" for s, r in zip(chosen, rows, strict=True)]
        params = pd.DataFrame(np.vstack(X), columns=exp.names)
        overrides = {**{k: float(v) for k, v in exp.config.model.parameters.items()},
                     **{c: params[c].to_numpy() for c in params.columns}}
        return exp.model.frequency_response(f, overrides, designs=labels)

    def plot(self, path: str | Path | None = None, seeds: list[int] | None = None) -> Figure:
        """Plot the nominal against the optimum curves (0.1–20 Hz, objective bands shaded).

        Parameters
        ----------
        path : str or Path, optional
            Write the figure there as a PNG.
        seeds : list of int, optional
            The seeds whose optima to plot (default: the best).

        Returns
        -------
        matplotlib.figure.Figure
            The figure.
        """
        from seatopt.plots import response_figure, term_bands  # (matplotlib: on first use)

        fr = self.frequency_response(seeds)
        return response_figure([("", fr)], path, bands=term_bands(self.experiment.terms),
                               title=f"{self.name}: {objective_text(self.config.objective)}")

    def __repr__(self) -> str:
        """Summarise the run: seeds, objective, best, median and worst values, best X."""
        y = self.optima["objective"]
        b = self.best
        xs = ", ".join(f"{n}={b[n]:.10g}" for n in self.experiment.names)
        reused = f", {self.reused} reused" if self.reused else ""
        return (f"RunResult({self.name!r}, {len(y)} seeds{reused}, folder={str(self.folder)!r})\n"
                f"  objective  {objective_text(self.config.objective)}\n"
                f"  best       {y.min():.6g} (seed {int(b['seed'])}), median {y.median():.6g}, "
                f"worst {y.max():.6g}\n"
                f"  X          {xs}")


def load_run(folder: str | Path) -> RunResult:
    """Read a finished run folder back as a :class:`RunResult`."""
    return RunResult.load(folder)
