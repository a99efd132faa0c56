"""``seatopt replay``: the paper's optima under every reading.

The main check recomputes a sample of replay rows independently: the model of every
reading is assembled here by hand, in plain numpy, from the specification's element table
(docs/model.md) and its alternatives, with the paper's values (tests/data/paper_tables.yaml);
the complex system is solved with ``numpy.linalg.solve`` at every grid point and the
band RMS (Eq. 6) and max are taken over the points inside the range. Nothing here uses
seatopt's compiler, response code or experiment files.
"""

from __future__ import annotations

import subprocess

import numpy as np
import pandas as pd
import pytest
import yaml
from helpers import DATA, ROOT, assert_error_line, seatopt_exe

from seatopt.config.registry import POLISHERS
from seatopt.design.experiment import load_experiment
from seatopt.errors import ModelError
from seatopt.model.core import compose_model, load_model
from seatopt.optimize.common import Encoding
from seatopt.studies import replay as rp
from seatopt.studies.study_spec import load_study
from seatopt.studies.table11 import _replay

TABLES = yaml.safe_load((DATA / "paper_tables.yaml").read_text())
OPTIMA = {"7": "table7_harsha_eq7_optimum", "8": "table8_headrest_eq7_optimum",
          "9": "table9_harsha_eq8_optimum", "10": "table10_headrest_eq8_optimum"}
REPORTED = {"7": "eq7_harsha_optimum", "8": "eq7_headrest_optimum",
            "9": "eq8_harsha_optimum", "10": "eq8_headrest_optimum"}
EQ8 = {"9", "10"}

# A small replay config: five model flags (32 model readings; table7, which changes only
# the nominal seats, is left out to keep the test short), two metric ranges, one grid,
# both value orders, a short local search.
SMALL = """
name: replay_small
study: table11
our_optima: {optima}
variants:
  vertical_links: {{harsha9: harsha9_vertical_links, headrest10: headrest10_vertical_links}}
  swap_43_34: {{harsha9: harsha9_swap_43_34, headrest10: headrest10_swap_43_34}}
  backrest_input: {{harsha9: harsha9_backrest_input, headrest10: headrest10_backrest_input}}
  no_gravity: {{headrest10: headrest10_no_gravity}}
  inertia_neck: {{headrest10: headrest10_inertia_neck}}
metric_ranges:
  band: {{rms: {{}}, max: {{}}}}
  plotted:
    rms: {{objective.bands.vertical.fmin: 0.5, objective.bands.horizontal.fmin: 0.5,
          objective.bands.vertical.fmax: 20.0, objective.bands.horizontal.fmax: 20.0}}
    max: {{objective.bands.vertical.fmin: 0.5, objective.bands.horizontal.fmin: 0.5,
          objective.bands.vertical.fmax: 20.0, objective.bands.horizontal.fmax: 20.0}}
grids:
  fine: {{}}
value_orders:
  text: []
  h_then_v: [harsha9_max_w0.5, headrest10_max_w0.5]
claims:
  - {{figure: 3, text: "max STH_x reduced", predicate: "T7.max_sth_x < harsha9.max_sth_x"}}
  - {{figure: 8, text: "RMS STH lower with the headrest", predicate: "T10.rms_sth < T9.rms_sth"}}
local_search: {{move: 0.1, step: 0.1, min_step: 0.05, max_evaluations: 60}}
"""


@pytest.fixture(scope="module")
def small_run(tmp_path_factory):
    """One ``seatopt replay`` run (through the CLI) on the small config."""
    d = tmp_path_factory.mktemp("replay")
    cfg = d / "replay_small.yaml"
    cfg.write_text(SMALL.format(optima=ROOT / "runs" / "reference" / "optima.parquet"))
    out = d / "out"
    res = subprocess.run([seatopt_exe(), "replay", "--config", str(cfg), "--out", str(out), "--quiet"],
                         capture_output=True, text=True, cwd=ROOT, timeout=300)
    assert res.returncode == 0, res.stderr
    return {k: pd.read_parquet(out / f"{k}.parquet")
            for k in ("replay", "ranking", "claims", "disagreements", "local")} | {
        "md": (out / "replay.md").read_text(), "out": out}


# --------------------------------------------------------------------------- hand model

def hand_matrices(headrest: bool, flags: set[str], p: dict[str, float]):
    """M, C, K, Kb, Cb (inputs z0, xb) and the output rows, from docs/model.md by hand."""
    dofs = ["z1", "x1", "z2", "x2", "z3", "x3", "z4", "x4", "z5"] + (["theta"] if headrest else [])
    n, ix = len(dofs), {d: i for i, d in enumerate(dofs)}
    M, C, K = np.zeros((n, n)), np.zeros((n, n)), np.zeros((n, n))
    Kb, Cb = np.zeros((n, 2)), np.zeros((n, 2))
    for i, m in enumerate(["m1", "m1", "m2", "m2", "m3", "m3", "m4", "m4", "m5"]):
        M[i, i] += p[m]
    if headrest and "inertia_neck" not in flags:
        # head mass at the headrest height: 1/2 m5 (x4' + l theta')^2 + 1/2 I theta'^2
        a = np.zeros(n)
        a[ix["x4"]], a[ix["theta"]] = 1.0, p["l"]
        M += p["m5"] * np.outer(a, a)
        M[ix["theta"], ix["theta"]] += p["I"]
    else:
        M[ix["x4"], ix["x4"]] += p["m5"]
        if headrest:
            M[ix["theta"], ix["theta"]] += p["I"]
    shear = {} if "backrest_input" in flags else {"xb": -1}
    els = [("k1v", "c1v", {"z1": 1}, {"z0": -1}), ("k1h", "c1h", {"x1": 1}, shear),
           ("k2v", "c2v", {"z2": 1}, {"z0": -1}), ("k2h", "c2h", {"x2": 1}, shear),
           ("k4h", "c4h", {"x4": 1}, {"xb": -1}), ("k4v", "c4v", {"z4": 1}, {"z0": -1}),
           ("k54", "c54", {"z5": 1, "z4": -1}, {})]
    for k, a, b in (("21", "2", "1"), ("32", "3", "2"), ("42", "4", "2")):
        els.append((f"k{k}", f"c{k}", {f"z{a}": 1, f"z{b}": -1}, {}))
        if "vertical_links" not in flags:
            els.append((f"k{k}", f"c{k}", {f"x{a}": 1, f"x{b}": -1}, {}))
    if "swap_43_34" in flags:
        els += [("k43", "c43", {"x4": 1, "x3": -1}, {}), ("k34", "c34", {"z3": 1, "z4": -1}, {})]
    else:
        els += [("k43", "c43", {"z4": 1, "z3": -1}, {}), ("k34", "c34", {"x3": 1, "x4": -1}, {})]
    if headrest:
        els += [("k5h", "c5h", {"x4": 1, "theta": p["l"]}, {"xb": -1}),
                ("k5v", "c5v", {"z5": 1}, {"z0": -1}), ("kr", "cr", {"theta": 1}, {})]
    for k, c, dq, du in els:
        d, e = np.zeros(n), np.zeros(2)
        for q, v in dq.items():
            d[ix[q]] = v
        for u, v in du.items():
            e[{"z0": 0, "xb": 1}[u]] = v
        K += p[k] * np.outer(d, d)
        C += p[c] * np.outer(d, d)
        Kb -= p[k] * np.outer(d, e)
        Cb -= p[c] * np.outer(d, e)
    if headrest and "no_gravity" not in flags:
        K[ix["theta"], ix["theta"]] -= p["m5"] * p["g"] * p["l"]
    r_sth, r_x = np.zeros(n), np.zeros(n)
    r_sth[ix["z5"]] = 1.0
    r_x[ix["x4"]] = 1.0
    if headrest:
        r_x[ix["theta"]] = p["l"]
    return M, C, K, Kb, Cb, r_sth, r_x


def hand_magnitudes(mats, f_hz: np.ndarray, u: int, r: np.ndarray) -> np.ndarray:
    M, C, K, Kb, Cb, *_ = mats
    w = 2 * np.pi * f_hz
    A = K[None] - w[:, None, None] ** 2 * M[None] + 1j * w[:, None, None] * C[None]
    b = Kb[None, :, u] + 1j * w[:, None] * Cb[None, :, u]
    q = np.linalg.solve(A, b[..., None])[..., 0]
    return np.abs(q @ r)


def hand_row(row) -> float:
    """One replay row's value, from scratch."""
    flags = set() if row.model_reading == "default" else set(row.model_reading.split("+"))
    headrest = row.model == "headrest10"
    p = {}
    for key in ("table1_harsha_elements", "table2_headrest_and_neck", "table3_masses_and_geometry"):
        p.update({k: float(v) for k, v in TABLES[key].items()})
    if row.table != "nominal":
        p.update({k: float(v) for k, v in TABLES[OPTIMA[row.table]].items() if k != "note"})
    mats = hand_matrices(headrest, flags, p)
    f = 0.5 + 0.0025 * np.arange(7801)  # 0.5-20 Hz, the experiments' step
    lo_v, hi_v, lo_h, hi_h = (0.5, 20, 0.5, 20) if row.metric_range == "plotted" else (4, 8, 1, 2)
    fv = f[(f >= lo_v - 1e-9) & (f <= hi_v + 1e-9)]
    fh = f[(f >= lo_h - 1e-9) & (f <= hi_h + 1e-9)]
    sth, sthx = hand_magnitudes(mats, fv, 0, mats[5]), hand_magnitudes(mats, fh, 1, mats[6])
    vals = {"rms_sth": np.sqrt(np.mean(sth**2)), "max_sth": sth.max(),
            "rms_sth_x": np.sqrt(np.mean(sthx**2)), "max_sth_x": sthx.max()}
    if row.metric == "objective":
        agg = "max" if row.table in EQ8 else "rms"
        return 0.5 * vals[f"{agg}_sth_x"] + 0.5 * vals[f"{agg}_sth"]
    return vals[row.metric]


# --------------------------------------------------------------------------- tests

def test_sample_of_rows_recomputed_independently(small_run):
    rows = small_run["replay"]
    assert rows["reading"].nunique() == 32 * 2 * 2
    rng = np.random.default_rng(11)
    sample = rows.iloc[rng.choice(len(rows), 14, replace=False)]
    # Always include combined readings on both models, and nominal rows.
    extra = rows[(rows.model_reading == "swap_43_34+backrest_input+no_gravity+inertia_neck")
                 & (rows.table == "8") & (rows.metric_range == "plotted")]
    extra2 = rows[(rows.model_reading == "vertical_links+swap_43_34") & (rows.table == "nominal")
                  & (rows.model == "harsha9")]
    for row in pd.concat([sample, extra.head(2), extra2.head(2)]).itertuples():
        assert row.ours == pytest.approx(hand_row(row), rel=1e-8), row.reading


def test_paper_values_follow_the_value_order(small_run):
    rows = small_run["replay"].dropna(subset=["paper"])
    assert rows.groupby("reading").size().eq(16).all()
    for row in rows.sample(40, random_state=3).itertuples():
        label = row.metric
        if row.value_order == "h_then_v" and row.table in EQ8:
            label = {"rms_sth": "rms_sth_x", "rms_sth_x": "rms_sth", "max_sth": "max_sth_x",
                     "max_sth_x": "max_sth"}[label]
        paper = TABLES["section3_reported_values"][REPORTED[row.table]][label]
        assert row.paper == paper
        assert row.rel_diff == pytest.approx((row.ours - paper) / paper, rel=1e-12)


def test_default_reading_equals_table11_replay_and_reference(small_run):
    """The default reading's numbers are the Table 11 report's replay, and the stored one."""
    study, _ = load_study("table11")
    exps = {po.experiment: {"exp": load_experiment(po.experiment)} for po in study.paper_optima}
    t11 = _replay(study, exps)
    rows = small_run["replay"]
    d = rows[(rows.reading == "default | band | fine | text") & (rows.table != "nominal")]
    merged = d.merge(t11, on=["experiment", "table", "metric"])
    assert len(merged) == len(t11) == 20
    np.testing.assert_array_equal(merged["ours"], merged["ours_at_paper_optimum"])
    ref = pd.read_parquet(ROOT / "runs" / "reference" / "replay.parquet")
    merged = d.merge(ref, on=["experiment", "table", "metric"])
    assert len(merged) == 20
    np.testing.assert_allclose(merged["ours"], merged["ours_at_paper_optimum"], rtol=1e-12)
    np.testing.assert_array_equal(merged["paper"].fillna(-1), merged["paper_reported"].fillna(-1))


def test_ranking_and_disagreements_follow_from_the_rows(small_run):
    rows, ranking = small_run["replay"], small_run["ranking"]
    rep = rows.dropna(subset=["paper"])
    for r in ranking.sample(10, random_state=1).itertuples():
        a = rep[rep.reading == r.reading]["rel_diff"].abs()
        assert r.median_abs_rel == pytest.approx(a.median())
        assert r.max_abs_rel == pytest.approx(a.max())
        assert r.n_within == int((a <= 0.10).sum())
    assert ranking["median_abs_rel"].is_monotonic_increasing
    dis = small_run["disagreements"]
    assert len(dis) == 16
    for r in dis.itertuples():
        g = rep[(rep.table == r.table) & (rep.reported_as == r.reported_as)]
        assert r.ours_min == g.ours.min() and r.ours_max == g.ours.max()
        assert r.reproduced == bool((g.rel_diff.abs() <= 0.10).any())
        same = g[g.metric == r.reported_as]
        assert r.reproduced_same_metric == bool((same.rel_diff.abs() <= 0.10).any())
        assert abs(r.closest_same_metric_rel) == same.rel_diff.abs().min()
    assert "Values no reading reproduces" in small_run["md"]


def test_claims_are_evaluated_on_the_rows(small_run):
    rows, claims = small_run["replay"], small_run["claims"]
    assert len(claims) == 32 * 2 * 2  # model readings x metric ranges x claims
    for c in claims.sample(8, random_state=2).itertuples():
        sel = rows[(rows.model_reading == c.model_reading) & (rows.metric_range == c.metric_range)
                   & (rows.value_order == "text")]
        a, ma, _, b, mb = rp._PREDICATE.match(c.predicate).groups()
        lhs = sel[(sel.design == a) & (sel.metric == ma)].ours.iloc[0]
        rhs = sel[(sel.design == b) & (sel.metric == mb)].ours.iloc[0]
        assert (c.lhs, c.rhs, c.holds) == (lhs, rhs, lhs < rhs)
    # The paper's own numbers: T10 RMS(STH) 0.93 is not below T9's 0.89.
    assert not claims[claims.figure == 8].paper_holds.iloc[0]


def test_ours_against_theirs(small_run):
    local = small_run["local"]
    assert set(local.table) == {"7", "8", "9", "10"}
    d = local[local.reading == "default | band | fine | text"]
    assert len(d) == 4
    ref = pd.read_parquet(ROOT / "runs" / "reference" / "table11.parquet")
    # Our objective at our committed optimum is the study's best value for that cell.
    best = {"7": ref.loc[0, "harsha9"], "8": ref.loc[0, "headrest10"]}
    for t, v in best.items():
        assert d[d.table == t].objective_ours.iloc[0] == pytest.approx(v, rel=1e-12)
    assert (local.search_objective <= local.objective_paper).all()
    assert (local.best_move_objective >= 0).all()


def test_single_moves_and_the_compass_search_in_design_units():
    exp = load_experiment("harsha9_rms_w0.5")
    prob = rp.Problem(exp)
    x = np.array([TABLES[OPTIMA["7"]][n] for n in exp.names], float)
    mv = rp.single_moves(prob, x, exp.lower, exp.upper, 0.1)
    i = exp.names.index("k4h")
    xi = x.copy()
    xi[i] = np.round(x[i] * 0.9)
    row = mv[(mv.variable == "k4h") & (mv.move < 0)].iloc[0]
    assert row.value == xi[i] and row.objective == pytest.approx(prob(xi[None])[0], rel=1e-12)

    # The compass search finds the integer minimiser of a separable bowl inside bounds.
    target = np.array([7.0, 300.0, 42.0])

    def bowl(X):
        return np.sum(np.log(X / target) ** 2, axis=1)

    # (the replay's search: the polishers' compass with steps in design units)
    def search(x0, lower, upper):
        enc = Encoding(lower, upper, np.ones(3, bool), False)
        calls = []
        res = POLISHERS["compass"].search(lambda X: calls.append(X.copy()) or bowl(X), enc, x0,
                                          bowl(x0[None])[0], 10_000, step=0.2, scale="value",
                                          min_step=0.001, rtol=1e-12)
        X = np.concatenate(calls)
        assert res.n_eval == len(X) and np.all(X >= lower) and np.all(X <= upper)
        # its first poll: every variable up and down by max(1, round(0.2 x)), those that move
        d = np.maximum(1.0, np.round(0.2 * x0))
        first = np.clip(np.concatenate([x0 + np.diag(d), x0 - np.diag(d)]), lower, upper)
        np.testing.assert_array_equal(calls[0], first[np.any(first != x0, axis=1)])
        return res

    xs, fs, ev, _, _ = search(np.array([50.0, 10.0, 1000.0]), np.ones(3), np.full(3, 5000.0))
    np.testing.assert_array_equal(xs, target)
    assert fs == 0.0 and ev < 10_000
    # Bounds are respected: the bowl's minimum outside them ends on the bound.
    xs = search(np.array([50.0, 10.0, 50.0]), np.array([1.0, 1.0, 60.0]), np.array([5.0, 5000.0, 5000.0])).x
    assert xs[0] == 5.0 and xs[2] == 60.0


def test_compose_model():
    for flags in (["vertical_links"], ["no_gravity"], ["backrest_input", "swap_43_34"]):
        files = [f"headrest10_{f}" for f in flags]
        m = compose_model("headrest10", files)
        if len(files) == 1:
            ref = load_model(files[0])
            for k in ("M", "C", "K", "Kb", "Cb", "R"):
                np.testing.assert_array_equal(getattr(m.assemble(), k), getattr(ref.assemble(), k))
    assert m.name == "headrest10+headrest10_backrest_input+headrest10_swap_43_34"
    with pytest.raises(ModelError, match="does not extend 'harsha9'"):
        compose_model("harsha9", ["headrest10_no_gravity"])
    with pytest.raises(ModelError, match="both change stiffness.gravity"):
        compose_model("headrest10", ["headrest10_no_gravity", "headrest10_no_gravity"])


@pytest.mark.parametrize("edit, field", [
    ("claims:\n  - {figure: 3, text: t, predicate: 'T7.max_sthx < T8.max_sth'}\n", "claims.0.predicate"),
    ("grids: {fine: {}}\nunknown_key: 1\n", "unknown_key"),
    ("within: -1\n", "within"),
    ("claims:\n  - {figure: 3, text: t, predicate: 'T7.max_sth_x < T99.max_sth'}\n", "claims.0.predicate"),
    ("value_orders: {text: [], odd: [harsha9_rms_w9]}\n", "value_orders.odd.0"),
    ("variants: {swap_43_34: {harsha9: harsha9_swap_34}}\n", "variants.swap_43_34.harsha9"),
])
def test_bad_config_is_one_line_exit_2(tmp_path, edit, field):
    base = yaml.safe_load(SMALL.format(optima="x.parquet"))
    for k in list(yaml.safe_load(edit)):
        base.pop(k, None)
    text = yaml.safe_dump(base) + edit
    cfg = tmp_path / "bad.yaml"
    cfg.write_text(text)
    res = subprocess.run([seatopt_exe(), "replay", "--config", str(cfg), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert res.returncode == 2
    lines = res.stderr.strip().splitlines()
    assert len(lines) == 1 and "Traceback" not in res.stderr
    assert str(cfg) in lines[0] and field in lines[0]
    assert not (tmp_path / "o").exists()


def test_missing_optima_is_one_line_exit_2(tmp_path):
    cfg = tmp_path / "r.yaml"
    cfg.write_text(SMALL.format(optima=tmp_path / "none.parquet"))
    res = subprocess.run([seatopt_exe(), "replay", "--config", str(cfg), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert res.returncode == 2 and "none.parquet" in res.stderr and "our_optima" in res.stderr
    assert len(res.stderr.strip().splitlines()) == 1


def test_same_config_same_numbers(tmp_path):
    """Two runs of one config give the same numbers bit for bit."""
    cfg = tmp_path / "tiny.yaml"
    text = SMALL.format(optima=ROOT / "runs" / "reference" / "optima.parquet")
    data = yaml.safe_load(text)
    data["variants"] = {"backrest_input": data["variants"]["backrest_input"]}
    data["metric_ranges"] = {"band": data["metric_ranges"]["band"]}
    cfg.write_text(yaml.safe_dump(data, sort_keys=False))
    frames = []
    for run in ("a", "b"):
        out = rp.run_replay(cfg, out=tmp_path / run, progress=None)
        frames.append({k: pd.read_parquet(out / f"{k}.parquet") for k in ("replay", "ranking", "local")})
    for k in frames[0]:
        pd.testing.assert_frame_equal(frames[0][k], frames[1][k], check_exact=True)
    assert (tmp_path / "a" / "replay.md").read_text() == (tmp_path / "b" / "replay.md").read_text()


@pytest.mark.parametrize("content", [b"", b"PAR1" + bytes(range(256)) * 4 + b"PAR1"], ids=["empty", "random"])
def test_a_damaged_optima_file_is_one_line_exit_2(tmp_path, content):
    """An ``our_optima`` file that is not Parquet: one line naming it, nothing written."""
    bad = tmp_path / "bad.parquet"
    bad.write_bytes(content)
    cfg = tmp_path / "r.yaml"
    cfg.write_text(SMALL.format(optima=bad))
    res = subprocess.run([seatopt_exe(), "replay", "--config", str(cfg), "--out", str(tmp_path / "o")],
                         capture_output=True, text=True, cwd=ROOT, timeout=60)
    assert_error_line(res.returncode, res.stderr, "bad.parquet", out=res.stdout)
    assert not (tmp_path / "o").exists()
