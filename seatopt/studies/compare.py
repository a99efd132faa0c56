"""Compare seat designs and runs: overlaid curves and a metrics table (``seatopt compare``).

Each item is a run folder (its best seed), a Pareto run folder (its compromise row,
:func:`~seatopt.studies.pareto.compromise_index`), a design file (``seatopt export``), or a
model name or file (its nominal seat). The objective and stored metrics (terms, report entries,
constraints) of an item are evaluated under an experiment: the one given, else the item's
own (a run folder's, or the run a design came from when that folder exists), else that of
another item on the same model; peaks are over the whole 0.1–20 Hz curve.
"""

from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np
import pandas as pd

from seatopt.design.experiment import Resolved, load_experiment, objective_text
from seatopt.design.export import is_design_file, load_design
from seatopt.design.problem import Problem
from seatopt.design.terms import unit_suffix
from seatopt.errors import ConfigError
from seatopt.model.core import Model, load_model
from seatopt.run.result import CURVE_GRID, RunResult, resolve_run
from seatopt.studies.pareto import ParetoResult, is_pareto_folder


@dataclass
class Item:
    """One thing compared: a model, full parameter overrides, a label, its experiment.

    ``kind`` is ``run``, ``design`` or ``model`` (its nominal seat); the label starts with
    it, so that a run and the design exported from it are told apart.
    """

    label: str
    model: Model
    params: dict[str, float]
    experiment: Resolved | None
    kind: str = "model"


# A line style per kind: a design exported from a run draws exactly the run's curve, and
# a dashed line over a solid one shows both.
STYLES = {"run": "-", "design": "--", "model": ":"}


def resolve_item(arg: str) -> Item:
    """Make an item from a run folder, a design file or a model name/file."""
    p = Path(arg)
    if p.is_dir() and is_pareto_folder(p):  # a front: its compromise row
        front = ParetoResult.load(p)
        d = front.design()
        return Item(d.label, front.experiment.model, d.parameters, front.experiment, "run")
    if p.is_dir():
        if not (p / "run.json").is_file():
            raise ConfigError("not a finished run folder (no run.json, nor pareto.json)", file=p,
                              expected="runs/<experiment>/<run-id>/, a design .yaml or a model")
        r = RunResult.load(p)
        d = r.design()
        return Item(f"run {r.name}/{r.folder.name} seed {d.source['seed']}", r.experiment.model,
                    d.parameters, r.experiment, "run")
    if is_design_file(arg):
        d = load_design(arg)
        run = Path(str(d.source.get("run", "")))
        assert d.file is not None  # load_design records the file it read
        if run.name and not run.is_absolute() and (d.file.parent / run / "run.json").is_file():
            run = d.file.parent / run  # relative to the design file (as export writes it)
        exp = (resolve_run(run) if run.name and (run / "run.json").is_file() else
               resolve_run(run, "pareto.json") if run.name and is_pareto_folder(run) else None)
        model = d.load_model()
        src = d.source
        origin = f" ({src['experiment']} seed {src['seed']})" if "experiment" in src and "seed" in src else ""
        # with its run's experiment, the design shows the outputs that experiment adds
        model = exp.model if exp is not None and exp.model.name == model.name else model
        return Item(f"design {arg}{origin}", model, d.parameters, exp, "design")
    model = load_model(arg)
    return Item(f"{model.name} nominal", model, {}, None, "model")


def _distinct(labels: list[str]) -> list[str]:
    """``labels`` with a repeated one numbered (the same run given twice)."""
    seen: dict[str, int] = {}
    out = []
    for lab in labels:
        seen[lab] = seen.get(lab, 0) + 1
        out.append(lab if seen[lab] == 1 else f"{lab} [{seen[lab]}]")
    return out


def _experiment_of(it: Item, items: list[Item], experiment: Resolved | None) -> Resolved | None:
    """Choose the experiment an item is evaluated under.

    The one given, else its own, else that of another item on the same model.
    """
    exp = experiment or it.experiment or next(
        (o.experiment for o in items if o.experiment is not None
         and o.experiment.model.name == it.model.name), None)
    return exp if exp is not None and exp.model.name == it.model.name else None


def metrics_table(items: list[Item], experiment: Resolved | None, responses: list) -> pd.DataFrame:
    """Tabulate the items' metrics, one row per item, in order.

    Objective, terms, report entries and constraints (under its experiment) and peaks (of
    ``responses``, each item's response on the stored curves' grid); ``attrs["units"]`` the
    columns' units.
    """
    rows, units = [], {}
    for it, fr in zip(items, responses, strict=True):
        row: dict[str, Any] = {"item": it.label, "model": it.model.name}
        exp = _experiment_of(it, items, experiment)
        if exp is not None:
            P = it.model.params({**exp.config.model.parameters, **it.params})
            obj = Problem(exp)
            X = np.asarray(P)[:, obj.var_index]
            m = obj.metrics(X)
            row["experiment"] = exp.config.name
            if not obj.vector:  # a front's terms are its objectives: no one number
                row["objective"] = float(obj.combine(m)[0])
            row.update({k: float(v[0]) for k, v in m.items()})
            units.update({k: u for k, u in exp.units().items() if k in row})
        for r in fr.peaks().itertuples():
            row[f"peak_{r.output}"] = r.peak
            row[f"peak_{r.output}_hz"] = r.freq_hz
            units.update({f"peak_{r.output}": fr.units[r.output], f"peak_{r.output}_hz": "Hz"})
        rows.append(row)
    table = pd.DataFrame(rows)
    first = ["item", "model", "experiment", "objective"]
    table = table[[c for c in first if c in table] + [c for c in table if c not in first]]
    table.attrs["units"] = units
    return table


def compare(args: list[str], *, experiment: str | None = None, figure: str | Path | None = None
            ) -> tuple[pd.DataFrame, list[Item]]:
    """Metrics table and (with ``figure``) the overlaid curves of the items ``args``.

    The figure has a panel per output of any item (rows of at most three), one line per
    item, its style by kind (run solid, design dashed, nominal model dotted), the
    objective's bands of the experiment the items are evaluated under shaded.
    """
    from seatopt.plots import Curve, curves_figure, term_bands, ylabels_of  # (matplotlib: on first use)

    if not args:
        raise ConfigError("compare needs at least one run folder, design file or model")
    items = [resolve_item(a) for a in args]
    for it, label in zip(items, _distinct([it.label for it in items]), strict=True):
        it.label = label
    exp = load_experiment(experiment) if experiment else None
    for it in items:  # a nominal seat shows the outputs the experiment it is evaluated under adds
        own = _experiment_of(it, items, exp)
        if it.kind == "model" and own is not None:
            it.model = own.model
    f = CURVE_GRID.points()
    responses = [it.model.frequency_response(f, it.params or None) for it in items]
    table = metrics_table(items, exp, responses)
    if figure is not None:
        unit = unit_suffix(table.attrs["units"].get("objective", ""))
        curves = []
        for i, (it, fr) in enumerate(zip(items, responses, strict=True)):
            y = table["objective"].iloc[i] if "objective" in table else np.nan
            tag = f", y = {float(y):.4g}{unit}" if np.isfinite(y) else ""
            curves.append(Curve(it.label + tag, f, {o: fr[o] for o in fr.outputs},
                                style=f"C{i % 10}{STYLES[it.kind]}"))
        models = list({id(it.model): it.model for it in items}.values())
        ylabels = ylabels_of(*models)
        ref = exp or next((it.experiment for it in items if it.experiment is not None), None)
        bands = [] if ref is None else term_bands(ref.terms)
        title = "compare: " + "; ".join(it.label for it in items)
        if len(title) > 150:
            title = f"compare: {len(items)} items (legends)"
        if ref is not None:
            title += f"\n{ref.config.name}: {objective_text(ref.config.objective)}"
        curves_figure(figure, curves, outputs=list(ylabels), bands=bands, title=title,
                      ylabels=ylabels, key=True)
    return table, items
