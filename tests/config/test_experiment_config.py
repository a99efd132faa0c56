"""Experiment files: the shipped cells are the paper's, a config round-trips through its
own dump, the hash follows exactly what determines the numbers, overrides work and bad
ones are located errors."""

from __future__ import annotations

import re
import shutil
import warnings

import numpy as np
import pytest
import yaml
from helpers import ROOT, ga_config

from seatopt.config.yamlio import load_yaml
from seatopt.design.experiment import NominalOutsideBounds, load_experiment
from seatopt.errors import ConfigError

EXPERIMENTS = ROOT / "configs" / "experiments"
MODELS = ROOT / "configs" / "models"

# The paper's Table 5 (base model, 12 variables) and Table 4 (headrest model, 16
# variables): lower and upper bounds, N/m for k, N*s/m for c, copied from the paper.
TABLE5 = {
    "k1v": (1600, 160000), "k1h": (1, 150), "k2v": (15162, 1516200), "k2h": (90, 9000),
    "k4v": (1720, 172000), "k4h": (230, 23000),
    "c1v": (10, 1050), "c1h": (1, 140), "c2v": (4, 470), "c2h": (1, 150),
    "c4v": (33, 3300), "c4h": (15, 1500),
}
TABLE4 = {
    "k1v": (1600, 160000), "k1h": (1, 150), "k2v": (15162, 1516200), "k2h": (90, 9000),
    "k4v": (1720, 172000), "k4h": (230, 23000), "k5v": (1500, 150000), "k5h": (400, 40000),
    "c1v": (10, 1050), "c1h": (1, 140), "c2v": (4, 470), "c2h": (1, 150),
    "c4v": (33, 3300), "c4h": (15, 1500), "c5v": (30, 3000), "c5h": (50, 5000),
}
CELLS = [f"{m}_{agg}_w{w}" for m in ("harsha9", "headrest10")
         for agg, w in (("rms", "0.5"), ("rms", "0.3"), ("max", "0"), ("rms", "1"), ("max", "0.5"))]


def bounds(exp) -> dict[str, tuple[float, float]]:
    return {n: (lo, hi) for n, lo, hi in zip(exp.names, exp.lower, exp.upper, strict=True)}


def same_resolution(a, b) -> None:
    assert a.hash == b.hash
    assert a.names == b.names
    np.testing.assert_array_equal(a.lower, b.lower)
    np.testing.assert_array_equal(a.upper, b.upper)
    np.testing.assert_array_equal(a.integer, b.integer)
    np.testing.assert_array_equal(a.freq, b.freq)
    assert a.term_freq.keys() == b.term_freq.keys()
    for n in a.term_freq:
        np.testing.assert_array_equal(a.term_freq[n], b.term_freq[n])
    assert a.config == b.config


# --------------------------------------------------------------------------- round trip

@pytest.mark.parametrize("name", ["harsha9_rms_w0.5", "headrest10_max_w0"])
def test_a_config_round_trips_through_its_dump(tmp_path, name):
    exp = load_experiment(name)
    dumped = exp.config.model_dump(mode="json")
    path = tmp_path / "roundtrip.yaml"
    path.write_text(yaml.safe_dump(dumped, sort_keys=False))
    from_file = load_experiment(path)
    same_resolution(exp, from_file)
    from_dict = load_experiment(dumped)
    same_resolution(exp, from_dict)
    # ... and again: the dump of the reloaded config is the same mapping.
    assert from_file.config.model_dump(mode="json") == dumped


def test_load_experiment_does_not_modify_the_mapping_it_is_given():
    data = load_experiment("harsha9_rms_w0.5").config.model_dump(mode="json")
    before = yaml.safe_dump(data)
    load_experiment(data, overrides={"objective.terms.rms_sth_x.weight": 0.3, "model.parameters.k21": 1})
    assert yaml.safe_dump(data) == before


# --------------------------------------------------------------------------- shipped experiments

def test_the_ten_cells_are_shipped():
    # Other shipped experiments (seat limits, occupants, Pareto) extend or sit beside them.
    assert set(CELLS) <= {p.stem for p in EXPERIMENTS.glob("*.yaml")}


# A template that needs a target file the user supplies (ISO 5982:2001's values are not
# shipped); its one-line error: tests/cli/test_cli_calibration.py.
TEMPLATES = {"harsha9_fit_iso5982"}


@pytest.mark.parametrize("path", sorted(p for p in EXPERIMENTS.glob("*.yaml") if p.stem not in TEMPLATES)
                         + sorted(EXPERIMENTS.glob("base/*.yaml")),
                         ids=lambda p: p.relative_to(EXPERIMENTS).as_posix())
def test_every_shipped_experiment_validates(path):
    with warnings.catch_warnings():
        warnings.simplefilter("error", NominalOutsideBounds)  # nominal seats lie inside the bounds
        exp = load_experiment(path)
    assert exp.source == path
    table = TABLE4 if exp.model.name == "headrest10" else TABLE5
    if exp.model.is_nonlinear:  # the suspension seat: its suspension's own variables
        assert not set(exp.names) & set(table) and exp.integer.all()
    elif set(exp.names).isdisjoint(table):  # a calibration: the occupant's parameters, continuous
        assert np.all(exp.lower > 0) and not exp.integer.any()
    elif path.stem in CELLS or "base" in path.parts:
        assert len(exp.names) == len(table)
    else:  # other studies (e.g. comfort) may vary a subset, within the paper's bounds
        assert bounds(exp) == {n: tuple(map(float, table[n])) for n in exp.names}
    assert np.all(exp.lower < exp.upper)
    assert exp.integer.all() or set(exp.names).isdisjoint(table)  # the paper's GA: integers
    if "base" not in path.parts:
        assert exp.config.name == path.stem  # names a run folder: must match the file


@pytest.mark.parametrize("name", CELLS)
def test_cell_bounds_are_the_papers_tables_4_and_5(name):
    exp = load_experiment(name)
    table = TABLE4 if name.startswith("headrest10") else TABLE5
    assert bounds(exp) == {k: (float(lo), float(hi)) for k, (lo, hi) in table.items()}


@pytest.mark.parametrize("name", CELLS)
def test_cell_weights_aggregate_and_model_match_the_name(name):
    model, agg, w = re.fullmatch(r"(harsha9|headrest10)_(rms|max)_w([0-9.]+)", name).groups()
    exp = load_experiment(name)
    c = exp.config
    assert c.name == name
    assert exp.model.name == model and c.model.name == model
    assert c.model.parameters == {}
    (h, th), (v, tv) = exp.terms.items()  # horizontal (STH_x, weight w1) first, then vertical
    assert (h, v) == (f"{agg}_sth_x", f"{agg}_sth") and th.aggregate == tv.aggregate == agg
    assert th.weight == pytest.approx(float(w), abs=1e-12)
    assert tv.weight == pytest.approx(1 - float(w), abs=1e-12)


@pytest.mark.parametrize("name", CELLS)
def test_cells_share_the_papers_ga_bands_and_grid(name):
    c = load_experiment(name).config
    o = c.optimizer  # Table 6
    # The paper's budget of 50 x 300 evaluations per seed, spent as a 100 x 100 GA and a
    # 5000-evaluation polish, per separable group (README, "Reliability of one seed").
    assert o.population * o.max_generations + o.polish.budget == 50 * 300
    assert (o.population, o.max_generations, o.stall_generations, o.polish.budget) == (100, 100, 50, 5000)
    # the 10-DOF cells polish with CMA-ES on the relaxation first (README, "Reliability")
    method = "cma" if c.model.name == "headrest10" else "orthogonal"
    assert (o.decompose.enabled, o.polish.method, o.eta_crossover, o.eta_mutation) == (True, method, 3, 3)
    # Table 6's elite count 3 has no field: the survival keeps the best of parents and offspring
    assert (o.function_tolerance, o.crossover_fraction, o.islands.migration_fraction) == (1e-6, 0.8, 0.2)
    assert "elite_count" not in o.model_dump()
    assert o.seeds == [0, 1, 2, 3, 4]
    assert [(t.output, t.band) for t in c.objective.terms.values()] == [("sth_x", (1.0, 2.0)),
                                                                        ("sth", (4.0, 8.0))]
    g = c.objective.grid
    assert (g.fmin, g.fmax, g.df) == (0.5, 20.0, 0.0025)


def test_term_frequencies_are_the_grid_points_inside_each_band():
    exp = load_experiment("harsha9_rms_w0.5")
    assert exp.freq[0] == 0.5 and exp.freq[-1] == pytest.approx(20.0, abs=1e-12)
    assert exp.freq.size == 7801
    for name, (lo, hi, n) in {"rms_sth_x": (1.0, 2.0, 401), "rms_sth": (4.0, 8.0, 1601),
                              "max_sth_x": (1.0, 2.0, 401), "max_sth": (4.0, 8.0, 1601)}.items():
        f = exp.term_freq[name]
        assert f.size == n
        assert f[0] == pytest.approx(lo, abs=1e-12) and f[-1] == pytest.approx(hi, abs=1e-12)
        outside = exp.freq[~np.isin(exp.freq, f)]
        assert not np.any((outside > lo + 1e-9) & (outside < hi - 1e-9))


def test_the_study_rows_name_cells_with_their_weights():
    study, _ = load_yaml(ROOT / "configs" / "studies" / "table11.yaml")
    for row in study["rows"]:
        for key in ("harsha", "headrest"):
            terms = load_experiment(row[key]).terms.values()
            assert [t.weight for t in terms] == pytest.approx([row["w1"], row["w2"]])
            assert {t.aggregate for t in terms} == {row["aggregate"]}


def test_extends_merges_the_base_files():
    base9 = load_experiment(EXPERIMENTS / "base" / "harsha9.yaml")
    base10 = load_experiment(EXPERIMENTS / "base" / "headrest10.yaml")
    assert len(base9.names) == 12 and len(base10.names) == 16
    assert base10.model.name == "headrest10" and base9.model.name == "harsha9"
    # inherited, plus the headrest's four (the GA takes variables in name order)
    assert set(base10.names) - set(base9.names) == {"k5v", "k5h", "c5v", "c5h"}
    assert base10.names == sorted(base10.names) and base9.names == sorted(base9.names)
    assert list(base10.config.variables)[:12] == list(base9.config.variables)
    # inherited too, but for the one setting the headrest file overrides
    assert base10.config.optimizer.polish.method == "cma"
    o9 = base9.config.optimizer
    assert base10.config.optimizer == ga_config(o9, polish={"method": "cma"})
    assert base10.config.objective.grid == base9.config.objective.grid
    cell = load_experiment("headrest10_rms_w0.3")
    assert cell.names == base10.names
    assert [t.weight for t in cell.terms.values()] == [0.3, 0.7]
    assert [t.band for t in cell.terms.values()] == [t.band for t in base10.terms.values()]


def test_extends_from_a_user_file_merges_recursively_and_the_extending_file_wins(tmp_path):
    path = tmp_path / "mine.yaml"
    path.write_text("extends: harsha9_max_w0.5\nname: mine\n"
                    "variables: {k1v: {upper: 100000}}\n"
                    "objective: {grid: {df: 0.01}}\n"
                    "optimizer: {seeds: [9], population: 20}\n")
    exp = load_experiment(path)
    ref = load_experiment("harsha9_max_w0.5")
    assert exp.config.name == "mine"
    assert bounds(exp)["k1v"] == (1600.0, 100000.0)
    assert {k: v for k, v in bounds(exp).items() if k != "k1v"} == {
        k: v for k, v in bounds(ref).items() if k != "k1v"}
    assert list(exp.terms) == ["max_sth_x", "max_sth"] and exp.terms["max_sth_x"].weight == 0.5
    assert exp.config.objective.grid.df == 0.01 and exp.config.objective.grid.fmax == 20.0
    assert exp.term_freq["max_sth_x"].size == 101
    assert exp.config.optimizer.seeds == [9] and exp.config.optimizer.population == 20
    assert exp.config.optimizer.max_generations == ref.config.optimizer.max_generations


SEAT = EXPERIMENTS / "harsha9_rms_w0.5_seat.yaml"
SEAT_OCC = EXPERIMENTS / "harsha9_rms_w0.5_seat_occupants.yaml"


def extending(tmp_path, base, text: str, name: str = "mine.yaml"):
    path = tmp_path / name
    path.write_text(f"extends: {base}\nname: {path.stem}\n{text}")
    return load_experiment(path)


def test_remove_undoes_what_the_seat_file_adds_to_the_unconstrained_cell(tmp_path):
    # the seat cell is the Eq. 7 cell plus two outputs, two load cases and two constraints;
    # removing them is the problem of the file that never had them
    exp = extending(tmp_path, SEAT, "remove:\n  constraints: [sag, torso_braking]\n"
                    "  load_cases: [gravity, braking]\n  outputs: [pelvis_sag, torso_to_frame]\n")
    plain = load_experiment(EXPERIMENTS / "harsha9_rms_w0.5.yaml")
    assert exp.constraints == {} and exp.config.load_cases == {}
    assert set(exp.model.outputs) == set(plain.model.outputs)
    assert exp.problem_hash == plain.problem_hash
    # one of two: the other stays as the base wrote it
    one = extending(tmp_path, SEAT, "remove: {constraints: [sag]}\n", "one.yaml")
    assert list(one.constraints) == ["torso_braking"]
    assert one.constraints["torso_braking"] == load_experiment(SEAT).constraints["torso_braking"]


def test_remove_occupants_keeps_the_others_and_removing_all_drops_the_section(tmp_path):
    some = extending(tmp_path, SEAT_OCC, "remove: {occupants: [female_5th, male_95th]}\n")
    assert list(some.occupants) == ["male_50th"]
    assert some.config.occupants.reference_body_mass == 78.2
    # 78.2 kg is the reference mass: the one occupant left is the nominal model
    assert np.array_equal(some.occupants["male_50th"], some.base)
    none = extending(tmp_path, SEAT_OCC, "remove: {occupants: [female_5th, male_50th, male_95th]}\n",
                     "none.yaml")
    assert none.config.occupants is None
    assert none.problem_hash == load_experiment(SEAT).problem_hash


def test_remove_a_report_entry_and_a_variable(tmp_path):
    base = EXPERIMENTS / "harsha9_comfort_roadC.yaml"
    ref = load_experiment(base)
    exp = extending(tmp_path, base, "remove:\n  objective.report: [seat_seat]\n  variables: [k2v]\n")
    assert list(exp.report) == [n for n in ref.report if n != "seat_seat"]
    assert exp.terms == ref.terms
    assert exp.names == [n for n in ref.names if n != "k2v"]
    # a variable no longer designed is the model's nominal value (the experiment sets none)
    i = exp.model.param_index["k2v"]
    assert exp.base[i] == exp.model.spec.parameters["k2v"].value


def test_remove_a_parameter_override_restores_the_model_value(tmp_path):
    (tmp_path / "base.yaml").write_text(f"extends: {EXPERIMENTS / 'harsha9_rms_w0.5.yaml'}\n"
                                        "name: heavy\nmodel: {parameters: {m1: 40.0, m2: 20.0}}\n")
    exp = extending(tmp_path, tmp_path / "base.yaml", "remove: {model.parameters: [m1]}\n")
    assert exp.config.model.parameters == {"m2": 20.0}
    m = exp.model
    assert exp.base[m.param_index["m1"]] == m.spec.parameters["m1"].value != 40.0


def test_an_entry_removed_in_a_chain_can_be_written_again_further_down(tmp_path):
    (tmp_path / "mid.yaml").write_text(f"extends: {SEAT}\nname: mid\nremove: {{constraints: [sag]}}\n")
    leaf = extending(tmp_path, tmp_path / "mid.yaml",
                     "constraints:\n  sag: {output: pelvis_sag, load: gravity, aggregate: abs, max: 0.04}\n")
    assert list(leaf.constraints) == ["torso_braking", "sag"]
    assert leaf.constraints["sag"].max == 0.04


@pytest.mark.parametrize("text, field, says", [
    ("constraints: {}\n", "constraints", "remove: {constraints: [sag, torso_braking]}"),
    ("outputs: {}\n", "outputs", "remove: {outputs: [pelvis_sag, torso_to_frame]}"),
    ("occupants: {members: {}}\n", "occupants.members", "remove: {occupants: [female_5th, "),
    ("occupants: null\n", "occupants", "null is not how inherited entries are removed"),
    ("variables: {k1v: {}}\n", "variables.k1v", "remove: {variables: [k1v]}"),
    ("optimizer: {polish: {}}\n", "optimizer.polish", "write them with their new values"),
])
def test_a_mapping_that_would_change_nothing_is_an_error_that_says_how_to_remove(
        tmp_path, text, field, says):
    with pytest.raises(ConfigError) as err:
        extending(tmp_path, SEAT_OCC, text)
    assert err.value.field == field and err.value.line == 3
    assert says in err.value.message, err.value.message


def test_an_empty_mapping_over_nothing_inherited_is_allowed(tmp_path):
    exp = extending(tmp_path, EXPERIMENTS / "harsha9_rms_w0.5.yaml", "constraints: {}\nload_cases: {}\n")
    assert exp.problem_hash == load_experiment(EXPERIMENTS / "harsha9_rms_w0.5.yaml").problem_hash


def test_an_extends_cycle_is_a_located_error(tmp_path):
    (tmp_path / "a.yaml").write_text("extends: b.yaml\nname: a\n")
    (tmp_path / "b.yaml").write_text("extends: a.yaml\nname: b\n")
    with pytest.raises(ConfigError) as err:
        load_experiment(tmp_path / "a.yaml")
    assert err.value.field == "extends" and "cycle" in err.value.message


# --------------------------------------------------------------------------- hash

CHANGES_NUMBERS = {
    "weights": {"objective.w1": 0.3, "objective.w2": 0.7},
    "aggregate": {"objective.aggregate": "max"},
    "bound": {"variables.k1v.upper": 150000},
    "integer": {"variables.c1v.integer": False},
    "df": {"objective.grid.df": 0.01},
    "band": {"objective.bands.vertical.fmax": 7.5},
    "model parameter": {"model.parameters.k21": 2400},
    "population": {"optimizer.population": 40},
    "max_generations": {"optimizer.max_generations": 120},
    "polish": {"optimizer.polish.budget": 4000},
    "polish_method": {"optimizer.polish.method": "compass"},
    "cma_share": {"optimizer.polish.method": "cma", "optimizer.polish.share": 0.5},
    "decompose": {"optimizer.decompose.enabled": False},
    "handoff": {"optimizer.decompose.handoff_patience": 100},
    "eta": {"optimizer.eta_crossover": 15},
    "tolerance": {"optimizer.function_tolerance": 1e-8},
    "encoding": {"optimizer.encoding": "linear"},
    "engine": {"optimizer.engine": "pymoo"},
    "islands": {"optimizer.islands.count": 2},
    "migration": {"optimizer.islands.count": 2, "optimizer.islands.migration_interval": 5},
    "niching": {"optimizer.niching.radius": 0.2},
    "restart": {"optimizer.restart_on_stall": True},
    "model": {"model.name": "harsha9_table7"},
}


def test_the_hash_changes_with_everything_that_determines_the_numbers():
    base = load_experiment("harsha9_rms_w0.5").hash
    # the same name: only the changed content may change the hash (an override renames)
    hashes = {k: load_experiment("harsha9_rms_w0.5", overrides={**ov, "name": "harsha9_rms_w0.5"}).hash
              for k, ov in CHANGES_NUMBERS.items()}
    assert all(h != base for h in hashes.values()), [k for k, h in hashes.items() if h == base]
    assert len(set(hashes.values())) == len(hashes)  # and each change gives its own


@pytest.mark.parametrize("override", [{"optimizer.seeds": [7, 8, 9]}, {"optimizer.seeds": [0]},
                                      {"output": "/somewhere/else"}, {"description": "another text"}],
                         ids=["seeds", "one seed", "output", "description"])
def test_the_hash_ignores_seeds_output_and_description(override):
    base = load_experiment("harsha9_rms_w0.5")
    other = load_experiment("harsha9_rms_w0.5", overrides=override)
    assert other.hash == base.hash
    assert other.run_dir.name == base.hash
    assert other.run_dir.parent.name == "harsha9_rms_w0.5"


def test_run_dir_is_output_experiment_hash(tmp_path):
    exp = load_experiment("headrest10_rms_w1", overrides={"output": str(tmp_path / "r")})
    assert exp.run_dir == tmp_path / "r" / "headrest10_rms_w1" / exp.hash
    assert re.fullmatch(r"[0-9a-f]{16}", exp.hash)


def test_the_hash_follows_the_model_file_content(tmp_path):
    model = tmp_path / "seat.yaml"
    shutil.copy(MODELS / "harsha9.yaml", model)
    exp_file = tmp_path / "exp.yaml"
    exp_file.write_text("extends: harsha9_rms_w0.5\nname: copied\nmodel: {name: seat.yaml}\n")
    h0 = load_experiment(exp_file).hash
    assert load_experiment(exp_file).model.source == model.resolve()
    text = model.read_text()

    model.write_text("# a comment does not change any number\n" + text)
    assert load_experiment(exp_file).hash == h0

    def bumped(name: str) -> str:
        """The file with parameter ``name``'s value (read from the file) changed a little."""
        pattern = re.compile(rf"^(\s*{name}: {{value: )([^,}}]+)", re.M)
        assert pattern.search(text), f"parameter {name} is no longer written as '{name}: {{value: ...'"
        return pattern.sub(lambda m: m.group(1) + repr(float(m.group(2)) * 1.001), text, count=1)

    model.write_text(bumped("k21"))
    h1 = load_experiment(exp_file).hash
    assert h1 != h0

    model.write_text(bumped("m5"))
    h2 = load_experiment(exp_file).hash
    assert h2 not in (h0, h1)

    model.write_text(text)  # back to the original: back to the original hash
    assert load_experiment(exp_file).hash == h0

    # The same through a mapping naming the model file by absolute path.
    data = load_experiment(exp_file).config.model_dump(mode="json")
    data["model"]["name"] = str(model)
    g0 = load_experiment(data).hash
    model.write_text(text.replace("k21: {value: 2300,", "k21: {value: 2301,"))
    assert load_experiment(data).hash != g0


# --------------------------------------------------------------------------- overrides

def test_overrides_set_dotted_fields():
    exp = load_experiment("harsha9_rms_w0.5", overrides={"objective.w1": 0.3, "objective.w2": 0.7})
    assert [t.weight for t in exp.terms.values()] == [0.3, 0.7]
    assert {t.aggregate for t in exp.terms.values()} == {"rms"}
    assert exp.overrides == {"objective.w1": 0.3, "objective.w2": 0.7}
    assert [t.weight for t in load_experiment("harsha9_rms_w0.5").terms.values()] == [0.5, 0.5]
    # Overriding a cell into another gives that cell's hash (the name is part of it).
    same = load_experiment("harsha9_rms_w0.5", overrides={
        "name": "harsha9_rms_w0.3", "objective.w1": 0.3, "objective.w2": 0.7})
    assert same.hash == load_experiment("harsha9_rms_w0.3").hash


def test_overrides_reach_the_arrays():
    with pytest.warns(NominalOutsideBounds, match="k1v"):  # nominal k1v = 16000
        exp = load_experiment("harsha9_rms_w0.5", overrides={
            "variables.k1v.lower": 2000, "variables.k1v.upper": 3000.7, "objective.grid.df": 0.01,
            "model.parameters.k21": 2500})
    assert bounds(exp)["k1v"] == (2000.0, 3000.0)  # integer: the upper bound is floored
    assert exp.term_freq["rms_sth"].size == 401
    assert exp.model.params(exp.config.model.parameters)[0, exp.model.param_index["k21"]] == 2500


@pytest.mark.parametrize("override, field", [
    ({"objective.w1": 1.3}, "objective.w1"),
    ({"objective.w1": 0.3, "objective.w2": 0.6}, "objective.w1"),  # w1 + w2 = 0.9: both set
    ({"objective.w3": 0.1}, "objective.w3"),
    ({"optimizer.population": 1}, "optimizer.population"),
    ({"optimizer.encoding": "binary"}, "optimizer.encoding"),
    ({"optimizer.seeds": [1, 1]}, "optimizer.seeds"),
    ({"optimizer.popsize": 50}, "optimizer.popsize"),
    ({"optimizer.polish_method": "cma"}, "optimizer.polish_method"),  # an old flat name
    ({"optimizer.polish": 0}, "optimizer.polish"),  # the old flat value of a block
    ({"optimizer.polish.metod": "cma"}, "optimizer.polish.metod"),
    ({"optimizer.elite_count": 3}, "optimizer.elite_count"),  # removed: it did nothing
    ({"optimizer.algorithm": "sa"}, "optimizer.algorithm"),
    ({"objective.grid.df": 0}, "objective.grid.df"),
    ({"objective.bands.vertical.output": "sth_z"}, "objective.bands.vertical.output"),
    ({"variables.k1v.lower": -5}, "variables.k1v.lower"),
    ({"variables.k1v.upper": 1000}, "variables.k1v.upper"),
    ({"variables.k9v": {"lower": 1, "upper": 2}}, "variables.k9v"),
    ({"model.parameters.k21": -1}, "model.parameters.k21"),
    ({"model.parameters.zz": 1}, "model.parameters.zz"),
    ({"model.name": "no_such_model"}, "model.name"),
    ({"name": "a/b"}, "name"),
    ({"name.x": 1}, "name.x"),
])
def test_invalid_overrides_are_config_errors_naming_the_override(override, field):
    """An error an override causes names the override (``--set <field>``), not a line of
    the file it did not write."""
    with pytest.raises(ConfigError) as err:
        load_experiment("harsha9_rms_w0.5", overrides=override)
    assert err.value.field == f"--set {field}" and err.value.line is None, str(err.value)
    assert f"--set {field}" in str(err.value)


def test_a_weight_given_alone_sets_the_other_and_the_run_is_named_after_it():
    """``objective.w1`` alone sets w2 = 1 - w1 (as a sweep of w1 does), and the run is filed
    under a name that says so, by the sweep's rule for its points."""
    from seatopt.studies.sweep import point_name

    exp = load_experiment("harsha9_rms_w0.5", overrides={"objective.w1": 0.3})
    assert [t.weight for t in exp.terms.values()] == [0.3, 0.7]
    assert exp.overrides == {"objective.w1": 0.3, "objective.w2": 0.7}
    assert exp.config.name == "harsha9_rms_w0.5__objective.w1_0.3" == point_name(
        "harsha9_rms_w0.5", {"objective.w1": 0.3})
    assert exp.run_dir.parent.name == exp.config.name
    # the overrides' order does not matter: the fields in order name the run
    a = load_experiment("harsha9_rms_w0.5", overrides={"optimizer.population": 8, "objective.w1": 0.3})
    b = load_experiment("harsha9_rms_w0.5", overrides={"objective.w1": 0.3, "optimizer.population": 8})
    assert a.config.name == b.config.name == "harsha9_rms_w0.5__objective.w1_0.3__optimizer.population_8"
    assert a.hash == b.hash
    back = load_experiment("harsha9_rms_w0.5", overrides={"objective.w2": 0.25})
    assert [t.weight for t in back.terms.values()] == [0.75, 0.25]
    # the same numbers as both weights given, and as the cell file of those weights
    both = load_experiment("harsha9_rms_w0.5", overrides={"objective.w1": 0.3, "objective.w2": 0.7,
                                                          "name": "harsha9_rms_w0.3"})
    assert both.config_hash == load_experiment("harsha9_rms_w0.3").config_hash
    # what changes no number renames nothing
    for ov in ({"optimizer.seeds": [3]}, {"output": "/elsewhere"}, {"description": "x"}):
        assert load_experiment("harsha9_rms_w0.5", overrides=ov).config.name == "harsha9_rms_w0.5"


@pytest.mark.parametrize("override", [{"optimizer.population": "50"},
                                      {"objective.w1": "0.3", "objective.w2": "0.7"},
                                      {"variables.k1v.integer": "yes"}])
def test_quoted_values_are_not_silently_coerced(override):
    with pytest.raises(ConfigError):
        load_experiment("harsha9_rms_w0.5", overrides=override)


def test_an_override_of_the_algorithm_names_the_file_fields_it_leaves_invalid():
    """``--set optimizer.algorithm=nsga2`` on a GA file: the file's GA-only fields are then
    wrong, and the error points at the first of them where the file wrote it."""
    with pytest.raises(ConfigError) as err:
        load_experiment("harsha9_rms_w0.5", overrides={"optimizer.algorithm": "nsga2"})
    e = err.value
    assert e.field == "optimizer.stall_generations" and e.line is not None, str(e)
    assert e.file.endswith("base/harsha9.yaml") and "applies to algorithm ga only, not nsga2" in str(e)
