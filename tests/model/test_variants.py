"""The reading variants differ from their default model exactly where the specification's
alternative says, entry by entry, and nowhere else.

For each variant the expected change of every assembled matrix is written here by hand
from docs/model.md; the test compares ``variant - base`` with it entry by entry and also checks
that the set of entries that differ is exactly the expected one.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ROOT, seat_names

from seatopt import load_model

KEYS = ("M", "C", "K", "Kb", "Cb", "R")


class Delta:
    """Expected differences variant - base, built entry by entry."""

    def __init__(self, model):
        self.dofs, self.inputs, self.outputs = model.dofs, model.inputs, model.outputs
        n, m, o = len(model.dofs), len(model.inputs), len(model.outputs)
        self.mats = {"M": np.zeros((n, n)), "C": np.zeros((n, n)), "K": np.zeros((n, n)),
                     "Kb": np.zeros((n, m)), "Cb": np.zeros((n, m)), "R": np.zeros((o, n))}

    def add(self, key: str, row: str, col: str, value: float) -> None:
        cols = self.inputs if key in ("Kb", "Cb") else self.dofs
        self.mats[key][self.dofs.index(row), cols.index(col)] += value

    def link(self, key: str, a: str, b: str, value: float) -> None:
        """value * d d^T for d = q_a - q_b."""
        for r, sr in ((a, 1), (b, -1)):
            for c, sc in ((a, 1), (b, -1)):
                self.add(key, r, c, sr * sc * value)


def vertical_links(d: Delta, p: dict) -> None:
    for a, b, s in (("x2", "x1", "21"), ("x3", "x2", "32"), ("x4", "x2", "42")):
        d.link("K", a, b, -p["k" + s])
        d.link("C", a, b, -p["c" + s])


def swap_43_34(d: Delta, p: dict) -> None:
    d.link("K", "z4", "z3", p["k34"] - p["k43"])
    d.link("C", "z4", "z3", p["c34"] - p["c43"])
    d.link("K", "x4", "x3", p["k43"] - p["k34"])
    d.link("C", "x4", "x3", p["c43"] - p["c34"])


def backrest_input(d: Delta, p: dict) -> None:
    # The cushion shear elements lose their input term; their d d^T part stays.
    d.add("Kb", "x1", "xb", -p["k1h"])
    d.add("Kb", "x2", "xb", -p["k2h"])
    d.add("Cb", "x1", "xb", -p["c1h"])
    d.add("Cb", "x2", "xb", -p["c2h"])


def table7(d: Delta, p: dict) -> None:
    d.add("K", "z1", "z1", 1600 - 16000)
    d.add("Kb", "z1", "z0", 1600 - 16000)
    d.add("C", "z4", "z4", 324.5 - 334.5)
    d.add("Cb", "z4", "z0", 324.5 - 334.5)


def no_gravity(d: Delta, p: dict) -> None:
    d.add("K", "theta", "theta", p["m5"] * p["g"] * p["l"])


def inertia_neck(d: Delta, p: dict) -> None:
    d.add("M", "x4", "theta", -p["m5"] * p["l"])
    d.add("M", "theta", "x4", -p["m5"] * p["l"])
    d.add("M", "theta", "theta", -p["m5"] * p["l"] ** 2)


# variant: (base, expected delta, parameter changes, outputs that change)
VARIANTS = {
    "harsha9_vertical_links": ("harsha9", vertical_links, {}, {"sth_x"}),
    "headrest10_vertical_links": ("headrest10", vertical_links, {}, {"sth_x"}),
    "harsha9_swap_43_34": ("harsha9", swap_43_34, {}, {"sth", "sth_x"}),
    "headrest10_swap_43_34": ("headrest10", swap_43_34, {}, {"sth", "sth_x"}),
    "harsha9_backrest_input": ("harsha9", backrest_input, {}, {"sth_x"}),
    "headrest10_backrest_input": ("headrest10", backrest_input, {}, {"sth_x"}),
    "harsha9_table7": ("harsha9", table7, {"k1v": 1600, "c4v": 324.5}, {"sth"}),
    "headrest10_table7": ("headrest10", table7, {"k1v": 1600, "c4v": 324.5}, {"sth"}),
    "headrest10_no_gravity": ("headrest10", no_gravity, {}, {"sth_x"}),
    "headrest10_inertia_neck": ("headrest10", inertia_neck, {}, {"sth_x"}),
}

# The entries that differ, written out (upper and lower triangles both listed).
EXPECTED_ENTRIES = {
    "vertical_links": {
        "K": {("x1", "x1"), ("x1", "x2"), ("x2", "x1"), ("x2", "x2"), ("x2", "x3"), ("x3", "x2"),
              ("x3", "x3"), ("x2", "x4"), ("x4", "x2"), ("x4", "x4")},
    },
    "swap_43_34": {
        "K": {("z3", "z3"), ("z3", "z4"), ("z4", "z3"), ("z4", "z4"),
              ("x3", "x3"), ("x3", "x4"), ("x4", "x3"), ("x4", "x4")},
    },
    "backrest_input": {"Kb": {("x1", "xb"), ("x2", "xb")}},
    "table7": {"K": {("z1", "z1")}, "Kb": {("z1", "z0")}, "C": {("z4", "z4")}, "Cb": {("z4", "z0")}},
    "no_gravity": {"K": {("theta", "theta")}},
    "inertia_neck": {"M": {("x4", "theta"), ("theta", "x4"), ("theta", "theta")}},
}
EXPECTED_ENTRIES["vertical_links"]["C"] = EXPECTED_ENTRIES["vertical_links"]["K"]
EXPECTED_ENTRIES["swap_43_34"]["C"] = EXPECTED_ENTRIES["swap_43_34"]["K"]
EXPECTED_ENTRIES["backrest_input"]["Cb"] = EXPECTED_ENTRIES["backrest_input"]["Kb"]


def reading(variant: str) -> str:
    return variant.split("_", 1)[1]


def differing_entries(model, key: str, A: np.ndarray, B: np.ndarray) -> set[tuple[str, str]]:
    rows = model.outputs if key == "R" else model.dofs
    cols = model.inputs if key in ("Kb", "Cb") else model.dofs
    tol = 1e-13 * max(np.abs(A).max(), np.abs(B).max(), 1.0)
    return {(rows[i], cols[j]) for i, j in zip(*np.nonzero(np.abs(A - B) > tol), strict=True)}


def check_matrices(variant, base, Pv, Pb, expected_fn):
    """Compare the assembled matrices of a batch entry by entry with the hand-written delta."""
    mv, mb = variant.assemble(Pv), base.assemble(Pb)
    for b in range(Pv.shape[0]):
        p = dict(zip(base.param_names, Pb[b], strict=True))
        delta = Delta(base)
        expected_fn(delta, p)
        entries = EXPECTED_ENTRIES[reading(variant.name)]
        for key in KEYS:
            A, B = getattr(mv, key)[b], getattr(mb, key)[b]
            assert A.shape == B.shape, key
            scale = max(np.abs(B).max(), 1.0)
            np.testing.assert_allclose(A - B, delta.mats[key], rtol=1e-12, atol=1e-12 * scale,
                                       err_msg=f"{variant.name} {key}")
            assert differing_entries(base, key, A, B) == entries.get(key, set()), key


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_variant_matrices_nominal(name):
    base_name, expected_fn, param_changes, _ = VARIANTS[name]
    variant, base = load_model(name), load_model(base_name)
    assert variant.dofs == base.dofs
    assert variant.inputs == base.inputs
    assert variant.outputs == base.outputs
    assert variant.param_names == base.param_names
    changed = {k for k, a, b in zip(base.param_names, variant.nominal, base.nominal, strict=True) if a != b}
    assert changed == set(param_changes)
    for k, v in param_changes.items():
        assert variant.nominal[variant.param_index[k]] == v
    check_matrices(variant, base, variant.params(), base.params(), expected_fn)


@pytest.mark.parametrize("name", sorted(v for v in VARIANTS if not VARIANTS[v][2]))
def test_variant_matrices_random_designs(name):
    """The structural variants change the same entries, by the same formulas, for any seat."""
    base_name, expected_fn, _, _ = VARIANTS[name]
    variant, base = load_model(name), load_model(base_name)
    rng = np.random.default_rng(4)
    names = seat_names(base)
    design = {k: base.nominal[base.param_index[k]] * 10.0 ** rng.uniform(-1, 1, 4) for k in names}
    check_matrices(variant, base, variant.params(design), base.params(design), expected_fn)


@pytest.mark.parametrize("name", sorted(VARIANTS))
def test_variant_outputs(name):
    base_name, _, _, changes = VARIANTS[name]
    f = np.linspace(0.2, 20, 991)
    tv = load_model(name).frequency_response(f).to_pandas()
    tb = load_model(base_name).frequency_response(f).to_pandas()
    for out in ("sth", "sth_x"):
        rel = np.max(np.abs(tv[out] - tb[out]) / tb[out])
        if out in changes:
            assert rel > 1e-3, f"{name}: {out} should change, max relative change {rel:.2g}"
        else:
            assert rel < 1e-12, f"{name}: {out} should not change, max relative change {rel:.2g}"


def test_variant_list_covers_every_variant_file():
    models = ROOT / "configs" / "models"
    # Not readings of the paper: suspension_seat (another seat, time domain) and its
    # damping-test rig suspension_seat_inert_mass (tests/studies/test_seat_test.py),
    # harsha9_reclined_backrest (an example of expressions: tests/config/test_coefficient_expressions.py)
    # and the published occupants (other models: tests/model/test_published_occupants.py)
    not_readings = {"harsha9", "headrest10", "suspension_seat", "suspension_seat_inert_mass",
                    "harsha9_reclined_backrest",
                    "dri_spine", "fairley_griffin1989_sdof"}
    variants = {p.stem for p in models.glob("*.yaml")} - not_readings
    assert variants == set(VARIANTS)
