"""A one-page design report: a self-contained HTML file, readable offline.

One file, no server, no network: figures inline as base64 PNG, CSS inline, no fonts,
scripts or links to fetch. It shows the design table (units, bounds, bound flags), the
nominal and optimal curves, the objective and its terms (with the ISO 2631-1 Annex C
category only where :func:`seatopt.comfort.exposure.category_applies`), the constraints
with their margins, the sensitivity (when given), the diagnostics (active bounds, flat
optima) and the provenance (run id, code identity).

Input is a plain :class:`ReportData` (tables as DataFrames, figures as PNG bytes or
matplotlib figures, a provenance dict); :func:`report_data_from_run` builds one from a
:class:`seatopt.run.result.RunResult`. :func:`write_report` writes atomically.

Every number cell carries its full value in ``data-value`` (Python's shortest round-trip
``repr``) and shows it with 4 significant digits, a whole number in full (:func:`fmt`); a cell whose value is
copied from ``optima.parquet`` also names its column in ``data-optima`` and the page
names the seed in ``data-seed``, so a test can compare the page with the file.
"""

from __future__ import annotations

import base64
import dataclasses
import html
import io
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
import pandas as pd
from matplotlib.ticker import FuncFormatter

from seatopt.comfort.exposure import category_applies
from seatopt.comfort.metrics import comfort_category
from seatopt.design.diagnostics import VariableSpace, best_position, bound_flags, diagnose
from seatopt.design.experiment import objective_text
from seatopt.design.export import check_columns
from seatopt.design.problem import Problem
from seatopt.io import write_text
from seatopt.plots import LOG_TICKS, plt
from seatopt.run.runner import CURVE_GRID
from seatopt.run.runner import units as run_units
from seatopt.studies.pareto import nominal_terms
from seatopt.studies.sensitivity import seed_position, tornado_figure

if TYPE_CHECKING:
    from matplotlib.figure import Figure

    from seatopt.model.frequency_response import FrequencyResponse

DIGITS = 4  # significant digits shown


def fmt(value: Any) -> str:
    """Format a value as the page shows it.

    A whole number below 10^7 in full (``15162``, a bound or an integer variable), any
    other number with 4 significant digits (``f"{v:.4g}"``); text as is.
    """
    if isinstance(value, (bool, np.bool_)):
        return "yes" if value else "no"
    if isinstance(value, (int, np.integer)):
        return str(int(value))
    if isinstance(value, (float, np.floating)):
        v = float(value)
        if np.isnan(v):
            return "–"
        if v.is_integer() and abs(v) < 1e7:
            return str(int(v))
        return f"{v:.{DIGITS}g}"
    return "" if value is None else str(value)


@dataclass
class Table:
    """A table of the report.

    Attributes
    ----------
    title : str
    frame : DataFrame
        The rows; the first column names each row.
    optima : dict
        Column of ``frame`` -> for each row, the ``optima.parquet`` column its value is
        copied from (``None`` where it is not), e.g. ``{"optimum": ["k1v", "k2v"]}``.
    note : str
        A line under the table.
    """

    title: str
    frame: pd.DataFrame
    optima: Mapping[str, Sequence[str | None]] = field(default_factory=dict)
    note: str = ""


@dataclass
class ReportData:
    """Everything the page shows, as plain values.

    Attributes
    ----------
    title, subtitle : str
    tables : list of Table
        In page order (design first).
    figures : list of (caption, PNG bytes or matplotlib Figure)
    notes : list of str
        Diagnostics lines (active bounds, flat optima ...).
    provenance : dict
        Run id, code identity ... shown as key/value pairs.
    seed : int, optional
        The seed whose ``optima.parquet`` row the ``data-optima`` cells copy.
    """

    title: str
    tables: list[Table]
    figures: list[tuple[str, Any]] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    provenance: dict[str, Any] = field(default_factory=dict)
    subtitle: str = ""
    seed: int | None = None


CSS = """
*{box-sizing:border-box}
body{font-family:-apple-system,"Segoe UI",Helvetica,Arial,sans-serif;font-size:12px;color:#222;
margin:0;padding:14px 18px;max-width:1600px}
h1{font-size:18px;margin:0 0 2px}
.sub{color:#555;margin:0 0 10px}
.grid{display:grid;grid-template-columns:fit-content(60%) minmax(0,1fr);gap:10px 18px}
section{overflow-x:auto}
.note,ul.notes{width:0;min-width:100%}
h2{font-size:13px;margin:8px 0 4px;border-bottom:1px solid #bbb}
table{border-collapse:collapse;min-width:100%}
th,td{padding:2px 6px;border-bottom:1px solid #e4e4e4;text-align:left;white-space:nowrap}
th{background:#f2f2f2;font-weight:600}
td.num{text-align:right;font-variant-numeric:tabular-nums}
td.flag{color:#a33;font-weight:600}
.note{color:#555;font-size:11px;margin:3px 0 0}
ul.notes{margin:4px 0;padding-left:18px}
figure{margin:0 0 6px}
figure img{width:100%;height:auto;border:1px solid #ddd}
figcaption{color:#555;font-size:11px}
.prov{color:#555;font-size:10.5px;margin-top:10px;border-top:1px solid #bbb;padding-top:4px}
.prov span{display:inline-block;margin-right:14px;white-space:nowrap}
@media print{body{padding:0}}
"""


def _png(fig_or_bytes: Any) -> bytes:
    if isinstance(fig_or_bytes, (bytes, bytearray)):
        return bytes(fig_or_bytes)

    buf = io.BytesIO()
    fig_or_bytes.savefig(buf, format="png", dpi=100)
    plt.close(fig_or_bytes)
    return buf.getvalue()


def _cell(value: Any, optima_col: str | None) -> str:
    num = isinstance(value, (int, float, np.integer, np.floating)) and not isinstance(value, (bool, np.bool_))
    if not num:
        cls = ' class="flag"' if value in ("lower", "upper", "active", "broken") else ""
        return f"<td{cls}>{html.escape(fmt(value))}</td>"
    attrs = f' data-value="{float(value)!r}"'
    if optima_col:
        attrs += f' data-optima="{html.escape(optima_col)}"'
    return f'<td class="num"{attrs}>{html.escape(fmt(value))}</td>'


def table_html(t: Table) -> str:
    """One :class:`Table` as an HTML section."""
    cols = list(t.frame.columns)
    head = "".join(f"<th>{html.escape(str(c))}</th>" for c in cols)
    body = []
    for i, (_, row) in enumerate(t.frame.iterrows()):
        cells = "".join(_cell(row[c], (t.optima.get(c) or [None] * len(t.frame))[i]) for c in cols)
        body.append(f'<tr data-row="{html.escape(str(row[cols[0]]))}">{cells}</tr>')
    note = f'<p class="note">{html.escape(t.note)}</p>' if t.note else ""
    return (f'<section><h2>{html.escape(t.title)}</h2><table><thead><tr>{head}</tr></thead>'
            f'<tbody>{"".join(body)}</tbody></table>{note}</section>')


def render_report(data: ReportData) -> str:
    """Render the page as one HTML string (UTF-8, self-contained)."""
    figs = "".join(
        f'<figure><img alt="{html.escape(cap)}" src="data:image/png;base64,'
        f'{base64.b64encode(_png(f)).decode()}"><figcaption>{html.escape(cap)}</figcaption></figure>'
        for cap, f in data.figures)
    left = "".join(table_html(t) for t in data.tables)
    items = "".join(f"<li>{html.escape(n)}</li>" for n in data.notes)
    notes = f'<section><h2>Diagnostics</h2><ul class="notes">{items}</ul></section>' if data.notes else ""
    prov = " ".join(f"<span><b>{html.escape(str(k))}</b> {html.escape(str(v))}</span>"
                    for k, v in data.provenance.items())
    seed = f' data-seed="{int(data.seed)}"' if data.seed is not None else ""
    return ("<!DOCTYPE html>\n<html lang=\"en\"><head><meta charset=\"utf-8\">"
            "<meta name=\"viewport\" content=\"width=device-width, initial-scale=1\">"
            f"<title>{html.escape(data.title)}</title><style>{CSS}</style></head>"
            f"<body{seed}><h1>{html.escape(data.title)}</h1>"
            f"<p class=\"sub\">{html.escape(data.subtitle)}</p>"
            f"<div class=\"grid\"><div>{left}{notes}</div><div>{figs}</div></div>"
            f"<footer class=\"prov\">{prov}</footer></body></html>\n")


def write_report(data: ReportData, path: str | Path) -> Path:
    """Render ``data`` and write it to ``path`` atomically (UTF-8 HTML)."""
    return write_text(path, render_report(data))


# --------------------------------------------------------------------------- from a run

def curves_figure(fr: Any, bands: Mapping[str, tuple[float, float]] | None = None) -> Figure:
    """Plot the transmissibility ``|H|`` of every output of a frequency response.

    ``fr`` is a :class:`~seatopt.model.frequency_response.FrequencyResponse`; one panel
    per output in two columns (log frequency [Hz]), one line per design; ``bands`` shades
    an output's band.

    Returns
    -------
    matplotlib.figure.Figure
    """
    n = len(fr.outputs)
    ncol = 2 if n > 1 else 1
    nrow = -(-n // ncol)
    fig, axes = plt.subplots(nrow, ncol, figsize=(8.2, 2.35 * nrow + 0.5), squeeze=False)
    mag = np.abs(fr.response)
    f = fr.frequency
    for k, o in enumerate(fr.outputs):
        ax = axes[k // ncol][k % ncol]
        for b, label in enumerate(fr.designs):
            ax.plot(f, mag[b, k], lw=1.4, label=label, color=("#4c72b0", "#dd8452", "#55a868")[b % 3])
        if bands and o in bands:
            ax.axvspan(*bands[o], color="0.85", zorder=0)
        ax.set_xscale("log")
        ticks = [t for t in LOG_TICKS if f.min() <= t <= f.max()]
        ax.set_xticks(ticks, [f"{t:g}" for t in ticks])
        ax.set_xlim(f.min(), f.max())
        desc = fr.descriptions.get(o) or ""
        ax.set_title(f"{o}: {desc}" if desc else o, fontsize=8.5)
        unit = fr.units.get(o, "1")
        ax.set_ylabel(f"{fr.labels.get(o, o)} [{unit}]", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.tick_params(labelsize=7.5)
        if k // ncol == nrow - 1 or k + ncol >= n:
            ax.set_xlabel("frequency [Hz]", fontsize=8)
    for k in range(n, nrow * ncol):
        axes[k // ncol][k % ncol].set_visible(False)
    axes[0][0].legend(fontsize=7.5, loc="best")
    fig.tight_layout()
    return fig


def _curves(exp: Any, x_nom: np.ndarray, x_opt: np.ndarray, labels: list[str]) -> FrequencyResponse:
    """Compute the complex response of the nominal and the optimal design, every output.

    On the stored curves' grid (0.1–20 Hz).
    """
    overrides = {**{k: float(v) for k, v in exp.config.model.parameters.items()},
                 **{n: np.array([x_nom[j], x_opt[j]]) for j, n in enumerate(exp.names)}}
    return exp.model.frequency_response(CURVE_GRID.points(), overrides, designs=labels)


def _locations(exp: Any, given: Mapping[str, str] | None) -> dict[str, str]:
    """Map a term's name to where its value is taken.

    The terms' own ``location`` option (comfort aggregates), then ``given``.
    """
    out = {n: t.options.location for n, t in {**exp.terms, **exp.report}.items()
           if getattr(t.options, "location", None)}
    return {**out, **dict(given or {})}


def _sensitivity_for(sensitivity: Any, exp: Any, x: np.ndarray) -> tuple[Any, str]:
    """Return the sensitivity when it is of design ``x`` (same variables, same values).

    Else None and a note saying why it is not shown.
    """
    if sensitivity is None:
        return None, ""
    if list(sensitivity.names) != list(exp.names) or not np.array_equal(np.asarray(sensitivity.x, float), x):
        return None, (f"sensitivity.parquet is of another design ({sensitivity.label or 'unnamed'}): "
                      "not shown; run seatopt sensitivity on this one")
    return sensitivity, ""


def _space(exp: Any) -> tuple[dict[str, str], VariableSpace, dict[str, tuple]]:
    """Return the run's units, the variables' space and the constraints' limits of ``exp``."""
    units = run_units(exp)
    space = VariableSpace.of(exp, units={n: units.get(n, "") for n in exp.names})
    return units, space, {n: tuple(t.limit) for n, t in exp.constraints.items()}


def _design_report(exp: Any, row: pd.Series, *, what: str, diagnostics: Any, sensitivity: Any,
                   locations: Mapping[str, str] | None, provenance: dict[str, Any], subtitle: str,
                   seed: int | None, figures_after: Sequence[tuple[str, Any]] = (),
                   population: str = "seeds") -> ReportData:
    """Build the page of one design ``row`` (a row of ``optima.parquet`` or ``pareto.parquet``)."""
    units, space, limits = _space(exp)
    problem = Problem(exp)
    x_nom = exp.base[[exp.model.param_index[n] for n in exp.names]]
    x_opt = row[exp.names].to_numpy(float)
    flags = bound_flags(x_opt[None, :], space)[0]
    sensitivity, sens_note = _sensitivity_for(sensitivity, exp, x_opt)

    design = pd.DataFrame({
        "variable": exp.names, "unit": [units.get(n, "") for n in exp.names],
        "lower": space.lower, "upper": space.upper, "nominal": x_nom, "optimum": x_opt,
        "at bound": flags})
    tables = [Table("Design", design, {"optimum": list(exp.names)},
                    note=f"{what}; 'at bound': equal to the bound or within 0.1% of the variable's "
                         "span in the optimiser's encoding")]

    nominal_metrics = {k: float(v[0]) for k, v in problem.metrics(x_nom[None, :]).items()}
    metric_names = [k for k in nominal_metrics if k not in problem.constraint_names]
    loc = _locations(exp, locations)
    terms = {**exp.terms, **exp.report}
    cats = []
    for n in metric_names:
        metric = terms[n].aggregate if n in terms else ""
        cats.append(str(comfort_category(row[n])) if category_applies(metric, loc.get(n)) else "")
    obj_rows = ([] if problem.vector else ["objective"]) + metric_names
    nominal_obj = [] if problem.vector else [float(problem.evaluate(x_nom[None, :])[0][0, 0])]
    # the objective's unit: that of its weighted terms when they share one
    weighted = {units.get(n, "") for n, t in exp.terms.items() if t.weight > 0}
    y_unit = weighted.pop() if len(weighted) == 1 else units.get("objective", "")
    obj = pd.DataFrame({
        "quantity": obj_rows,
        "unit": ([] if problem.vector else [y_unit]) + [units.get(n, "") for n in metric_names],
        "nominal": nominal_obj + [nominal_metrics[n] for n in metric_names],
        "optimum": [float(row[n]) for n in obj_rows],
        "Annex C": ([] if problem.vector else [""]) + cats})
    if not any(cats):
        obj = obj.drop(columns="Annex C")
    tables.append(Table("Objective and terms" if not problem.vector else "Objectives (terms) and report",
                        obj, {"optimum": obj_rows},
                        note=objective_text(exp.config.objective) + (
                            ". Annex C (ISO 2631-1) comfort categories are shown only for seat-surface "
                            "a_w values." if "Annex C" in obj.columns else "")))

    if limits:
        vals = [float(row[n]) for n in limits]
        margins = [lim[1] - v if lim[0] == "max" else v - lim[1] for lim, v in zip(limits.values(), vals,
                                                                                    strict=True)]
        active = {c.name for c in diagnostics.constraints if c.active}
        cons = pd.DataFrame({
            "constraint": list(limits), "unit": [units.get(n, "") for n in limits],
            "limit": [f"{'≤' if k == 'max' else '≥'} {lim:.6g}" for k, lim in limits.values()],
            "nominal": [nominal_metrics[n] for n in limits], "optimum": vals, "margin": margins,
            "state": ["broken" if m < 0 else "active" if n in active else "" for n, m in
                      zip(limits, margins, strict=True)]})
        tables.append(Table("Constraints", cons, {"optimum": list(limits)},
                            note="margin = limit − value (max) or value − limit (min); active: margin "
                                 "within 0.1% of the limit"))

    figures: list[tuple[str, Any]] = []
    y_opt = "" if problem.vector else f", y = {fmt(float(row['objective']))}"
    y_nom = "" if problem.vector else f", y = {fmt(nominal_obj[0])}"
    short = what.split(";")[0]
    fr = _curves(exp, x_nom, x_opt, [f"nominal{y_nom}", f"{short}{y_opt}"])
    bands = {t.output: tuple(t.band) for t in {**exp.terms, **exp.constraints}.values()
             if t.band is not None and t.domain == "frequency"}
    figures.append((f"|H| of every output, nominal seat and {short}" + (
        " (shaded: the band a band-limited term aggregates)" if bands else ""), curves_figure(fr, bands)))
    figures.extend(figures_after)
    notes = diagnostics.lines(short, population) + ([sens_note] if sens_note else [])
    if sensitivity is not None:
        e = sensitivity.elasticity
        tol = sensitivity.tolerance
        step = float(e["step"].iloc[0])
        # elasticities beside the design: one column per quantity, rows as the design's
        for q in dict.fromkeys(e["quantity"]):
            eq = e[e["quantity"] == q].set_index("variable")["elasticity"]
            design[f"e({q})"] = [float(eq[n]) if n in eq.index else float("nan") for n in exp.names]
        tables[0].note += (f"; e(y) = d ln y / d ln x, central differences in log space, step h = "
                           f"{step:g}")
        tt = tol[["quantity", "nominal", "mean", "p5", "p50", "p95", "share_broken"]].rename(
            columns={"share_broken": "share broken"})
        t = float(tol["tolerance"].iloc[0])
        tables.append(Table(f"Tolerance ±{t:.0%} (uniform, {int(tol['samples'].iloc[0])} samples, "
                            f"seed {int(tol['seed'].iloc[0])})", tt))
        figures.append((f"One-at-a-time ±{t:.0%} change of each quantity", tornado_figure(sensitivity)))
    return ReportData(f"Seat design report: {exp.config.name}", tables, figures, notes, provenance,
                      subtitle=subtitle, seed=seed)


def _provenance(exp: Any, info: Mapping[str, Any], designs: int, what: str) -> dict[str, Any]:
    code = info.get("code", {})
    return {"experiment": exp.config.name, "run id": info.get("run_id", exp.hash),
            "config hash": info.get("config_hash", ""), what: designs,
            "finished": info.get("finished", ""), "git commit": info.get("git_commit", ""),
            "code source": code.get("source", ""),
            "versions": ", ".join(f"{k} {v}" for k, v in code.items() if k != "source")}


def report_data_from_run(run: Any, *, seed: int | None = None, sensitivity: Any = None,
                         locations: Mapping[str, str] | None = None) -> ReportData:
    """Build a :class:`ReportData` from a :class:`seatopt.run.result.RunResult`.

    Parameters
    ----------
    run : RunResult
    seed : int, optional
        The optimum shown (default: feasible first, then the lowest objective, then the
        lowest seed).
    sensitivity : SensitivityResult, optional
        Adds the elasticity table and the tornado figure when it is of the design shown
        (else a note says it is of another design).
    locations : mapping, optional
        Term name -> where its value is taken (``"seat_surface"``, ``"head"`` ...), on top
        of the terms' own ``location`` option. Only a seat-surface ``a_w`` carries an Annex
        C category; a term without a location carries none.

    Returns
    -------
    ReportData
    """
    exp, optima = run.experiment, run.optima
    pos = seed_position(optima, seed)
    row = optima.iloc[pos]
    seed = int(row["seed"])
    units, space, limits = _space(exp)
    d = diagnose(optima, space, limits=limits, units=units)
    if d.best_seed != seed:  # another seed than the best: its own bounds and margins
        one = optima.iloc[[pos]]
        d = dataclasses.replace(diagnose(one, space, limits=limits, units=units), flat=d.flat)
    return _design_report(
        exp, row, what=f"seed {seed} optimum", diagnostics=d, sensitivity=sensitivity,
        locations=locations, provenance=_provenance(exp, run.info or {}, len(optima), "seeds"),
        subtitle=f"{exp.model.name} model · {objective_text(exp.config.objective)} · best of "
                 f"{len(optima)} seeds: seed {seed}" if pos == best_position(optima) else
                 f"{exp.model.name} model · {objective_text(exp.config.objective)} · seed {seed} of "
                 f"{len(optima)}", seed=seed)


def _minor_label(v: float, _pos: int) -> str:
    """Label a log axis's minor tick at 2 and 5 times a power of ten, plain (0.2, 0.5, 20)."""
    if not (v > 0 and np.isfinite(v)):
        return ""
    mantissa = v / 10 ** np.floor(np.log10(v))
    return f"{v:g}" if round(mantissa) in (2, 5) and abs(mantissa - round(mantissa)) < 1e-6 else ""


def front_figure(front: Any, pos: int) -> Figure:
    """Plot the front on its first two terms, row ``pos`` marked.

    Left with the nominal seat (log axes), right zoomed on the front; the row is marked
    on both.

    Returns
    -------
    matplotlib.figure.Figure
    """
    a, b = front.terms[:2]
    units = front.experiment.units()
    nom = nominal_terms(front.experiment)
    d = front.front.sort_values(a)
    r = front.front.iloc[pos]
    fig, axes = plt.subplots(1, 2, figsize=(8.2, 3.1))
    for k, ax in enumerate(axes):
        ax.plot(d[a], d[b], "o-", color="#4c72b0", ms=3.5, lw=1.1, label=f"NSGA-II front ({len(d)} designs)")
        ax.scatter([r[a]], [r[b]], s=110, facecolors="none", edgecolors="#c44e52", linewidths=2, zorder=5,
                   label=f"front row {pos}, this report")
        if k == 0:
            ax.scatter([nom[a]], [nom[b]], marker="*", s=140, color="#dd8452", edgecolors="k",
                       linewidths=0.5, zorder=6, label="nominal seat")
            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis in (ax.xaxis, ax.yaxis):  # plain numbers: 2x10^-1 labels collide within a decade
                axis.set_major_formatter(FuncFormatter(lambda v, _: f"{v:g}"))
                axis.set_minor_formatter(FuncFormatter(_minor_label))
        ax.set_xlabel(f"{a} [{units.get(a, '1')}]", fontsize=8)
        ax.set_ylabel(f"{b} [{units.get(b, '1')}]", fontsize=8)
        ax.grid(alpha=0.3, which="both")
        ax.tick_params(labelsize=7, which="both")
    axes[0].set_title("with the nominal seat (log axes)", fontsize=8.5)
    axes[1].set_title("the front, zoomed", fontsize=8.5)
    axes[0].legend(fontsize=7, loc="best")
    fig.tight_layout()
    return fig


def report_data_from_front(front: Any, *, pick: str | None = None, index: int | None = None,
                           sensitivity: Any = None, locations: Mapping[str, str] | None = None) -> ReportData:
    """Build a :class:`ReportData` of one row of a Pareto front.

    ``front`` is a :class:`seatopt.studies.pareto.ParetoResult`; the row is chosen by
    ``pick``, ``index`` or, by default, the compromise row
    (:func:`seatopt.studies.pareto.compromise_index`); the front figure marks it and the
    nominal seat.
    """
    exp = front.experiment
    check_columns(front.front.columns, ["seed", *exp.names, *front.terms],
                  Path(front.folder) / "pareto.parquet")
    pos, row = front.row(pick=pick, index=index)
    units, space, limits = _space(exp)
    one = pd.DataFrame([row]).assign(objective=float(row[front.terms[0]]))
    d = diagnose(one, space, limits=limits, units=units)
    flags = bound_flags(front.front[exp.names].to_numpy(float), space)  # how many designs share a bound
    d = dataclasses.replace(d, n_seeds=len(front.front), bound_counts={
        n: int(np.sum(flags[:, exp.names.index(n)] == side)) for n, side in d.active_bounds.items()})
    how = (f"pick {pick!r}" if pick is not None else f"--index {index}" if index is not None else
           "the compromise row (nearest the ideal point, each term scaled over the front)")
    return _design_report(
        exp, row, what=f"front row {pos}; {how}", diagnostics=d, sensitivity=sensitivity,
        locations=locations, provenance=_provenance(exp, front.info, len(front.front), "front designs"),
        subtitle=f"{exp.model.name} model · {objective_text(exp.config.objective)} · Pareto front of "
                 f"{len(front.front)} designs: row {pos}, {how}", seed=int(row["seed"]),
        population="front designs",
        figures_after=[(f"the front on {front.terms[0]} and {front.terms[1]}: row {pos} and the "
                        "nominal seat", front_figure(front, pos))])
