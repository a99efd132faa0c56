"""The one-page design report: self-contained HTML, numbers equal to optima.parquet's, and
a real headless browser (Debian's chromium through Playwright) that renders it."""

from __future__ import annotations

import re
import shutil
import tempfile
from pathlib import Path

import numpy as np
import pandas as pd
import pytest
from helpers import ROOT

from seatopt.studies.report import ReportData, Table, fmt, render_report, write_report

CHROMIUM = shutil.which("chromium") or ("/usr/bin/chromium" if Path("/usr/bin/chromium").exists() else None)
# What a headless run must not do: reach the network, update, sync, or use a GPU.
CHROMIUM_ARGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                 "--disable-background-networking", "--disable-component-update", "--disable-sync"]


def shown_as(v: float) -> str:
    """What the page must show: a whole number below 10^7 in full (a bound, an integer
    variable: 15163, not 1.516e+04), any other number with 4 significant digits."""
    return str(int(v)) if v.is_integer() and abs(v) < 1e7 else f"{v:.4g}"


def png_bytes() -> bytes:
    from seatopt.plots import plt

    fig, ax = plt.subplots(figsize=(2, 1))
    ax.plot([0, 1], [0, 1])
    import io

    buf = io.BytesIO()
    fig.savefig(buf, format="png")
    plt.close(fig)
    return buf.getvalue()


def test_page_is_self_contained_and_numbers_round_trip(tmp_path):
    values = [1.0 / 3.0, 15162.0, 2.5e-7, np.nan]
    t = Table("Design", pd.DataFrame({"variable": ["a", "b", "c", "d"], "unit": ["N/m"] * 4,
                                      "optimum": values, "at bound": ["", "lower", "", ""]}),
              {"optimum": ["a", "b", "c", "d"]})
    data = ReportData("Report <test> & co", [t], [("a figure", png_bytes())], ["note <1>"],
                      {"run id": "abc"}, seed=3)
    page = render_report(data)
    # nothing to fetch: no script, link, external src or url(), no http(s) at all
    assert "<script" not in page and "<link" not in page and "@import" not in page and "url(" not in page
    assert not re.search(r"https?://", page)
    assert all(s.startswith("data:image/png;base64,") for s in re.findall(r'src="([^"]*)"', page))
    assert "Report &lt;test&gt; &amp; co" in page and "note &lt;1&gt;" in page
    cells = re.findall(r'<td class="num" data-value="([^"]*)" data-optima="([^"]*)">([^<]*)</td>', page)
    assert [c[1] for c in cells] == ["a", "b", "c", "d"]
    for (full, _, shown), v in zip(cells, values, strict=True):
        if np.isnan(v):
            assert full == "nan" and shown == "–"
        else:
            assert float(full) == v and shown == shown_as(v)
    assert '<td class="flag">lower</td>' in page and 'data-seed="3"' in page
    out = write_report(data, tmp_path / "r.html")
    assert out.read_text(encoding="utf-8") == page
    assert not list(tmp_path.glob(".*.tmp"))
    assert fmt(True) == "yes" and fmt(7) == "7" and fmt(0.000123456) == "0.0001235"


@pytest.fixture(scope="module")
def comfort_report(tmp_path_factory):
    """A reduced harsha9_comfort_roadC run (3 seeds, population 40 x 40 generations), its
    best design's sensitivity, and the report of both."""
    from seatopt import run_experiment
    from seatopt.design.problem import Problem
    from seatopt.run.runner import units as run_units
    from seatopt.studies.report import report_data_from_run
    from seatopt.studies.sensitivity import sensitivity

    tmp = tmp_path_factory.mktemp("report")
    run = run_experiment("harsha9_comfort_roadC", seeds=[0, 1, 2], out=tmp / "runs", progress=None,
                         overrides={"optimizer.population": 40, "optimizer.max_generations": 40})
    exp = run.experiment
    best = run.optima.sort_values(["objective", "seed"]).iloc[0]
    sens = sensitivity(Problem(exp), best[exp.names].to_numpy(float), exp.names, units=run_units(exp),
                       samples=200, seed=0, label=f"seed {int(best['seed'])} optimum")
    data = report_data_from_run(run, sensitivity=sens, locations={"seat_a_w": "seat_surface",
                                                                  "head_a_w": "head"})
    page = write_report(data, tmp / "report.html")
    return run, data, page


def test_report_from_a_run_shows_the_optimum_and_categories_only_at_the_seat(comfort_report):
    run, data, page = comfort_report
    optima = pd.read_parquet(run.folder / "optima.parquet")
    row = optima[optima["seed"] == data.seed].iloc[0]
    titles = [t.title for t in data.tables]
    assert titles[:3] == ["Design", "Objective and terms", "Constraints"]
    assert any(t.startswith("Tolerance ±10%") for t in titles)
    terms = data.tables[1].frame.set_index("quantity")
    assert terms.loc["seat_a_w", "Annex C"] != ""  # a seat-surface a_w carries its category
    assert terms.loc["head_a_w", "Annex C"] == "" and terms.loc["head_seat", "Annex C"] == ""
    assert terms.loc["seat_seat", "Annex C"] == ""
    design = data.tables[0].frame.set_index("variable")
    for n in run.experiment.names:
        assert design.loc[n, "optimum"] == row[n]
    assert {"e(objective)", "e(travel)"} <= set(design.columns)  # elasticities beside the design
    assert any("active constraints: travel" in n for n in data.notes)
    assert len(data.figures) == 2


def _browser_or_skip():
    if CHROMIUM is None:
        pytest.skip("chromium is not installed (apt-get install -y chromium)")
    try:
        from playwright.sync_api import sync_playwright
    except ImportError:
        pytest.skip("playwright is not installed (pip install -e '.[dev]')")
    return sync_playwright


def test_report_in_a_real_headless_browser(comfort_report, tmp_path):
    """Chromium loads the page from disk with every request other than the file itself
    blocked: no console error, no request for anything, every figure decoded
    (naturalWidth > 0), every number shown equal to optima.parquet's at the printed
    precision and in full in data-value. A screenshot is kept for a person to look at."""
    sync_playwright = _browser_or_skip()
    run, data, page = comfort_report
    optima = pd.read_parquet(run.folder / "optima.parquet")
    messages, requests = [], []
    shot = tmp_path / "report.png"
    with sync_playwright() as p:
        profile = tempfile.mkdtemp(prefix="chromium-", dir=tmp_path)  # a fresh --user-data-dir
        ctx = p.chromium.launch_persistent_context(
            profile, executable_path=CHROMIUM, headless=True, args=CHROMIUM_ARGS,
            viewport={"width": 1400, "height": 900})
        try:
            def route(r):
                if r.request.url == page.as_uri():
                    r.continue_()
                else:
                    requests.append(r.request.url)
                    r.abort()

            ctx.route("**/*", route)
            tab = ctx.new_page()
            tab.on("console", lambda m: messages.append((m.type, m.text)))
            tab.on("pageerror", lambda e: messages.append(("pageerror", str(e))))
            tab.goto(page.as_uri(), wait_until="load")
            images = tab.evaluate("[...document.images].map("
                                  "i => [i.complete, i.naturalWidth, i.naturalHeight])")
            seed = int(tab.evaluate("document.body.dataset.seed"))
            cells = tab.evaluate("[...document.querySelectorAll('td[data-optima]')].map("
                                 "c => [c.dataset.optima, c.dataset.value, c.innerText.trim()])")
            title = tab.title()
            tab.screenshot(path=str(shot), full_page=True)
        finally:
            ctx.close()
    assert not [m for m in messages if m[0] in ("error", "pageerror")], messages
    assert requests == [], f"the page asked for {requests}"
    assert title.startswith("Seat design report: harsha9_comfort_roadC")
    assert len(images) == 2 and all(ok and w > 0 and h > 0 for ok, w, h in images), images
    row = optima[optima["seed"] == seed].iloc[0]
    expected = ["objective", *run.experiment.names, "head_a_w", "travel"]
    assert set(expected) <= {c[0] for c in cells}
    for col, full, shown in cells:
        v = float(row[col])
        assert float(full) == v, (col, full, v)
        assert shown == shown_as(v), (col, shown, v)
    keep = ROOT / "runs" / "report-screenshots"
    keep.mkdir(parents=True, exist_ok=True)
    shutil.copy2(shot, keep / "harsha9_comfort_roadC.png")
    shutil.copy2(page, keep / "harsha9_comfort_roadC.html")
    print(f"report screenshot: {keep / 'harsha9_comfort_roadC.png'}")
    assert shot.stat().st_size > 50_000


def test_report_of_a_seed_the_run_lacks(comfort_report):
    from seatopt.errors import ConfigError
    from seatopt.studies.report import report_data_from_run

    run, _, _ = comfort_report
    with pytest.raises(ConfigError, match=r"--seed: the run has no seed 9; expected one of \[0, 1, 2\]"):
        report_data_from_run(run, seed=9)
    assert report_data_from_run(run, seed=2).seed == 2
