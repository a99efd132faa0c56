"""Attack suite, Python API: batch independence of assembly and response, and what the
API refuses (it must reject what the CLI rejects).

Batch independence is what makes a resumed or regrouped run equal an uninterrupted one
bit for bit: a design's matrices and response must not depend on how many designs share
its batch, nor on the memory layout of the parameter rows. Batch sizes are taken around
every blocking boundary of the BLAS calls (all of 1..70, and multiples of 16 +- 1 up to
129).
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import band_magnitudes
from threadpoolctl import threadpool_limits

from seatopt import load_model
from seatopt.errors import ModelError

MODELS = ("harsha9", "headrest10")
N_MAX = 129
SIZES = sorted(set(range(1, 71)) | {16 * k + d for k in range(1, 9) for d in (-1, 0, 1)})
F = np.linspace(0.5, 20.0, 97)
KEYS = ("M", "C", "K", "Kb", "Cb", "R")


def _designs(model, n: int, seed: int = 0) -> np.ndarray:
    """Every parameter log-uniform in [0.2, 5] x nominal (rows in C order)."""
    rng = np.random.default_rng(seed)
    return model.nominal * np.exp(rng.uniform(np.log(0.2), np.log(5.0), (n, model.nominal.size)))


@pytest.fixture(scope="module", params=MODELS)
def singles(request):
    """Each design assembled and solved alone (batch of one): the reference."""
    model = load_model(request.param)
    P = _designs(model, N_MAX)
    with threadpool_limits(limits=1):
        mats = [model.assemble(P[i:i + 1]) for i in range(N_MAX)]
        H = np.concatenate([model.frequency_response(F, P[i:i + 1]).response for i in range(N_MAX)])
        bands = {"sth": np.linspace(4, 8, 161), "sth_x": np.linspace(1, 2, 41)}
        mags = [band_magnitudes(model, bands, P[i:i + 1]) for i in range(N_MAX)]
    ref = {k: np.concatenate([getattr(m, k) for m in mats]) for k in KEYS}
    return model, P, ref, H, bands, mags


def _layouts(P: np.ndarray) -> dict[str, np.ndarray]:
    return {"C": P, "F": np.asfortranarray(P), "strided": np.repeat(P, 2, axis=1)[:, ::2],
            "reversed-view": P[::-1][::-1]}


@pytest.mark.parametrize("B", SIZES)
def test_assemble_and_the_response_do_not_depend_on_the_batch(singles, B):
    model, P, ref, H, _, _ = singles
    with threadpool_limits(limits=1):
        for layout, X in _layouts(P[:B]).items():
            mats = model.assemble(X)
            for k in KEYS:
                got = getattr(mats, k)
                assert np.array_equal(got, ref[k][:B]), (
                    f"{model.name}: {k} of a batch of {B} ({layout}) differs from the designs "
                    f"assembled alone at rows {np.flatnonzero((got != ref[k][:B]).any(axis=(1, 2)))}")
            Hb = model.frequency_response(F, X).response
            bad = np.flatnonzero((Hb != H[:B]).any(axis=(1, 2)))
            assert bad.size == 0, (f"{model.name}: the response of a batch of {B} ({layout}) differs at "
                                   f"rows {bad}")


@pytest.mark.parametrize("B", [1, 15, 16, 17, 31, 32, 33, 48, 64, 65, 129])
def test_band_magnitudes_do_not_depend_on_the_batch(singles, B):
    model, P, _, _, bands, mags = singles
    with threadpool_limits(limits=1):
        got = band_magnitudes(model, bands, np.asfortranarray(P[:B]))
    for o in bands:
        want = np.concatenate([m[o] for m in mags[:B]])
        assert np.array_equal(got[o], want), f"{model.name} {o}: batch of {B} differs"


def test_a_design_gives_the_same_bits_anywhere_in_a_batch(singles):
    """The same design at every position of a 70-row batch of others."""
    model, P, ref, H, _, _ = singles
    X = np.tile(P[5], (70, 1))
    X[::2] = P[:35]
    with threadpool_limits(limits=1):
        K = model.assemble(X).K
        Hb = model.frequency_response(F, X).response
    assert all(np.array_equal(K[i], ref["K"][5]) for i in range(1, 70, 2))
    assert all(np.array_equal(Hb[i], H[5]) for i in range(1, 70, 2))


# --------------------------------------------------------------------------- refusals

@pytest.fixture(scope="module")
def h9():
    return load_model("harsha9")


def _row(model, **values):
    P = model.nominal.copy()
    for k, v in values.items():
        P[model.param_index[k]] = v
    return P[None, :]


NON_PHYSICAL = [
    ("m1", -1.0, "mass must be > 0"), ("m1", 0.0, "mass must be > 0"),
    ("m4", -80.0, "mass must be > 0"), ("k1v", -5.0, "stiffness must be >= 0"),
    ("c2v", -1.0, "damping must be >= 0"), ("k4h", np.nan, "finite"), ("c1v", np.inf, "finite"),
    ("k1v", -np.inf, "finite"), ("k1v", 1e200, "magnitude"), ("m1", 1e-200, "magnitude"),
    ("k32", 1e13, "magnitude"), ("c43", 1e-13, "magnitude"),
]


@pytest.mark.parametrize("name,value,words", NON_PHYSICAL, ids=[f"{n}={v}" for n, v, _ in NON_PHYSICAL])
@pytest.mark.parametrize("api", ["assemble", "frequency_response(rows)", "frequency_response(names)",
                                 "params"])
def test_non_physical_parameters_are_refused(h9, api, name, value, words):
    with pytest.raises(ModelError, match=words) as info:
        if api == "assemble":
            h9.assemble(_row(h9, **{name: value}))
        elif api == "frequency_response(rows)":
            h9.frequency_response([1.0, 2.0], _row(h9, **{name: value}))
        elif api == "frequency_response(names)":
            h9.frequency_response([1.0], {name: value})
        else:
            h9.params({name: value})
    assert isinstance(info.value, ValueError)
    assert name in str(info.value)


BAD_SHAPES = {
    "3-D": lambda n: np.ones((2, 3, n)),
    "one column short": lambda n: np.ones((4, n - 1)),
    "one column too many": lambda n: np.ones((4, n + 1)),
    "transposed": lambda n: np.ones((n, 3)),
    "scalar": lambda n: 1.0,
    "1-D too short": lambda n: np.ones(n - 2),
    "strings": lambda n: np.array([["a"] * n]),
    "complex": lambda n: np.ones((1, n)) * (1 + 1j),
    "ragged": lambda n: [[1.0] * n, [1.0]],
}


@pytest.mark.parametrize("case", list(BAD_SHAPES))
@pytest.mark.parametrize("api", ["assemble", "frequency_response", "_magnitudes", "natural_frequencies"])
def test_wrong_parameter_shapes_name_the_expected_shape(h9, api, case):
    P = BAD_SHAPES[case](len(h9.param_names))
    with pytest.raises(ValueError, match=rf"shape \(B, {len(h9.param_names)}\)|real numbers"):
        if api == "assemble":
            h9.assemble(P)
        elif api == "frequency_response":
            h9.frequency_response([1.0], P)
        elif api == "_magnitudes":
            band_magnitudes(h9, {"sth": [4.0]}, P)
        else:
            h9.natural_frequencies(P)


BAD_FREQS = {
    "empty": ([], "no frequencies"), "nan": ([1.0, np.nan], "finite"), "inf": ([np.inf], "finite"),
    "negative": ([-1.0, 2.0], ">= 0"), "2-D": (np.ones((2, 3)), "shape"),
    "complex": ([1j], "real numbers"), "strings": (["1 Hz"], "real numbers"), "None": (None, "real numbers"),
}


@pytest.mark.parametrize("case", list(BAD_FREQS))
@pytest.mark.parametrize("api", ["frequency_response", "_magnitudes"])
def test_bad_frequency_arrays_are_refused(h9, api, case):
    f, words = BAD_FREQS[case]
    with pytest.raises(ModelError, match=words):
        if api == "frequency_response":
            h9.frequency_response(f)
        else:
            band_magnitudes(h9, {"sth": f})


def test_a_singular_mass_matrix_is_refused_by_the_api():
    """A model whose inertia terms are all written on one combination: M has rank one."""
    model = load_model("harsha9")
    P = _row(model)
    mats = model._assemble(P)
    singular = mats.M.copy()
    singular[0] = np.outer(singular[0][0], singular[0][0])  # rank one
    from dataclasses import replace
    with pytest.raises(ModelError, match="mass matrix of design 0 is singular"):
        model.check_matrices(replace(mats, M=singular))


def test_matrices_that_overflow_are_refused():
    model = load_model("harsha9")
    mats = model._assemble(_row(model))
    from dataclasses import replace
    K = mats.K.copy()
    K[0, 0, 0] = np.inf
    with pytest.raises(ModelError, match="K matrix of design 0 overflows"):
        model.check_matrices(replace(mats, K=K))


def test_the_optimiser_path_penalises_instead_of_raising():
    """The magnitude path (what the GA calls) checks shapes but not physics: a design the
    public API refuses is evaluated there (a non-finite value is penalised by the GA)."""
    model = load_model("harsha9")
    P = np.vstack([_row(model), _row(model, m4=0.0)])
    with pytest.raises(ModelError, match="m4 of design 1"):
        model.assemble(P)
    mags = band_magnitudes(model, {"sth": np.linspace(4, 8, 9)}, P)["sth"]
    assert mags.shape == (2, 9)
    assert np.isfinite(mags[0]).all()


def test_a_sparse_grid_over_a_huge_range_is_solved_not_looped():
    """Ten points up to 1e12 Hz: the fast path's sub-bands (at most 4 Hz wide) would number
    about 2.5e11, most of them empty, and the planning loop never ended. Its points are now
    solved one by one, and equal the direct solve. Run in a child with a timeout, so that the
    old code fails instead of hanging the suite."""
    import subprocess
    import sys

    code = ("import numpy as np; from seatopt import load_model; m = load_model('harsha9');"
            "f = np.array([1.0, 2.0, 5.0, 10.0, 1e3, 1e6, 1e9, 1e10, 1e11, 1e12]);"
            "a = m.frequency_response(f).response; b = m.frequency_response(f, method='direct').response;"
            "np.testing.assert_allclose(np.abs(a), np.abs(b), rtol=1e-9, atol=0); print('ok')")
    try:
        out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    except subprocess.TimeoutExpired:
        pytest.fail("the fast path's planning did not end within 120 s")
    assert out.returncode == 0 and out.stdout.strip() == "ok", out.stderr
