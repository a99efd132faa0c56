"""Clearing in the GA's survival and the polish of several niches (``optimizer.niching``).

* :func:`clearing` keeps the best ``capacity`` designs of each niche ahead of every other
  design, so a worse basin's best survives beside a crowded better basin.
* With clearing, the population of a two-basin problem keeps designs from both basins;
  without it, it collapses into one.
* ``niching.radius: 0`` (the default) is the GA as it was before the option, bit for bit
  (numbers recorded from the code before the change).
* The niche polish starts from the GA's best and from the best of other niches (each at
  least ``niching.radius`` from the ones before), splits the polish budget between them,
  keeps the best polished value, and a seed's numbers do not depend on the seeds beside it.
"""

from __future__ import annotations

import hashlib

import numpy as np
import pytest
from helpers import ga_config, run_ga
from helpers.design import SMALL, problem
from helpers.optimize import INTEGER, LOWER, UPPER, log_quadratic
from pydantic import ValidationError

from seatopt.config import registry
from seatopt.config.optimizer import GA
from seatopt.optimize import polish
from seatopt.optimize.api import minimize
from seatopt.optimize.common import Encoding
from seatopt.optimize.ga import _VectorIsland, clearing, niche_leaders

ENC = Encoding(LOWER, UPPER, INTEGER, True)
A = np.array([3.0, 10.0, 20.0, 40.0, 2.0])  # two integer minima far apart in log space
B = np.array([60.0, 300.0, 600.0, 1200.0, 30.0])


def two_basins(X: np.ndarray) -> np.ndarray:
    """Basin A (value 0 at A) and a slightly worse basin B (value 0.05 at B)."""
    la, lb = np.log(X) - np.log(A), np.log(X) - np.log(B)
    return np.minimum((la ** 2).sum(axis=1), (lb ** 2).sum(axis=1) + 0.05)


def scaled_distance(Ua: np.ndarray, Ub: np.ndarray) -> np.ndarray:
    return np.linalg.norm((Ua - Ub) / (ENC.xu - ENC.xl), axis=-1)


def test_clearing_keeps_the_best_of_each_niche_ahead_of_a_crowded_better_niche():
    rng = np.random.default_rng(0)
    ua, ub = ENC.encode(A), ENC.encode(B)
    U = np.concatenate([ua + 1e-3 * rng.standard_normal((10, 5)), ub + 1e-3 * rng.standard_normal((3, 5))])
    F = np.concatenate([np.linspace(0, 0.9, 10), [1.5, 1.0, 2.0]])
    CV = np.zeros(13)
    order, cleared = clearing(U, F, CV, ENC.xl, ENC.xu, 0.2, capacity=2)
    assert sorted(order.tolist()) == list(range(13))
    np.testing.assert_array_equal(order[:4], [0, 1, 11, 10])  # two per niche, best first
    assert cleared.sum() == 9 and not cleared[[0, 1, 10, 11]].any()
    assert np.all(F[order[4:]] == np.sort(F[cleared]))  # the cleared ones after, best first
    # one per niche: the niches' leaders
    np.testing.assert_array_equal(niche_leaders(U, F, CV, ENC.xl, ENC.xu, 0.2, 3), [0, 11])
    # an infeasible design never heads a niche before a feasible one
    cv2 = CV.copy()
    cv2[0] = 1.0
    assert clearing(U, F, cv2, ENC.xl, ENC.xu, 0.2, 1)[0][0] == 1


@pytest.mark.parametrize("radius", [0.0, 0.3])
@pytest.mark.parametrize("seed", [0, 3])  # streams whose GA reaches both basins (not all do)
def test_clearing_keeps_two_basins_in_the_population_and_without_it_one(radius, seed):
    o = GA(population=30, eta_crossover=3, eta_mutation=3, niching={"radius": radius, "capacity": 3})
    isl = _VectorIsland(ENC, o, 30, seed)
    for _ in range(60):
        U = isl.ask()
        isl.tell(two_basins(ENC.decode(U)))
    ua, ub = ENC.encode(A), ENC.encode(B)
    near_a = scaled_distance(isl.U, ua) < 0.15
    near_b = scaled_distance(isl.U, ub) < 0.15
    if radius:
        assert near_a.any() and near_b.any()
        assert np.min(isl.F[near_a]) <= 0.02 and np.min(isl.F[near_b]) <= 0.12
    else:
        assert not (near_a.any() and near_b.any())


def rugged(X):
    return log_quadratic(X) + 0.3 * np.sin(3 * np.log(X)).sum(axis=1)


def test_niching_off_is_the_ga_from_before_the_option_bit_for_bit():
    # Recorded with the code before niche_radius existed (main at 160d41c).
    o = GA(population=20, max_generations=25, stall_generations=50,
           polish={"budget": 200, "method": "orthogonal"}, eta_crossover=3, eta_mutation=3)
    res = run_ga(rugged, LOWER, UPPER, INTEGER, o, [0, 1, 2])
    assert [r.x.tolist() for r in res] == [[6.0, 35.0, 223.0, 358.0, 4.0], [6.0, 35.0, 222.0, 358.0, 4.0],
                                           [6.0, 35.0, 222.0, 358.0, 4.0]]
    assert [r.f.hex() for r in res] == ['-0x1.c7dadcba6e901p-1', '-0x1.c7dbdfae281bep-1',
                                        '-0x1.c7dbdfae281bep-1']
    assert [r.n_eval for r in res] == [700, 700, 700]
    h = np.array([[g, b, m] for r in res for g, b, m in r.history])
    assert hashlib.sha256(h.tobytes()).hexdigest()[:16] == "b297822d91ebe290"
    # ... and niching on changes the run
    on = run_ga(rugged, LOWER, UPPER, INTEGER, ga_config(o, niching={"radius": 0.2}), [0])[0]
    assert on.history != res[0].history


def test_the_niche_polish_starts_from_the_best_of_distinct_niches_and_keeps_the_best_polished(monkeypatch):
    calls = []
    real = polish.orthogonal_search

    def spy(objective, enc, x0, f0, budget, rng, cv0=0.0, **kw):
        out = real(objective, enc, x0, f0, budget, rng, cv0, **kw)
        calls.append((np.array(x0), f0, budget, out[1], out[2]))
        return out

    # the GA polishes through the registry: the spy replaces the orthogonal polisher there
    monkeypatch.setitem(registry.POLISHERS, "orthogonal", polish.Polisher(spy))
    base = GA(population=30, max_generations=15, stall_generations=50,
              polish={"budget": 300, "method": "orthogonal"}, eta_crossover=3, eta_mutation=3,
              niching={"radius": 0.2, "capacity": 3})
    (one,) = run_ga(two_basins, LOWER, UPPER, INTEGER, base, [2])
    assert len(calls) == 1 and calls[0][2] == 300
    ga_evals = one.n_eval - calls[0][4]
    calls.clear()
    (three,) = run_ga(two_basins, LOWER, UPPER, INTEGER, ga_config(base, niching={"polish": 3}), [2])
    assert 2 <= len(calls) <= 3
    assert sum(c[2] for c in calls) == 300  # the budget is shared, not multiplied
    assert three.n_eval == ga_evals + sum(c[4] for c in calls)  # the same GA, every evaluation counted
    starts = np.array([ENC.encode(c[0]) for c in calls])
    assert calls[0][1] == min(c[1] for c in calls)  # the first start is the GA's best
    for i in range(len(starts)):
        for j in range(i):
            assert scaled_distance(starts[i], starts[j]) >= 0.2
    assert three.f == min(c[3] for c in calls)
    assert three.n_eval <= 30 * 15 + 300
    # with a probe: a probe of 60 each, then the best probed design goes on with the rest
    calls.clear()
    (probed,) = run_ga(two_basins, LOWER, UPPER, INTEGER,
                       ga_config(base, niching={"polish": 3, "probe": 0.2}), [2])
    probes, rest = calls[:-1], calls[-1]
    assert [c[2] for c in probes] == [60] * len(probes) and len(probes) >= 2
    best_probe = min(probes, key=lambda c: c[3])
    assert rest[1] == best_probe[3] and rest[2] == 300 - sum(c[4] for c in probes)
    assert probed.f == rest[3] <= best_probe[3]
    assert probed.n_eval == ga_evals + sum(c[4] for c in calls) <= 30 * 15 + 300


def test_a_seed_with_niching_gives_the_same_numbers_alone_or_beside_others():
    o = GA(population=20, max_generations=20, stall_generations=50,
           polish={"budget": 120, "method": "orthogonal"},
           niching={"radius": 0.2, "capacity": 2, "polish": 3})
    (alone,) = run_ga(two_basins, LOWER, UPPER, INTEGER, o, [3])
    together = run_ga(two_basins, LOWER, UPPER, INTEGER, o, [1, 3, 5])
    beside = together[1]
    np.testing.assert_array_equal(alone.x, beside.x)
    assert (alone.f, alone.n_eval, alone.n_gen) == (beside.f, beside.n_eval, beside.n_gen)
    np.testing.assert_array_equal(np.array(alone.history), np.array(beside.history))
    assert together[0].history != beside.history

    p = problem("headrest10_max_w0.5")
    o = ga_config(ga_config(**SMALL), niching={"radius": 0.2, "capacity": 2, "polish": 2},
                  decompose={"handoff_patience": 12})
    (alone,) = minimize(p, o, [5])
    beside = minimize(p, o, [4, 5, 6])[1]
    np.testing.assert_array_equal(alone.x, beside.x)
    assert (alone.f, alone.n_eval) == (beside.f, beside.n_eval)
    np.testing.assert_array_equal(np.array(alone.history), np.array(beside.history))


def test_niching_options_are_validated():
    with pytest.raises(ValidationError, match="niching needs engine: vectorized"):
        GA(niching={"radius": 0.2}, engine="pymoo")
    with pytest.raises(ValidationError, match="niching.radius"):
        GA(niching={"radius": -1})
    with pytest.raises(ValidationError, match="niching.capacity"):
        GA(niching={"capacity": 0})
    with pytest.raises(ValidationError, match="niching.probe"):
        GA(niching={"probe": 0.6})
    assert GA().niching.radius == 0


def test_migrants_keep_the_population_in_clearing_order():
    """With niching the tournament takes the earlier of two rows, so after a migration the
    population must still be in clearing order (the worst by clearing make room, and the
    migrants take their rank), not in plain fitness order with the migrants last."""
    o = GA(population=30, eta_crossover=3, eta_mutation=3, niching={"radius": 0.2, "capacity": 3})
    isl = _VectorIsland(ENC, o, 30, 4)
    for _ in range(10):
        isl.tell(two_basins(ENC.decode(isl.ask())))
    U = np.stack([ENC.encode(A), ENC.encode(B)])  # the two best designs there are
    isl.replace_worst(U, two_basins(ENC.decode(U)))
    order, _ = clearing(isl.U, isl.F, isl.CV, ENC.xl, ENC.xu, 0.2, 3)
    assert np.array_equal(order, np.arange(30))
    assert tuple(isl.U[0]) == tuple(U[0])  # the best migrant now heads the population
