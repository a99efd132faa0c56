"""Damped modes against scipy.linalg.eig of the state matrix and against closed forms."""

from __future__ import annotations

import json
import textwrap

import numpy as np
import pytest
import scipy.linalg

from seatopt.model.core import load_model
from seatopt.model.modes import damped_modes


def reference_modes(M, C, K):
    """Underdamped modes (Im > 0) and real eigenvalues of [[0, I], [-M^-1 K, -M^-1 C]],
    by scipy, sorted by |lambda|, shapes divided by their largest entry."""
    n = M.shape[0]
    A = np.block([[np.zeros((n, n)), np.eye(n)],
                  [-np.linalg.solve(M, K), -np.linalg.solve(M, C)]])
    lam, V = scipy.linalg.eig(A)
    keep = lam.imag >= 0
    lam, V = lam[keep], V[:n, keep]
    order = np.argsort(np.abs(lam), kind="stable")
    lam, V = lam[order], V[:, order]
    V = V / V[np.argmax(np.abs(V), axis=0), np.arange(V.shape[1])]
    return lam, V.T


@pytest.mark.parametrize("name", ["harsha9", "headrest10"])
def test_modes_match_scipy_eig_of_the_state_matrix(name):
    model = load_model(name)
    rng = np.random.default_rng(1)
    P = model.params() * (1 + 0.3 * rng.random((3, len(model.param_names))))
    dm = damped_modes(model, P)
    mats = model.assemble(P)
    for b in range(P.shape[0]):
        lam, shapes = reference_modes(mats.M[b], mats.C[b], mats.K[b])
        k = int(dm.count[b])
        assert k == lam.size
        np.testing.assert_allclose(dm.eigenvalues[b, :k], lam, rtol=1e-9)
        np.testing.assert_allclose(dm.undamped_frequency_hz[b, :k], np.abs(lam) / (2 * np.pi), rtol=1e-9)
        np.testing.assert_allclose(dm.damped_frequency_hz[b, :k], lam.imag / (2 * np.pi),
                                   rtol=1e-9, atol=1e-12)
        np.testing.assert_allclose(dm.damping_ratio[b, :k], -lam.real / np.abs(lam), rtol=1e-9)
        np.testing.assert_allclose(dm.shapes[b, :k], shapes, atol=1e-8)
        assert np.all(np.isnan(dm.eigenvalues[b, k:]))
        assert set(dm.kinds[b, :k]) <= {"underdamped", "overdamped"}
        assert np.all((dm.kinds[b, :k] == "underdamped") == (lam.imag > 0))


def test_undamped_frequencies_are_recovered_without_damping():
    model = load_model("harsha9")
    zero = {n: 0.0 for n, p in model.spec.parameters.items() if p.kind == "damping"}
    dm = damped_modes(model, model.params(zero))
    fn = scipy.linalg.eigh(model.assemble(model.params(zero)).K[0],
                           model.assemble(model.params(zero)).M[0], eigvals_only=True)
    np.testing.assert_allclose(dm.undamped_frequency_hz[0, :dm.count[0]], np.sqrt(fn) / (2 * np.pi),
                               rtol=1e-9)
    np.testing.assert_allclose(dm.damping_ratio[0, :dm.count[0]], 0.0, atol=1e-9)
    assert dm.count[0] == len(model.dofs) and set(dm.kinds[0, :dm.count[0]]) == {"underdamped"}


CHAIN = """\
    name: chain3
    description: three masses in a chain, Rayleigh (proportional) damping C = alpha M + beta K
    dofs:
      z1: {kind: translation, direction: vertical}
      z2: {kind: translation, direction: vertical}
      z3: {kind: translation, direction: vertical}
    inputs:
      z0: {kind: translation, direction: vertical}
    parameters:
      m1: {value: 30, kind: mass}
      m2: {value: 20, kind: mass}
      m3: {value: 8, kind: mass}
      k1: {value: 60000, kind: stiffness}
      k2: {value: 40000, kind: stiffness}
      k3: {value: 15000, kind: stiffness}
      alpha: {value: ALPHA, kind: dimensionless}
      beta: {value: BETA, kind: dimensionless}
    inertia:
      m1: {coefficient: m1, of: {z1: 1}}
      m2: {coefficient: m2, of: {z2: 1}}
      m3: {coefficient: m3, of: {z3: 1}}
    elements:
      s1: {k: k1, c: beta*k1, delta: {z1: 1, z0: -1}}
      s2: {k: k2, c: beta*k2, delta: {z2: 1, z1: -1}}
      s3: {k: k3, c: beta*k3, delta: {z3: 1, z2: -1}}
      g1: {c: alpha*m1, delta: {z1: 1, z0: -1}}
      g2: {c: alpha*m2, delta: {z2: 1, z0: -1}}
      g3: {c: alpha*m3, delta: {z3: 1, z0: -1}}
    outputs:
      top: {response: {z3: 1}, input: z0}
    """


def chain(tmp_path, alpha, beta):
    path = tmp_path / "chain3.yaml"
    path.write_text(textwrap.dedent(CHAIN).replace("ALPHA", repr(alpha)).replace("BETA", repr(beta)))
    return load_model(path)


def test_proportional_damping_ratios_match_the_closed_form(tmp_path):
    alpha, beta = 2.0, 0.002
    model = chain(tmp_path, alpha, beta)
    mats = model.assemble()
    np.testing.assert_allclose(mats.C[0], alpha * mats.M[0] + beta * mats.K[0], rtol=1e-14)
    w2, _ = scipy.linalg.eigh(mats.K[0], mats.M[0])
    omega = np.sqrt(w2)
    zeta = (alpha / omega + beta * omega) / 2
    assert zeta.max() < 1  # every mode underdamped
    dm = damped_modes(model)
    assert dm.count[0] == 3 and list(dm.kinds[0, :3]) == ["underdamped"] * 3
    np.testing.assert_allclose(dm.undamped_frequency_hz[0, :3], omega / (2 * np.pi), rtol=1e-10)
    np.testing.assert_allclose(dm.damping_ratio[0, :3], zeta, rtol=1e-9)
    np.testing.assert_allclose(dm.damped_frequency_hz[0, :3], omega * np.sqrt(1 - zeta**2) / (2 * np.pi),
                               rtol=1e-9)
    # classical modes: real shapes (phase 0 or 180 deg), those of K v = w^2 M v
    _, Vk = scipy.linalg.eigh(mats.K[0], mats.M[0])
    Vk = Vk / Vk[np.argmax(np.abs(Vk), axis=0), np.arange(3)]
    np.testing.assert_allclose(dm.shapes[0, :3], Vk.T, atol=1e-9)


def test_overdamped_mode_is_reported_as_two_real_decays(tmp_path):
    # one mass, zeta = 2: lambda = -wn (zeta -+ sqrt(zeta^2 - 1))
    m, k = 10.0, 4000.0
    wn, zeta = np.sqrt(k / m), 2.0
    path = tmp_path / "one.yaml"
    path.write_text(textwrap.dedent(f"""\
        name: one
        dofs: {{z: {{kind: translation, direction: vertical}}}}
        inputs: {{z0: {{kind: translation, direction: vertical}}}}
        parameters:
          m: {{value: {m}, kind: mass}}
          k: {{value: {k}, kind: stiffness}}
          c: {{value: {float(2 * zeta * wn * m)!r}, kind: damping}}
        inertia: {{m: {{coefficient: m, of: {{z: 1}}}}}}
        elements: {{s: {{k: k, c: c, delta: {{z: 1, z0: -1}}}}}}
        outputs: {{t: {{response: {{z: 1}}, input: z0}}}}
        """))
    dm = damped_modes(load_model(path))
    expected = -wn * (zeta - np.array([1.0, -1.0]) * np.sqrt(zeta**2 - 1))  # slow, then fast
    assert dm.count[0] == 2 and list(dm.kinds[0]) == ["overdamped", "overdamped"]
    np.testing.assert_allclose(dm.eigenvalues[0].real, expected, rtol=1e-12)
    np.testing.assert_allclose(dm.decay_rate[0], -expected, rtol=1e-12)
    assert np.all(dm.damped_frequency_hz[0] == 0) and np.all(dm.damping_ratio[0] == 1.0)
    rows = dm.to_pandas()
    assert list(rows["kind"]) == ["overdamped", "overdamped"] and list(rows["mode"]) == [1, 2]


def test_a_head_too_heavy_for_its_neck_is_unstable():
    # neck torsion below m5*g*l and no headrest restoring force: theta diverges
    model = load_model("headrest10")
    P = model.params({"kr": 1.0, "k5h": 0.0, "c5h": 0.0})
    dm = damped_modes(model, P)
    kinds = list(dm.kinds[0, :dm.count[0]])
    assert "unstable" in kinds
    lam = dm.eigenvalues[0, kinds.index("unstable")]
    assert lam.real > 0 and dm.damping_ratio[0, kinds.index("unstable")] < 0
    # the same head stands with the nominal neck
    assert "unstable" not in set(damped_modes(model).kinds[0])


def test_a_design_alone_and_in_a_batch_gives_the_same_bits():
    model = load_model("headrest10")
    rng = np.random.default_rng(3)
    P = model.params() * (1 + 0.2 * rng.random((5, len(model.param_names))))
    batch, alone = damped_modes(model, P), damped_modes(model, P[2:3])
    np.testing.assert_array_equal(batch.eigenvalues[2], alone.eigenvalues[0])
    np.testing.assert_array_equal(batch.shapes[2], alone.shapes[0])


def test_shapes_are_exactly_zero_off_their_block_and_one_at_their_pivot():
    model = load_model("harsha9")
    dm = damped_modes(model)
    vertical = [model.dofs.index(d) for d in ("z1", "z2", "z3", "z4", "z5")]
    for k in range(dm.count[0]):
        s = dm.shapes[0, k]
        assert np.max(np.abs(s)) == 1.0 and 1.0 + 0j in s
        on = np.abs(s[vertical]).max() > 0
        other = [i for i in range(len(model.dofs)) if (i in vertical) != on]
        assert np.all(s[other] == 0)


def test_records_are_json_ready():
    model = load_model("headrest10")
    recs = damped_modes(model).to_records(0)
    text = json.dumps(recs)
    back = json.loads(text)
    assert back[0]["mode"] == 1 and set(back[0]["shape"]) == set(model.dofs)
    assert back[0]["shape"]["theta"]["unit"] == "rad"
    # an overdamped decay has no frequency: null, as docs/guide/occupants.md's schema says
    assert all(r["frequency_hz"] is None if r["kind"] == "overdamped"
               else r["frequency_hz"] <= r["undamped_frequency_hz"] + 1e-12 for r in back)
    assert any(r["kind"] == "overdamped" for r in back)  # headrest10 has such decays


def test_text_lists_every_mode_of_a_design():
    model = load_model("harsha9")
    dm = damped_modes(model, model.params({"k1v": [16000, 30000]}))
    lines = dm.text(1).splitlines()
    assert len(lines) == 2 + dm.count[1]
    assert lines[2].split()[:2] == ["1", "underdamped"]
    assert float(lines[2].split()[2]) == pytest.approx(dm.damped_frequency_hz[1, 0], abs=5e-4)
