"""Frequency response against independent computations: closed forms, the static limit, a
time-domain simulation of Eq. 1, and the fast path against the direct solve."""

from __future__ import annotations

import numpy as np
import pytest
import scipy.linalg
import yaml
from helpers import DATA, random_designs, shipped_model_changed
from scipy.integrate import solve_ivp

from seatopt import load_model

FOLLOWS_FRAME = [  # models whose body follows the frame rigidly as f -> 0, in both directions
    "harsha9", "harsha9_swap_43_34", "harsha9_table7", "harsha9_vertical_links",
    "headrest10", "headrest10_swap_43_34", "headrest10_table7", "headrest10_vertical_links",
    "headrest10_no_gravity", "headrest10_inertia_neck",
]
BACKREST_INPUT = ["harsha9_backrest_input", "headrest10_backrest_input"]


# --------------------------------------------------------------------------- f -> 0

@pytest.mark.parametrize("name", FOLLOWS_FRAME)
def test_low_frequency_limit_is_one(name):
    df = load_model(name).frequency_response([1e-3]).to_pandas()
    assert df.sth[0] == pytest.approx(1.0, abs=1e-4)
    assert df.sth_x[0] == pytest.approx(1.0, abs=1e-4)


@pytest.mark.parametrize("name", ["harsha9", "headrest10"])
def test_low_frequency_limit_random_designs(name):
    model = load_model(name)
    H = np.abs(model.frequency_response([1e-3], random_designs(model, 50, seed=2, corners=True)).response)
    np.testing.assert_allclose(H, 1.0, atol=1e-4)


@pytest.mark.parametrize("name", BACKREST_INPUT)
def test_low_frequency_limit_backrest_input(name):
    """With the pan fixed horizontally, STH_x(0) is the static deflection K^-1 Kb, below 1."""
    model = load_model(name)
    df = model.frequency_response([1e-3, 1e-4]).to_pandas()
    assert df.sth[1] == pytest.approx(1.0, abs=1e-6)
    mats = model.assemble()
    u = model.inputs.index("xb")
    q_static = np.linalg.solve(mats.K[0], mats.Kb[0, :, u])
    static = abs(mats.R[0, model.outputs.index("sth_x")] @ q_static)
    assert 0.5 < static < 0.95
    assert abs(df.sth_x[1] - 1.0) > 0.05
    assert df.sth_x[1] == pytest.approx(static, rel=1e-6)


# --------------------------------------------------------------------------- closed forms

def oscillator_closed_form(f, m, k, c):
    w = 2 * np.pi * f
    return np.sqrt((k**2 + (c * w) ** 2) / ((k - m * w**2) ** 2 + (c * w) ** 2))


@pytest.mark.parametrize("method", ["fast", "direct"])
def test_one_dof_oscillator(method):
    model = load_model(DATA / "oscillator1.yaml")
    m, k, c = 2.0, 800.0, 5.0
    fn = np.sqrt(k / m) / (2 * np.pi)
    f = np.sort(np.r_[np.linspace(0.01, 20, 1999), fn, fn * (1 - 1e-3), fn * (1 + 1e-3)])
    H = model.frequency_response(f, method=method).response
    assert H.shape == (1, 1, f.size)
    np.testing.assert_allclose(np.abs(H[0, 0]), oscillator_closed_form(f, m, k, c), rtol=1e-10)
    # The complex value too: (k + j w c) / (k - m w^2 + j w c).
    w = 2 * np.pi * f
    np.testing.assert_allclose(H[0, 0], (k + 1j * w * c) / (k - m * w**2 + 1j * w * c), rtol=1e-10)
    # Resonance really is on the grid: |H| there is about 1/(2 zeta) = 8.
    assert np.abs(H).max() > 7.5


@pytest.mark.parametrize("method", ["fast", "direct"])
def test_one_dof_oscillator_parameter_batch(method):
    model = load_model(DATA / "oscillator1.yaml")
    m = np.array([0.5, 2.0, 9.0])
    k = np.array([100.0, 800.0, 50000.0])
    c = np.array([0.3, 5.0, 400.0])
    fr = model.frequency_response(np.linspace(0.1, 40, 400), {"m": m, "k": k, "c": c}, method=method)
    df = fr.to_pandas()
    assert fr.designs == ["design 0", "design 1", "design 2"]
    for b in range(3):
        part = df[df.design == f"design {b}"]
        assert len(part) == 400
        np.testing.assert_allclose(part.t, oscillator_closed_form(part.freq_hz, m[b], k[b], c[b]),
                                   rtol=1e-10)


@pytest.mark.parametrize("method", ["fast", "direct"])
def test_one_dof_lever_with_gravity(method):
    """Coefficients naming parameters (delta {theta: l}, output {theta: l}, -mh*g*h)."""
    model = load_model(DATA / "lever1.yaml")
    p = yaml.safe_load((DATA / "lever1.yaml").read_text())["parameters"]
    inertia, lv, k, c, mh, g, h = (p[n]["value"] for n in ("I", "l", "k", "c", "mh", "g", "h"))
    k_eff = k * lv**2 - mh * g * h
    fn = np.sqrt(k_eff / inertia) / (2 * np.pi)
    f = np.sort(np.r_[np.linspace(0.01, 30, 1500), fn])
    w = 2 * np.pi * f
    # I th'' + c l^2 th' + (k l^2 - mh g h) th = l (k z0 + c z0'); output l*th.
    ref = lv**2 * (k + 1j * w * c) / (k_eff - inertia * w**2 + 1j * w * c * lv**2)
    H = model.frequency_response(f, method=method).response[0, 0]
    np.testing.assert_allclose(H, ref, rtol=1e-10)
    np.testing.assert_allclose(model.natural_frequencies()[0], fn, rtol=1e-12)
    # f -> 0: the tip does not follow the base exactly, gravity softens the lever.
    H0 = model.frequency_response([1e-5], method=method).response[0, 0, 0]
    assert abs(H0) == pytest.approx(k * lv**2 / k_eff, rel=1e-9)


# --------------------------------------------------------------------------- time domain

def simulate_steady_state(M, C, K, Kb, Cb, r, inp, f, periods=2):
    """Integrate M q'' + C q' + K q = Kb u + Cb u' from rest with u_inp = sin(w t), other
    inputs zero, and fit r @ q over the last ``periods`` periods by a sin(w t) + b cos(w t).

    Returns the complex amplitudes a + j b of the last and of the previous window (their
    difference shows whether the transient has died out)."""
    n = M.shape[0]
    m_inv = np.linalg.inv(M)
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-m_inv @ K, -m_inv @ C]])
    bk = m_inv @ Kb[:, inp]
    bc = m_inv @ Cb[:, inp]
    w = 2 * np.pi * f

    def rhs(t, x):
        dx = A @ x
        dx[n:] += bk * np.sin(w * t) + bc * (w * np.cos(w * t))
        return dx

    # Long enough for the slowest free mode to decay by e^-15 (and at least 10 periods).
    decay = -np.max(scipy.linalg.eigvals(A).real)
    T = 2 * np.pi / w
    t_end = np.ceil(max(15.0 / decay, 10 * T) / T) * T
    t_eval = np.linspace(t_end - 2 * periods * T, t_end, 2 * periods * 64 + 1)
    sol = solve_ivp(rhs, (0.0, t_end), np.zeros(2 * n), method="LSODA", jac=lambda t, x: A,
                    t_eval=t_eval, rtol=1e-10, atol=1e-13)
    assert sol.success, sol.message
    y = r @ sol.y[:n]

    def fit(sl):
        X = np.column_stack([np.sin(w * t_eval[sl]), np.cos(w * t_eval[sl])])
        (a, b), *_ = np.linalg.lstsq(X, y[sl], rcond=None)
        return a + 1j * b

    half = t_eval.size // 2
    return fit(slice(half, None)), fit(slice(0, half + 1))


# (model, output, frequencies [Hz]) off resonance; the resonance itself is added at the
# curve's own peak, read from the model (harsha9 vertical about 4.5 Hz, horizontal 1.03 Hz;
# headrest10 vertical 8.36 Hz, horizontal 1.21 Hz for the shipped files).
TIME_DOMAIN_CASES = [
    ("harsha9", "sth", [1.0, 9.0, 15.0]),
    ("harsha9", "sth_x", [0.4, 2.3, 5.0]),
    ("headrest10", "sth", [2.0, 5.5, 15.0]),
    ("headrest10", "sth_x", [0.5, 2.5, 5.0]),
]


@pytest.mark.parametrize("name,output,freqs", TIME_DOMAIN_CASES)
def test_time_domain_simulation(name, output, freqs):
    model = load_model(name)
    fine = np.arange(0.2, 20, 0.01)
    peak = fine[np.argmax(model.frequency_response(fine).to_pandas()[output])]
    freqs = sorted([*freqs, float(peak)])
    mats = model.assemble()
    M, C, K, Kb, Cb = (getattr(mats, key)[0] for key in ("M", "C", "K", "Kb", "Cb"))
    o = model.outputs.index(output)
    inp = model.inputs.index({"sth": "z0", "sth_x": "xb"}[output])
    r = mats.R[0, o]
    df = model.frequency_response(freqs).to_pandas()
    H = model.frequency_response(freqs).response[0, o]
    for i, f in enumerate(freqs):
        last, before = simulate_steady_state(M, C, K, Kb, Cb, r, inp, f)
        assert abs(last - before) < 1e-4 * abs(last), f"transient not decayed at {f} Hz"
        assert abs(last) == pytest.approx(df[output][i], rel=5e-3), f"{name} {output} at {f} Hz"
        # The phase agrees too (|error| / |H| < 0.5% includes a phase error below 0.005 rad).
        assert abs(last - H[i]) < 5e-3 * abs(H[i]), f"{name} {output} at {f} Hz"
    # At the peak the response is a resonance, above the static value 1.
    assert df[output].max() > 1.2


def test_time_domain_simulation_with_the_other_input_zero():
    """Driving xb does not move z5 and driving z0 does not move x4 + l*theta (headrest10)."""
    model = load_model("headrest10")
    mats = model.assemble()
    M, C, K, Kb, Cb = (getattr(mats, key)[0] for key in ("M", "C", "K", "Kb", "Cb"))
    R = mats.R[0]
    last, _ = simulate_steady_state(M, C, K, Kb, Cb, R[0], model.inputs.index("xb"), 1.2)
    assert abs(last) < 1e-8
    last, _ = simulate_steady_state(M, C, K, Kb, Cb, R[1], model.inputs.index("z0"), 8.4)
    assert abs(last) < 1e-8


# --------------------------------------------------------------------------- fast = direct

@pytest.mark.parametrize("name", ["harsha9", "headrest10"])
def test_fast_equals_direct_random_designs(name):
    model = load_model(name)
    P = random_designs(model, 300, seed=7, corners=True)
    f = np.r_[1e-3, np.linspace(0.05, 30, 400), 80.0]
    fast = model.frequency_response(f, P, method="fast").response
    direct = model.frequency_response(f, P, method="direct").response
    assert fast.shape == direct.shape == (P.shape[0], 2, f.size)
    rel = np.abs(fast - direct) / np.abs(direct)
    assert rel.max() < 1e-9, f"max relative difference {rel.max():.3g}"
    # The designs differ: the curves spread over a wide range.
    peaks = np.abs(direct).max(axis=2)
    assert peaks.max(axis=0).min() > 2 * peaks.min(axis=0).max()


@pytest.mark.parametrize("name", FOLLOWS_FRAME + BACKREST_INPUT)
def test_fast_equals_direct_every_variant(name):
    model = load_model(name)
    P = random_designs(model, 20, seed=8, corners=True)
    f = np.r_[1e-3, np.linspace(0.1, 25, 120)]
    fast = model.frequency_response(f, P).response
    direct = model.frequency_response(f, P, method="direct").response
    rel = np.abs(fast - direct) / np.abs(direct)
    assert rel.max() < 1e-9, f"max relative difference {rel.max():.3g}"


@pytest.mark.parametrize("name", ["harsha9", "headrest10"])
def test_direct_method_solves_eq2(name):
    """method='direct' is Eq. 2 solved here by hand, one frequency at a time."""
    model = load_model(name)
    P = random_designs(model, 3, seed=9)
    f = np.array([0.7, 1.1, 4.5, 8.4, 17.0])
    H = model.frequency_response(f, P, method="direct").response
    mats = model.assemble(P)
    for b in range(3):
        for i, fi in enumerate(f):
            w = 2 * np.pi * fi
            Z = mats.K[b] - w**2 * mats.M[b] + 1j * w * mats.C[b]
            for o, u in enumerate(model.output_input):
                q = np.linalg.solve(Z, mats.Kb[b, :, u] + 1j * w * mats.Cb[b, :, u])
                assert H[b, o, i] == pytest.approx(mats.R[b, o] @ q, rel=1e-12)


def test_outputs_subset_and_order():
    model = load_model("headrest10")
    f = np.linspace(0.5, 10, 50)
    both = model.frequency_response(f).response
    only_x = model.frequency_response(f, outputs=["sth_x"]).response
    swapped = model.frequency_response(f, outputs=["sth_x", "sth"], method="direct").response
    np.testing.assert_allclose(only_x[:, 0], both[:, 1], rtol=1e-12)
    np.testing.assert_allclose(swapped[:, 0], both[:, 1], rtol=1e-9)
    np.testing.assert_allclose(swapped[:, 1], both[:, 0], rtol=1e-9)


# --------------------------------------------------------------------------- the paper

def test_harsha9_nominal_peaks():
    """The nominal curves have the paper's shape (Fig. 3): vertical peak 2.2-2.4 near 4.5 Hz,
    horizontal peak above 1.5 near 1 Hz."""
    model = load_model("harsha9")
    f = np.arange(0.1, 20.0, 0.005)
    df = model.frequency_response(f).to_pandas()
    i, j = df.sth.idxmax(), df.sth_x.idxmax()
    found = (f"vertical peak {df.sth[i]:.3f} at {df.freq_hz[i]:.3f} Hz, "
             f"horizontal {df.sth_x[j]:.3f} at {df.freq_hz[j]:.3f} Hz")
    ok = (4.3 <= df.freq_hz[i] <= 4.7 and 2.2 <= df.sth[i] <= 2.4 and 0.8 <= df.freq_hz[j] <= 1.3
          and df.sth_x[j] > 1.5)
    assert ok, shipped_model_changed("harsha9", found)
