"""The compiled fast path's structure: one assembly product, structural layouts, and
points over the error bound solved exactly instead of whole designs falling back.

The physics is checked against the direct solve (``numpy.linalg.solve`` of the full
system, paper Eq. 2) and, for the node values, against an elimination in extended
precision (``numpy.longdouble``), both independent of the compiled code.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import band_magnitudes

from seatopt import load_model
from seatopt.config.paths import available
from seatopt.model import kernels, response

TOL = 1e-9


def _random_rows(model, n: int, seed: int) -> np.ndarray:
    rng = np.random.default_rng(seed)
    return model.nominal[None, :] * 10 ** rng.uniform(-1, 1, (n, model.nominal.size))


@pytest.mark.parametrize("name", available("models"))
def test_one_assembly_product_equals_each_matrix_own_terms_bit_for_bit(name):
    model = load_model(name)
    P = _random_rows(model, 37, seed=1)
    mats = model._assemble(P)
    pext = model.extended_rows(P)  # [P, 1/P, 1] (and derived columns for expressions)
    for key, terms in model._terms.items():
        own = terms.evaluate(pext)
        got = np.ascontiguousarray(getattr(mats, key))
        assert got.shape == own.shape, key
        assert np.array_equal(got.view(np.uint64), own.view(np.uint64)), key
    assert not mats.flat[:, -1].any()  # the zero column the structural zeros gather from


@pytest.mark.parametrize("name", ["harsha9", "headrest10"])
def test_one_layout_per_block_size_whatever_is_asked(name):
    """The bordered pattern comes from the model's structure, not from the batch's values,
    so a design's arithmetic cannot depend on which designs share its batch, and every
    request for the blocks of one size uses one compiled kernel."""
    model = load_model(name)
    n_out = len(model.outputs)
    layouts = {}
    for want in [(o,) for o in range(n_out)] + [tuple(range(n_out))]:
        for stack in model._fast_stacks(want):
            key = (stack.layout.n, stack.layout.o)
            layouts.setdefault(key, stack.layout)
            assert layouts[key] is stack.layout
    # a batch of one design with every seat damper at zero (entries exactly zero) still
    # uses the structural layout and gives the direct solve's answer
    names = [k for k in model.param_names if k.startswith("c") and k[-1] in "vh"]
    P = model.params({k: 0.0 for k in names}, check=False)
    f = np.linspace(0.5, 20, 97)
    with np.errstate(all="ignore"):
        fast = model.frequency_response(f, P).response
        ref = model.frequency_response(f, P, method="direct").response
    ok = np.isfinite(ref)
    assert ok.any()
    assert np.max(np.abs(fast[ok] - ref[ok]) / np.abs(ref[ok])) < TOL


def _lightly_damped_in_band(n: int = 400):
    """headrest10 designs with the vertical springs log-uniform in 0.1-10x nominal and the
    vertical dampers at 1% of nominal: resonances inside 4-8 Hz, where the interpolation
    bound exceeds rtol next to the peaks."""
    model = load_model("headrest10")
    rng = np.random.default_rng(5)
    nominal = {k: model.nominal[model.param_index[k]]
               for k in ("k1v", "k2v", "k4v", "k5v", "c1v", "c2v", "c4v", "c5v")}
    over = {k: v * 10 ** rng.uniform(-1, 1, n) for k, v in nominal.items() if k[0] == "k"}
    over.update({k: np.full(n, 0.01 * v) for k, v in nominal.items() if k[0] == "c"})
    return model, model.params(over)


def test_points_over_the_bound_are_solved_exactly_not_the_whole_design():
    model, P = _lightly_damped_in_band()
    f = np.arange(1601) * 0.0025 + 4.0  # the optimiser's band
    counts = response.EvaluatorCounts()
    fast = band_magnitudes(model, {"sth": f}, P, counts=counts)["sth"]
    stats = counts.as_dict()
    ref = np.abs(model.frequency_response(f, P, outputs=["sth"], method="direct").response[:, 0])
    assert np.max(np.abs(fast - ref) / ref) < TOL
    # the case this is about occurs here: some points were over the bound ...
    assert stats["point_fixes"] > 0
    # ... and were few: a handful of points next to each peak, not whole designs
    assert stats["point_fixes"] < 0.05 * stats["interp_points"]
    assert stats["fallback"] < stats["designs"]


def test_the_reported_bound_covers_the_error_of_the_points_solved_twice():
    model, P = _lightly_damped_in_band()
    f = np.arange(1601) * 0.0025 + 4.0
    mats = model._assemble(P)
    (stack,) = model._fast_stacks((model.outputs.index("sth"),))
    vals = model._stack_entries(stack, mats)
    H, bound = response.entries_response(vals, stack.layout, 2 * np.pi * f, 1e-10,
                                         magnitude=True)
    ref = np.abs(model.frequency_response(f, P, outputs=["sth"], method="direct").response)
    err = np.max(np.abs(H - ref) / ref, axis=(1, 2))
    kept = bound[:, 0] <= 1e-10  # designs that stay on the fast path
    assert kept.any()
    # the bound is an estimate of the first order: it must not be exceeded by more than
    # the direct solve's own error (about 1e-13 here)
    assert np.all(err[kept] <= bound[kept, 0] + 1e-12)


def _longdouble_node_values(vals, layout, y, w):
    """``det Z`` and ``-H`` at one node by the same elimination in extended precision."""
    n, o = layout.n, layout.o
    A = np.zeros((n + o, n + 1), np.clongdouble)
    yl, wl = np.longdouble(y), np.longdouble(w)
    k, c, m = (vals[i].astype(np.longdouble) for i in range(3))
    A[layout.rows, layout.cols] = k - yl * m + 1j * wl * c
    D = np.clongdouble(1)
    for p in range(n):
        D *= A[p, p]
        A[p + 1:, p:] -= np.outer(A[p + 1:, p] / A[p, p], A[p, p:])
    return complex(D), A[n:, n].astype(complex)


@pytest.mark.parametrize("name", ["harsha9", "headrest10"])
def test_generated_elimination_matches_extended_precision_within_its_estimate(name):
    """The straight-line elimination the kernel is generated from: det Z and the corner
    at nodes, against numpy.longdouble, within its own running error estimate."""
    model = load_model(name)
    P = _random_rows(model, 4, seed=3)
    mats = model._assemble(P)
    for stack in model._fast_stacks(tuple(range(len(model.outputs)))):
        layout = stack.layout
        vals = model._stack_entries(stack, mats)
        n_e = layout.rows.size
        loads, body = kernels._elimination_code(layout.sched, n_e, "    ")
        corner = [int(c) for c in layout.sched[7]]
        src = ("import numpy as np\n\ndef elim(Kv, Cv, Mv, yt, wt):\n" + "\n".join(loads)
               + "\n" + "\n".join(body) + "\n    return Dr, Di, rD, ("
               + ", ".join(f"(r{c}, i{c})" for c in corner) + ",)\n")
        ns: dict = {}
        exec(compile(src, "elim", "exec"), ns)
        for b in range(vals.shape[1]):
            for w in 2 * np.pi * np.array([0.7, 3.3, 6.1, 17.0]):
                Dr, Di, rd, corners = ns["elim"](vals[0, b], vals[1, b], vals[2, b], w * w, w)
                D, cor = _longdouble_node_values(vals[:, b], layout, w * w, w)
                assert abs(complex(Dr, Di) - D) <= 4 * np.finfo(float).eps * rd * abs(D) + 1e-300
                for (cr, ci), ref in zip(corners, cor, strict=True):
                    assert abs(complex(cr, ci) - ref) <= 1e-10 * abs(ref)


@pytest.mark.parametrize("outputs", [None, ["sth_x", "sth"], ["sth", "sth"], ["sth_x"]])
def test_any_choice_and_order_of_outputs_matches_the_direct_solve(outputs):
    """Outputs reordered, repeated or alone go through the stacks' copy path (or a stack of
    two outputs of one block); an unsorted grid with repeated points and 0 Hz too."""
    model = load_model("headrest10")
    rng = np.random.default_rng(2)
    P = model.nominal[None, :] * np.exp(rng.uniform(np.log(0.3), np.log(3), (7, model.nominal.size)))
    f = np.r_[np.linspace(20, 0.5, 53), 3.3, 3.3, 0.0]
    with np.errstate(all="ignore"):
        fast = model.frequency_response(f, P, outputs=outputs).response
        ref = model.frequency_response(f, P, outputs=outputs, method="direct").response
    names = model.outputs if outputs is None else outputs
    assert fast.shape == (7, len(names), f.size)
    ok = np.isfinite(ref)
    assert np.array_equal(np.isfinite(fast), ok)
    assert np.max(np.abs(fast[ok] - ref[ok]) / np.abs(ref[ok])) < TOL
    for j, name in enumerate(names):  # each column is that output, wherever it is asked
        alone = model.frequency_response(f, P, outputs=[name]).response[:, 0]
        if len(set(names)) == len(names):  # the same kernel: the same bits
            assert np.array_equal(fast[:, j], alone, equal_nan=True)
        else:  # a stack of two outputs of one block is another kernel
            assert np.allclose(fast[:, j], alone, rtol=TOL, atol=0, equal_nan=True)
