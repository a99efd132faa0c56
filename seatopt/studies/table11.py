"""Studies: run a set of experiments and compare them with the paper (``seatopt table11``).

Outputs in the study folder (``runs/table11/`` by default):

* ``table11.parquet``: one row per Table 11 objective, ours (best over seeds, with median
  and worst) beside the paper's values.
* ``optima.parquet``: the best optimal variables of every cell and model, beside the
  paper's Tables 7–10 where it has them.
* ``replay.parquet``: the paper's published optima evaluated through our model, beside
  the transmissibility values the paper reports for them.
* ``table11.md``: the comparison as text; ``fig3.png`` … ``fig8.png``: the figures.

Columns are named by the models (``harsha9``, ``headrest10``) and carry their units;
``study.json`` names every file relative to the study folder. :func:`run_study` returns a
:class:`StudyResult` built from the runs it made (or resumed).
"""

from __future__ import annotations

import os
import re
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
import pandas as pd

from seatopt.config import paths
from seatopt.design.experiment import Resolved, objective_text
from seatopt.design.problem import Problem
from seatopt.errors import ConfigError
from seatopt.io import check_output_folder, provenance, write_json, write_parquet, write_text
from seatopt.plots import Curve, curves_figure, term_bands, ylabels_of
from seatopt.run.result import RunResult
from seatopt.run.runner import Job, check_writable, run_resolved
from seatopt.studies.replay import fixed, paper_optima_rows
from seatopt.studies.study_spec import Study, load_best_known, load_study

SUCCESS_RTOL = 0.01  # a seed "finds the optimum" when within 1% of the best known value


@dataclass(frozen=True)
class StudyResult:
    """A finished study: its folder, tables, figures and the runs they come from.

    Attributes
    ----------
    folder : Path
    table, optima, replay : DataFrame
        ``table11.parquet``, ``optima.parquet``, ``replay.parquet`` (units in ``attrs``).
    runs : dict
        Experiment name -> its :class:`~seatopt.run.result.RunResult`.
    figures : list of Path
    report : str
        ``table11.md``.
    """

    folder: Path
    table: pd.DataFrame
    optima: pd.DataFrame
    replay: pd.DataFrame
    runs: dict[str, RunResult]
    figures: list[Path]
    report: str


def _summary(run: RunResult, known: dict[str, dict]) -> dict:
    exp, optima = run.experiment, run.optima
    y = optima["objective"].to_numpy()
    best = optima.loc[optima["objective"].idxmin()]
    entry = known.get(exp.config.name)
    # Only a value computed for this very config (same hash) counts as known.
    ref = float(entry["value"]) if entry and entry.get("problem_hash") == exp.problem_hash else np.inf
    best_known = min(ref, float(y.min()))
    return {"exp": exp, "run": run, "optima": optima, "best": best, "y": y, "best_known": best_known,
            # equal to rounding (the evaluator's last bits) is still the independent optimiser's value
            "best_known_source": "independent optimiser" if ref <= y.min() * (1 + 1e-9) else "this run",
            "success": float(np.mean(y <= best_known * (1 + SUCCESS_RTOL)))}


def run_study(study_name: str | Path = "table11", *, out: str | Path = "runs/table11",
              runs_root: str | Path | None = None, seeds: list[int] | None = None,
              workers: int = 1, fresh: bool = False,
              progress: Callable[[str], None] | None = print) -> StudyResult:
    """Run every experiment of a study, then write its tables, figures and report.

    Parameters
    ----------
    study_name : str or Path
        Study name (``table11``) or file.
    out : path
        Folder for the study's outputs.
    runs_root : path, optional
        Where the experiments' run folders go (default: each experiment's ``output``).
    seeds : list of int, optional
        Override every experiment's seeds.
    workers : int
        Processes.
    fresh : bool
        Delete the experiments' existing run folders first, once their locks are held (no resume).
    """
    study, study_file = load_study(study_name)
    out = Path(out)
    check_output_folder(out)  # the study's folder too: refused before hours of runs
    overrides = {"output": str(runs_root)} if runs_root is not None else None
    exps = [Job(str(paths.resolve(n, "experiments")), overrides=overrides,
                seeds=tuple(seeds) if seeds else None).resolve() for n in study.experiments()]
    for e in exps:
        check_writable(e)
    runs = run_resolved(exps, workers=workers, progress=progress, fresh=fresh)
    reused = sum(r.reused for r in runs)
    if reused and progress:
        progress(f"reused {reused} finished seeds; --fresh to recompute")
    known = load_best_known(study_file)
    s = {r.name: _summary(r, known) for r in runs}

    rows = []
    for r in study.rows:
        h, p = s[r.harsha], s[r.headrest]
        for name, exp_ in (("harsha", h["exp"]), ("headrest", p["exp"])):
            weights, aggregates = _form(exp_)
            if weights != (r.w1, r.w2) or aggregates != r.aggregate:
                raise ConfigError(f"row {r.objective!r}: experiment {exp_.config.name} weighs its "
                                  f"terms {weights} with {aggregates}", file=study_file,
                                  field=f"rows.{name}")
        a, b = h["exp"].model.name, p["exp"].model.name  # the columns are named by the models
        hb, pb = float(h["y"].min()), float(p["y"].min())
        rows.append({
            "objective": r.objective, "w1": r.w1, "w2": r.w2, "aggregate": r.aggregate,
            a: hb, b: pb, "improvement_pct": 100 * (hb - pb) / hb,
            f"paper_{a}": r.paper.harsha, f"paper_{b}": r.paper.headrest,
            "paper_improvement_pct": r.paper.improvement_pct,
            f"{a}_median": float(np.median(h["y"])), f"{a}_worst": float(h["y"].max()),
            f"{b}_median": float(np.median(p["y"])), f"{b}_worst": float(p["y"].max()),
            f"{a}_success": h["success"], f"{b}_success": p["success"],
            f"{a}_best_known": h["best_known"], f"{b}_best_known": p["best_known"],
            "n_seeds": len(h["y"]), f"{a}_run": f"{r.harsha}/{h['exp'].hash}",
            f"{b}_run": f"{r.headrest}/{p['exp'].hash}",
        })
    table = pd.DataFrame(rows)
    objective_units = {i["exp"].objective_unit for i in s.values()}
    y_unit = objective_units.pop() if len(objective_units) == 1 else "mixed"
    table.attrs["units"] = {  # the objective values (ours, the paper's) in the objective's unit
        c: "1" if c in ("w1", "w2") or c.endswith("_success") else
        "%" if c.endswith("improvement_pct") else y_unit for c in table if table[c].dtype.kind == "f"}

    paper_by_exp = {po.experiment: po for po in study.paper_optima}
    opt_rows = []
    for name, info in s.items():
        exp, best = info["exp"], info["best"]
        po = paper_by_exp.get(name)
        m = exp.model
        weights, aggregates = _form(exp)
        for v in exp.names:
            opt_rows.append({
                "experiment": name, "model": m.name, "aggregate": aggregates,
                "w1": weights[0] if len(weights) == 2 else np.nan,
                "w2": weights[1] if len(weights) == 2 else np.nan, "variable": v,
                "unit": m.parameter_unit(v), "nominal": float(m.nominal[m.param_index[v]]),
                "lower": float(exp.lower[exp.names.index(v)]),
                "upper": float(exp.upper[exp.names.index(v)]),
                "ours": float(best[v]), "seed": int(best["seed"]),
                "paper": float(po.values[v]) if po and v in po.values else np.nan,
                "paper_table": po.table if po else None,
            })
    optima = pd.DataFrame(opt_rows)
    optima.attrs["units"] = {"w1": "1", "w2": "1"}  # the values' units: the column `unit`

    replay = _replay(study, s)
    out.mkdir(parents=True, exist_ok=True)

    def rel(path: str | Path) -> str:  # the study folder names nothing by absolute path
        return os.path.relpath(Path(path).absolute(), out.absolute())

    meta = {"study": study.name, "study_file": rel(study_file), **provenance.record(),
            "runs": {n: rel(i["exp"].run_dir) for n, i in s.items()},
            "run_ids": {n: i["exp"].hash for n, i in s.items()}}
    for name, frame in (("table11", table), ("optima", optima), ("replay", replay)):
        write_parquet(frame, out / f"{name}.parquet", metadata=meta, units=frame.attrs.get("units"))
    figs = _figures(study, s, out)
    md = report(table, optima, replay, s)
    write_text(out / "table11.md", md)
    write_json(out / "study.json", meta | {"figures": [rel(f) for f in figs]})
    if progress:
        progress("\n" + md)
    return StudyResult(out, table, optima, replay, {n: i["run"] for n, i in s.items()}, figs, md)


def _form(exp: Resolved) -> tuple[tuple[float, ...], str]:
    """Return an experiment's term weights, in order, and its terms' aggregate.

    The aggregate is ``mixed`` if they differ: the Table 11 cells are two weighted band terms.
    """
    aggregates = {t.aggregate for t in exp.terms.values()}
    return tuple(t.weight for t in exp.terms.values()), aggregates.pop() if len(aggregates) == 1 else "mixed"


def _replay(study: Study, s: dict) -> pd.DataFrame:
    """Evaluate the paper's published optima through our model (the default reading).

    Beside its reported values; the same code as ``seatopt replay``'s default reading.
    """
    rows = paper_optima_rows(study, {n: i["exp"] for n, i in s.items()})
    found = {s[e]["exp"].units()[m] for e, m in zip(rows.get("experiment", []), rows.get("metric", []),
                                                     strict=True)}
    unit = found.pop() if len(found) == 1 else "mixed"
    rows.attrs["units"] = {"ours_at_paper_optimum": unit, "paper_reported": unit, "rel_diff": "1"}
    return rows


def _figures(study: Study, s: dict, out: Path) -> list[Path]:
    files = []
    for fig in study.figures:
        first = s[fig.experiments[0]]["exp"]
        curves = []
        for i, n in enumerate(fig.experiments):
            exp = s[n]["exp"]
            c = s[n]["run"].curves
            optima, best = s[n]["optima"], s[n]["best"]
            best_c = c[c.is_best & (c.design == "optimum") & (c.seed == best.seed)]
            tag = "" if len(fig.experiments) == 1 else f"{exp.model.name} "
            if len(fig.experiments) == 1:
                nom = c[c.design == "nominal"]
                obj = Problem(exp)
                y0 = float(obj(obj.base[obj.var_index][None, :])[0])
                curves.append(Curve(f"nominal seat, y = {y0:.4g}", nom.freq_hz.to_numpy(),
                                    {o: nom[o].to_numpy() for o in exp.model.outputs}, "k--"))
            curves.append(Curve(
                f"{tag}optimum (seed {int(best.seed)}, best of {len(optima)}), y = {best.objective:.4g}",
                best_c.freq_hz.to_numpy(), {o: best_c[o].to_numpy() for o in exp.model.outputs},
                f"C{3 if len(fig.experiments) == 1 else i}-"))
        models = [s[n]["exp"].model for n in fig.experiments]
        curves_figure(out / f"fig{fig.number}.png", curves,
                      outputs=list(dict.fromkeys(t.output for t in first.terms.values())),
                      ylabels=ylabels_of(*models), bands=term_bands(first.terms),
                      title=f"Figure {fig.number}: {fig.title}\n{objective_text(first.config.objective)}")
        files.append(out / f"fig{fig.number}.png")
    return files


def report(table: pd.DataFrame, optima: pd.DataFrame, replay: pd.DataFrame, s: dict) -> str:
    """Markdown comparison of our results with the paper's."""
    a, b = (c.removesuffix("_run") for c in table.columns if c.endswith("_run"))  # the models
    short = [re.sub(r"^(\D)\D*(\d*)$", r"\1\2", m) for m in (a, b)]  # harsha9 -> h9
    L = ["# Table 11: ours against the paper", "",
         "Best objective over seeds (median and worst in brackets); the improvement is the "
         "headrest model's relative reduction of the optimum. The last column is the fraction "
         "of seeds within 1% of the best value known for the cell: the lower of an independent "
         "optimiser's (scipy differential evolution with a large budget, "
         "`benchmarks/best_known.py`) and ours.", "",
         f"| objective | {a} (ours) | paper | {b} (ours) | paper | improvement % (ours) "
         f"| paper | seeds within 1% of best known ({short[0]} / {short[1]}) |",
         "|---|---|---|---|---|---|---|---|"]
    for _, r in table.iterrows():
        L.append(f"| {r.objective} | {fixed(r[a])} ({fixed(r[f'{a}_median'])}, {fixed(r[f'{a}_worst'])}) "
                 f"| {fixed(r[f'paper_{a}'], 2)} | {fixed(r[b])} ({fixed(r[f'{b}_median'])}, "
                 f"{fixed(r[f'{b}_worst'])}) | {fixed(r[f'paper_{b}'], 2)} | {fixed(r.improvement_pct, 1)} "
                 f"| {fixed(r.paper_improvement_pct, 1)} "
                 f"| {r[f'{a}_success']:.0%} / {r[f'{b}_success']:.0%} |")
    L += ["", "Best known per cell: " + ", ".join(
        f"{n} {i['best_known']:.5f} ({i['best_known_source']})" for n, i in s.items()) + ".", ""]
    rel = replay["rel_diff"].abs().dropna() if len(replay) else pd.Series(dtype=float)
    L += ["", "## The paper's published optima through our model", "",
          f"Median relative difference from the values the paper reports: "
          f"{100 * rel.median():.1f}% over {rel.size} values." if rel.size else "", "",
          "| experiment | table | metric | ours at the paper's optimum | paper reports | rel. diff |",
          "|---|---|---|---|---|---|"]
    for _, r in replay.iterrows():
        L.append(f"| {r.experiment} | {r.table} | {r.metric} | {fixed(r.ours_at_paper_optimum)} | "
                 f"{fixed(r.paper_reported, 2)} | {fixed(100 * r.rel_diff, 1)}% |")
    L += ["", "## Our optima beside the paper's (Tables 7–10)", "",
          "Best seed's optimal variables against the paper's, in SI units; bounds are the "
          "experiment's (Table 5).", ""]
    for name, g in optima.groupby("experiment", sort=False):
        if not g["paper"].notna().any():
            continue
        seed = int(g.seed.iloc[0])
        L += [f"### Table {g.paper_table.iloc[0]}: {name} (model {g.model.iloc[0]})", "",
              f"| variable | unit | nominal | lower | upper | ours (seed {seed}) | paper | "
              "ours / paper |", "|---|---|--:|--:|--:|--:|--:|--:|"]
        for r in g.itertuples():
            ratio = r.ours / r.paper if np.isfinite(r.paper) and r.paper != 0 else np.nan
            L.append(f"| {r.variable} | {r.unit} | {r.nominal:.10g} | {r.lower:.10g} | "
                     f"{r.upper:.10g} | {r.ours:.10g} | "
                     f"{f'{r.paper:.10g}' if np.isfinite(r.paper) else '—'} | "
                     f"{fixed(ratio, 3)} |")
        L.append("")
    L += ["## Grid check", "",
          "Largest relative change of the band RMS and max at the best optima when the grid "
          "step is divided by ten: " + ", ".join(
              f"{n} {i['optima']['grid_rel_change'].max():.2%}" for n, i in s.items()), ""]
    return "\n".join(L)
