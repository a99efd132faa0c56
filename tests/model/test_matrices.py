"""Assembled matrices: structure (symmetry, definiteness) and an independent hand assembly.

The hand assembly below is written directly from the element table of the model
specification, in plain numpy, with the paper's parameter values (Tables 1-3, copied into
tests/data/paper_tables.yaml). It shares no code with seatopt's compiler.
"""

from __future__ import annotations

import zlib

import numpy as np
import pytest
import yaml
from helpers import DATA, ROOT, random_designs, shipped_model_changed

from seatopt import load_model

MODELS_DIR = ROOT / "configs" / "models"

# Every shipped model, and whether its K carries the head's gravity term -m5*g*l on theta.
MODELS = {
    "harsha9": False,
    "harsha9_backrest_input": False,
    "harsha9_reclined_backrest": False,
    "harsha9_swap_43_34": False,
    "harsha9_table7": False,
    "harsha9_vertical_links": False,
    "headrest10": True,
    "headrest10_backrest_input": True,
    "headrest10_inertia_neck": True,
    "headrest10_no_gravity": False,
    "headrest10_swap_43_34": True,
    "headrest10_table7": True,
    "headrest10_vertical_links": True,
    "suspension_seat": False,
    "suspension_seat_inert_mass": False,
    "dri_spine": False,
    "fairley_griffin1989_sdof": False,
}
# Published occupants without the paper's seat (tests/model/test_published_occupants.py checks
# them): no seat springs to draw random designs from.
PUBLISHED = {"dri_spine", "fairley_griffin1989_sdof"}


def paper_params() -> dict[str, float]:
    tables = yaml.safe_load((DATA / "paper_tables.yaml").read_text())
    out: dict[str, float] = {}
    for key in ("table1_harsha_elements", "table2_headrest_and_neck", "table3_masses_and_geometry"):
        out.update({k: float(v) for k, v in tables[key].items()})
    return out


def gravity_term(model) -> np.ndarray:
    """m5*g*l on the (theta, theta) entry, to add back to K; zero where there is no gravity."""
    n = len(model.dofs)
    G = np.zeros((n, n))
    if MODELS[model.name]:
        p = dict(zip(model.param_names, model.nominal, strict=True))
        t = model.dofs.index("theta")
        G[t, t] = p["m5"] * p["g"] * p["l"]
    return G


def assert_psd(A: np.ndarray, what: str) -> None:
    w = np.linalg.eigvalsh(A)
    scale = np.abs(w).max(axis=-1, keepdims=True)
    assert np.all(w >= -1e-12 * scale), f"{what} not PSD: smallest eigenvalue {w.min():.3g}"


# --------------------------------------------------------------------------- structure

def test_model_list_is_complete():
    """The list above names every shipped model file (so a new file gets checked too)."""
    assert sorted(p.stem for p in MODELS_DIR.glob("*.yaml")) == sorted(MODELS)


@pytest.mark.parametrize("name", sorted(MODELS))
def test_nominal_structure(name):
    model = load_model(name)
    mats = model.assemble()
    M, C, K = mats.M[0], mats.C[0], mats.K[0]
    n = len(model.dofs)
    for A in (M, C, K):
        assert A.shape == (n, n)
        np.testing.assert_array_equal(A, A.T)
    np.linalg.cholesky(M)  # raises unless M is symmetric positive definite
    assert np.linalg.eigvalsh(M).min() > 0
    assert_psd(C, "C")
    assert_psd(K + gravity_term(model), "K + m5*g*l*e_theta*e_theta^T")
    assert mats.Kb.shape == mats.Cb.shape == (1, n, len(model.inputs))


@pytest.mark.parametrize("name", ["headrest10", "headrest10_swap_43_34", "headrest10_no_gravity"])
def test_gravity_is_the_only_indefinite_part(name):
    """A neck with no torsion spring and no headrest: K is indefinite only through gravity."""
    model = load_model(name)
    K = model.assemble(model.params({"kr": 0.0, "k5h": 0.0, "c5h": 0.0})).K[0]
    G = gravity_term(model)
    assert_psd(K + G, "K + gravity")
    if MODELS[name]:
        assert np.linalg.eigvalsh(K).min() < -1.0  # the head falls over: -m5*g*l = -10.2 N*m/rad
        t = model.dofs.index("theta")
        assert K[t, t] == pytest.approx(-6.04 * 9.8 * 0.1727, rel=1e-12)
    else:
        assert_psd(K, "K")


# The damping-test rig has none of the seat variables the random designs vary (its one
# spring is the suspension's ks): its batch would not vary.
@pytest.mark.parametrize("name", sorted(set(MODELS) - PUBLISHED - {"suspension_seat_inert_mass"}))
def test_random_batch_structure(name):
    model = load_model(name)
    P = random_designs(model, 64, seed=zlib.crc32(name.encode()))
    mats = model.assemble(P)
    assert mats.M.shape[0] == mats.K.shape[0] == 64
    for A in (mats.M, mats.C, mats.K):
        np.testing.assert_array_equal(A, np.swapaxes(A, 1, 2))
    np.linalg.cholesky(mats.M)
    assert_psd(mats.C, "C")
    assert_psd(mats.K + gravity_term(model), "K + gravity")
    # The batch really varies: no two designs have the same K.
    flat = mats.K.reshape(64, -1)
    assert len(np.unique(flat, axis=0)) == 64


@pytest.mark.parametrize("name", ["harsha9", "headrest10"])
def test_batch_rows_equal_single_assembly(name):
    """Assembling a batch gives, row by row, what assembling each design alone gives."""
    model = load_model(name)
    P = random_designs(model, 8, seed=3)
    batch = model.assemble(P)
    for b in range(8):
        one = model.assemble(P[b])
        for key in ("M", "C", "K", "Kb", "Cb", "R"):
            np.testing.assert_allclose(getattr(batch, key)[b], getattr(one, key)[0], rtol=1e-14, atol=0)


# --------------------------------------------------------------------------- hand assembly

DOFS10 = ["z1", "x1", "z2", "x2", "z3", "x3", "z4", "x4", "z5", "theta"]
INPUTS = ["z0", "xb"]


def hand_matrices(p: dict[str, float], headrest: bool):
    """M, C, K, Kb, Cb from docs/model.md's tables, DOFs z1 x1 z2 x2 z3 x3 z4 x4 z5 [theta]."""
    n = 10 if headrest else 9
    idx = {name: i for i, name in enumerate(DOFS10[:n])}
    lh = p["l"] if headrest else None  # headrest to neck joint

    def q(**coef):
        v = np.zeros(n)
        for name, a in coef.items():
            v[idx[name]] = a
        return v

    def u(name):
        v = np.zeros(2)
        v[INPUTS.index(name)] = 1.0
        return v

    none = np.zeros(2)
    # (k, c, d, e): delta = d.q - e.u, written out row by row from the element table.
    elements = [
        (p["k1v"], p["c1v"], q(z1=1), u("z0")),  # 1v  z1 - z0
        (p["k1h"], p["c1h"], q(x1=1), u("xb")),  # 1h  x1 - xb
        (p["k2v"], p["c2v"], q(z2=1), u("z0")),  # 2v  z2 - z0
        (p["k2h"], p["c2h"], q(x2=1), u("xb")),  # 2h  x2 - xb
        (p["k4h"], p["c4h"], q(x4=1), u("xb")),  # 4h  x4 - xb
        (p["k4v"], p["c4v"], q(z4=1), u("z0")),  # 4v  z4 - z0
        (p["k21"], p["c21"], q(z2=1, z1=-1), none),  # 21  z2 - z1
        (p["k21"], p["c21"], q(x2=1, x1=-1), none),  # 21  x2 - x1
        (p["k32"], p["c32"], q(z3=1, z2=-1), none),  # 32  z3 - z2
        (p["k32"], p["c32"], q(x3=1, x2=-1), none),  # 32  x3 - x2
        (p["k42"], p["c42"], q(z4=1, z2=-1), none),  # 42  z4 - z2
        (p["k42"], p["c42"], q(x4=1, x2=-1), none),  # 42  x4 - x2
        (p["k43"], p["c43"], q(z4=1, z3=-1), none),  # 43  z4 - z3
        (p["k34"], p["c34"], q(x3=1, x4=-1), none),  # 34  x3 - x4
        (p["k54"], p["c54"], q(z5=1, z4=-1), none),  # 54  z5 - z4
    ]
    if headrest:
        elements += [
            (p["k5h"], p["c5h"], q(x4=1, theta=lh), u("xb")),  # 5h  x4 + l*theta - xb
            (p["k5v"], p["c5v"], q(z5=1), u("z0")),  # 5v  z5 - z0
            (p["kr"], p["cr"], q(theta=1), none),  # r   theta
        ]
    K = np.zeros((n, n))
    C = np.zeros((n, n))
    Kb = np.zeros((n, 2))
    Cb = np.zeros((n, 2))
    for k, c, d, e in elements:
        K += k * np.outer(d, d)
        C += c * np.outer(d, d)
        Kb += k * np.outer(d, e)
        Cb += c * np.outer(d, e)

    M = np.zeros((n, n))
    for i, mass in enumerate(["m1", "m2", "m3", "m4"]):
        M[2 * i, 2 * i] = M[2 * i + 1, 2 * i + 1] = p[mass]
    M[idx["z5"], idx["z5"]] = p["m5"]
    M[idx["x4"], idx["x4"]] += p["m5"]  # the head moves horizontally with x4 (+ l*theta)
    if headrest:
        t = idx["theta"]
        M[idx["x4"], t] = M[t, idx["x4"]] = p["m5"] * lh
        M[t, t] = p["m5"] * lh**2 + p["I"]
        K[t, t] -= p["m5"] * p["g"] * lh  # gravity on the head's inverted pendulum
    return M, C, K, Kb, Cb


def test_paper_tables_copy_has_all_values():
    p = paper_params()
    assert len(p) == 24 + 6 + 8
    assert p["k1v"] == 16000 and p["c4v"] == 334.5 and p["l"] == 0.1727 and p["I"] == 0.02497


@pytest.mark.parametrize("name,headrest", [("harsha9", False), ("headrest10", True)])
def test_nominal_parameters_are_the_papers(name, headrest):
    model = load_model(name)
    p = paper_params()
    used = {k: v for k, v in p.items() if k in model.param_index}
    expected = 29 if not headrest else 38
    assert len(model.param_names) == expected
    assert set(used) == set(model.param_names)
    changed = {k: (float(model.nominal[model.param_index[k]]), v) for k, v in used.items()
               if model.nominal[model.param_index[k]] != v}
    if changed:
        pytest.fail(shipped_model_changed(name, ", ".join(
            f"{k} = {a:g}, the paper (tests/data/paper_tables.yaml) says {b:g}"
            for k, (a, b) in changed.items())), pytrace=False)


@pytest.mark.parametrize("name,headrest", [("harsha9", False), ("headrest10", True)])
def test_hand_assembly_matches_package(name, headrest):
    model = load_model(name)
    n = 10 if headrest else 9
    assert model.dofs == DOFS10[:n]
    assert model.inputs == INPUTS
    p = paper_params()
    P = model.params({k: v for k, v in p.items() if k in model.param_index})
    mats = model.assemble(P)
    for key, ref in zip(("M", "C", "K", "Kb", "Cb"), hand_matrices(p, headrest), strict=True):
        got = getattr(mats, key)[0]
        assert got.shape == ref.shape, key
        # Elementwise with rtol 1e-12; zeros must be exactly zero.
        np.testing.assert_allclose(got, ref, rtol=1e-12, atol=0, err_msg=key)
        np.testing.assert_array_equal(got == 0, ref == 0, err_msg=key)


@pytest.mark.parametrize("name,headrest", [("harsha9", False), ("headrest10", True)])
def test_hand_assembly_matches_package_random_designs(name, headrest):
    """The same comparison for random seats: the parameters enter where the table says."""
    model = load_model(name)
    P = random_designs(model, 5, seed=11)
    mats = model.assemble(P)
    for b in range(5):
        p = dict(zip(model.param_names, P[b], strict=True))
        for key, ref in zip(("M", "C", "K", "Kb", "Cb"), hand_matrices(p, headrest), strict=True):
            np.testing.assert_allclose(getattr(mats, key)[b], ref, rtol=1e-12, atol=0, err_msg=key)


@pytest.mark.parametrize("name,headrest", [("harsha9", False), ("headrest10", True)])
def test_output_rows(name, headrest):
    """sth = z5 (over z0), sth_x = x4 [+ l*theta] (over xb)."""
    model = load_model(name)
    R = model.assemble().R[0]
    n = len(model.dofs)
    r_sth = np.zeros(n)
    r_sth[model.dofs.index("z5")] = 1
    r_x = np.zeros(n)
    r_x[model.dofs.index("x4")] = 1
    if headrest:
        r_x[model.dofs.index("theta")] = 0.1727
    assert model.outputs == ["sth", "sth_x"]
    np.testing.assert_array_equal(R[0], r_sth)
    np.testing.assert_allclose(R[1], r_x, rtol=1e-15, atol=0)
    assert [model.inputs[i] for i in model.output_input] == ["z0", "xb"]


def test_rigid_body_motion_stretches_nothing():
    """Moving every DOF with the frame stretches no element: K q_rigid = Kb u, C q_rigid = Cb u.

    The vertical rigid motion is z_i = z0; the horizontal one x_i = xb with theta = 0.
    """
    for name in ("harsha9", "headrest10"):
        model = load_model(name)
        mats = model.assemble(random_designs(model, 4, seed=5))
        for j, prefix in enumerate("zx"):
            rigid = np.array([d.startswith(prefix) for d in model.dofs], float)
            np.testing.assert_allclose(mats.K @ rigid, mats.Kb[..., j], rtol=1e-12, atol=1e-9)
            np.testing.assert_allclose(mats.C @ rigid, mats.Cb[..., j], rtol=1e-12, atol=1e-9)
