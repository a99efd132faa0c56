"""The fast frequency response equals the reference solve (paper Eq. 2) to 1e-9 relative.

Error per point is ``|H_fast - H_ref| / |H_ref|``, maximised over designs, outputs and
frequencies. Designs: the seat springs and dampers log-uniform between 0.1x and 10x
nominal (the optimiser's bounds), the bounds' corners, lightly damped extremes, and
designs with a lightly damped resonance inside the objective's bands.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import band_magnitudes, seat_names

from seatopt import load_model
from seatopt.model import response

TOL = 1e-9
BANDS = {"sth": (4.0, 8.0), "sth_x": (1.0, 2.0)}  # the objective's bands [Hz]
MODELS = ["harsha9", "headrest10"]
VARIANTS = ["harsha9_backrest_input", "harsha9_swap_43_34", "harsha9_table7",
            "harsha9_vertical_links", "headrest10_backrest_input", "headrest10_inertia_neck",
            "headrest10_no_gravity", "headrest10_swap_43_34", "headrest10_table7",
            "headrest10_vertical_links"]


def designs(model, scale: np.ndarray) -> np.ndarray:
    """Parameter rows with the seat variables at ``scale`` (B, n_seat) times nominal."""
    names = seat_names(model)
    nominal = np.array([model.nominal[model.param_index[k]] for k in names])
    return model.params({k: nominal[i] * scale[:, i] for i, k in enumerate(names)})


def random_scale(model, n: int, seed: int) -> np.ndarray:
    return 10.0 ** np.random.default_rng(seed).uniform(-1, 1, (n, len(seat_names(model))))


def max_rel_error(model, f, P, outputs=None, **kw) -> float:
    fast = model.frequency_response(f, P, outputs=outputs, **kw).response
    ref = model.frequency_response(f, P, outputs=outputs, method="direct").response
    return float(np.max(np.abs(fast - ref) / np.abs(ref)))


GRIDS = {
    "0.5-20 Hz, 400 points": np.linspace(0.5, 20.0, 400),
    "optimiser bands, df 0.005 Hz": np.r_[np.linspace(1, 2, 201), np.linspace(4, 8, 801)],
    "unsorted, repeated": np.r_[np.linspace(20, 0.5, 97), [5.0] * 3, 0.0, 1e-3],
}


@pytest.mark.parametrize("grid", list(GRIDS))
@pytest.mark.parametrize("name", MODELS)
def test_random_designs(name, grid):
    model = load_model(name)
    P = designs(model, random_scale(model, 300, seed=11))
    assert max_rel_error(model, GRIDS[grid], P) <= TOL


@pytest.mark.parametrize("name", MODELS)
def test_nominal_and_corners(name):
    model = load_model(name)
    k = np.array([s[0] == "k" for s in seat_names(model)])
    corners = np.array([np.ones(k.size), np.full(k.size, 0.1), np.full(k.size, 10.0),
                        np.where(k, 10.0, 0.1), np.where(k, 0.1, 10.0)])
    f = np.linspace(0.5, 20.0, 2000)
    assert max_rel_error(model, f, designs(model, corners)) <= TOL


@pytest.mark.parametrize("name", MODELS)
def test_lightly_damped_extremes(name):
    """Every seat damper at its lower bound; springs at the upper bound, or random."""
    model = load_model(name)
    k = np.array([s[0] == "k" for s in seat_names(model)])
    scale = random_scale(model, 200, seed=12)
    scale[:, ~k] = 0.1
    scale[0, k] = 10.0
    f = np.linspace(0.5, 20.0, 1000)
    assert max_rel_error(model, f, designs(model, scale)) <= TOL


def resonant_designs(model, output: str, n: int) -> tuple[np.ndarray, np.ndarray]:
    """The ``n`` designs whose ``output`` has the highest resonance peak inside its band.

    Screened by each pole's peak height ``|R_k| / |Re p_k|``; returns the parameter rows
    and the damped natural frequency [Hz] of that pole.
    """
    lo, hi = BANDS[output]
    scale = random_scale(model, 3000, seed=13)
    scale[::2, [s[0] == "c" for s in seat_names(model)]] = 0.1  # half of them lightly damped
    P = designs(model, scale)
    mats = model.assemble(P)
    o = model.outputs.index(output)
    dofs, u, _ = next(g for g in model._output_groups if o in g[2])
    ix = np.ix_(np.arange(len(P)), dofs, dofs)
    poles, res, *_ = response.poles_residues(
        mats.M[ix], mats.C[ix], mats.K[ix], mats.Kb[:, dofs, u], mats.Cb[:, dofs, u],
        mats.R[:, [o]][:, :, dofs])
    f_d = np.abs(poles.imag) / (2 * np.pi)
    height = np.where((f_d >= lo) & (f_d <= hi), np.abs(res[:, 0]) / -poles.real, 0.0)
    best = np.argsort(-height.max(axis=1))[:n]
    assert np.all(height[best].max(axis=1) > 0), "too few resonant designs found"
    return P[best], f_d[best, np.argmax(height[best], axis=1)]


@pytest.mark.parametrize("output", list(BANDS))
@pytest.mark.parametrize("name", MODELS)
def test_band_on_a_resonance(name, output):
    """The objective's band contains a lightly damped pole: the peak is on the grid."""
    model = load_model(name)
    P, f_peak = resonant_designs(model, output, 40)
    lo, hi = BANDS[output]
    f = np.unique(np.r_[np.linspace(lo, hi, 4001), f_peak])  # 0.001 Hz or finer, and the peaks
    assert max_rel_error(model, f, P, outputs=[output]) <= TOL
    H = model.frequency_response(f_peak, P, outputs=[output], method="direct").response
    peak = np.abs(H[np.arange(len(P)), 0, np.arange(len(P))])  # each design at its own peak
    assert np.median(peak) > 2  # they are resonances, not flat responses


@pytest.mark.parametrize("name", VARIANTS)
def test_model_variants(name):
    model = load_model(name)
    P = designs(model, np.vstack([np.ones(len(seat_names(model))), random_scale(model, 40, seed=14)]))
    assert max_rel_error(model, np.linspace(0.5, 20.0, 400), P) <= TOL


@pytest.mark.parametrize("name", MODELS)
def test_every_fallback_is_exact(name):
    """Each stage on its own: Chebyshev, elimination, modal (pole–residue), the forced fallback."""
    model = load_model(name)
    P = designs(model, random_scale(model, 100, seed=15))
    f = np.linspace(0.5, 20.0, 300)
    w = 2 * np.pi * f
    mats = model.assemble(P)
    for dofs, u, outs in model._output_groups:
        ix = np.ix_(np.arange(len(P)), dofs, dofs)
        args = (mats.M[ix], mats.C[ix], mats.K[ix], mats.Kb[:, dofs, u], mats.Cb[:, dofs, u],
                mats.R[:, outs][:, :, dofs])
        ref = response.direct_response(*args, w)
        cheb, bound = response.chebyshev_response(*args, w)
        elim, _ = response.chebyshev_response(*args, w, interpolate=False)
        modal, _ = response.modal_response(*args, w)
        for H in (cheb, elim, modal):
            assert np.max(np.abs(H - ref) / np.abs(ref)) <= TOL
        assert np.mean(bound <= 1e-10) > 0.95  # the fallback stays rare
    # rtol below rounding: every point goes through the direct solve
    assert max_rel_error(model, f, P, rtol=1e-300) <= 1e-12  # block vs full solve


def test_bound_covers_the_error():
    """The Chebyshev and modal error bounds are upper bounds in practice."""
    model = load_model("headrest10")
    P = designs(model, random_scale(model, 300, seed=16))
    w = 2 * np.pi * np.linspace(0.5, 20.0, 400)
    mats = model.assemble(P)
    for dofs, u, outs in model._output_groups:
        ix = np.ix_(np.arange(len(P)), dofs, dofs)
        args = (mats.M[ix], mats.C[ix], mats.K[ix], mats.Kb[:, dofs, u], mats.Cb[:, dofs, u],
                mats.R[:, outs][:, :, dofs])
        ref = response.direct_response(*args, w)
        H, bound = response.chebyshev_response(*args, w)
        assert np.all(np.abs(H - ref) / np.abs(ref) <= bound[:, :, None])
        form = response.modal_form(*args)
        H, bound = response.evaluate_modal(form, w)
        assert np.all(np.abs(H - ref) / np.abs(ref) <= bound)


@pytest.mark.parametrize("name", MODELS)
def test_band_magnitudes(name):
    """``Model.band_magnitudes``: each output on its own band, = |reference|."""
    model = load_model(name)
    P = designs(model, random_scale(model, 200, seed=17))
    bands = {o: np.linspace(*BANDS[o], 801 if o == "sth" else 201) for o in BANDS}
    mags = band_magnitudes(model, bands, P)
    for o, f in bands.items():
        ref = np.abs(model.frequency_response(f, P, outputs=[o], method="direct").response[:, 0])
        assert mags[o].shape == (len(P), f.size)
        assert np.max(np.abs(mags[o] - ref) / ref) <= TOL


@pytest.mark.parametrize("name", MODELS)
def test_a_design_does_not_depend_on_its_batch(name):
    """Bit for bit: the GA's results must not depend on which designs share a batch."""
    model = load_model(name)
    P = designs(model, random_scale(model, 60, seed=18))
    for f in (np.linspace(0.5, 20.0, 400), np.linspace(4.0, 8.0, 801)):
        full = model.frequency_response(f, P).response
        mags = band_magnitudes(model, {"sth": f}, P)["sth"]
        for part in (slice(0, 1), slice(9, 10), slice(3, 40), slice(17, 60)):
            assert np.array_equal(model.frequency_response(f, P[part]).response, full[part])
            assert np.array_equal(band_magnitudes(model, {"sth": f}, P[part])["sth"], mags[part])
        for i, o in enumerate(model.outputs):  # nor on which other outputs are asked for
            assert np.array_equal(model.frequency_response(f, P, outputs=[o]).response[:, 0], full[:, i])


@pytest.mark.slow
def test_large_batches_do_not_change_a_design():
    """Batches of 16k +- 1 designs (beyond any block or chunk size) give every design
    the same bits as evaluating it on its own or in a small batch."""
    model = load_model("headrest10")
    P = designs(model, random_scale(model, 16385, seed=19))
    bands = {"sth": np.linspace(4.0, 8.0, 161), "sth_x": np.linspace(1.0, 2.0, 41)}
    full = band_magnitudes(model, bands, P)
    probe = [0, 1, 8191, 16382, 16383, 16384]
    for size in (16383, 16384):
        part = band_magnitudes(model, bands, P[:size])
        for o in bands:
            assert np.array_equal(part[o], full[o][:size])
    for i in probe:
        one = band_magnitudes(model, bands, P[i:i + 1])
        for o in bands:
            assert np.array_equal(one[o][0], full[o][i])
    f = np.linspace(0.5, 20.0, 60)
    H = model.frequency_response(f, P[:16385]).response
    for i in probe:
        assert np.array_equal(model.frequency_response(f, P[i:i + 1]).response[0], H[i])


def test_a_free_body_at_zero_frequency_is_not_finite_on_the_fast_path():
    """No spring or damper holds the occupant: at 0 Hz the system is singular (the direct
    solve gives NaN) and the fast path must say so too, not report a finite value."""
    model = load_model("harsha9")
    seat = [n for n in model.param_names if n[0] in "kc" and n not in ("k3v", "c3v")]
    P = model.params({n: 0.0 for n in seat})
    f = np.array([0.0, 0.5, 1.0])
    with np.errstate(all="ignore"):
        fast = np.abs(model.frequency_response(f, P, method="fast").response)
        direct = np.abs(model.frequency_response(f, P, method="direct").response)
    assert np.isnan(direct[..., 0]).all(), "the reference no longer sees the singularity"
    assert np.isnan(fast[..., 0]).all()
    np.testing.assert_array_equal(fast[..., 1:], direct[..., 1:])
