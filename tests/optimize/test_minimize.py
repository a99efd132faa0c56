"""Optimisers as objects behind one ``minimize`` (seatopt.optimize.api, issue 20).

* The optimizer config is discriminated on ``algorithm``: ``ga`` (the default) or ``nsga2``,
  each with only the fields it uses; a file that switches algorithm keeps only the base's
  fields the new one has; the old flat names each give one line saying where they went.
* The polishers are one registry with one signature, the schema's list of names.
* ``minimize`` drives any algorithm (or a config), reports every generation and each seed
  as it finishes, and dispatches on ``algorithm``; the decomposition is a wrapper algorithm.
"""

from __future__ import annotations

import numpy as np
import pytest
from helpers import ga_config
from helpers.optimize import INTEGER, LOWER, OPTIMUM, UPPER, log_quadratic

from seatopt.config.base import validate
from seatopt.config.experiment import Experiment
from seatopt.config.optimizer import GA, NSGA2, upgrade_optimizer
from seatopt.config.registry import POLISHERS
from seatopt.design.experiment import load_experiment
from seatopt.design.problem import Problem
from seatopt.errors import ConfigError
from seatopt.optimize.api import Callbacks, SearchSpace, make_algorithm, minimize
from seatopt.optimize.common import Encoding
from seatopt.optimize.decomposed import Decomposed
from seatopt.optimize.ga import GeneticAlgorithm
from seatopt.optimize.nsga2 import NSGA2Algorithm, ParetoResult
from seatopt.optimize.polish import Polished

SPACE = SearchSpace(log_quadratic, LOWER, UPPER, INTEGER)
EXPERIMENT = {"name": "x", "model": {"name": "harsha9"},
              "objective": {"terms": {"rms_sth": {"output": "sth", "band": [4, 8]}}},
              "variables": {"k1v": {"lower": 1000, "upper": 9000}}}


def optimizer(opt: dict):
    return validate(Experiment, {**EXPERIMENT, "optimizer": opt}, file="exp.yaml").optimizer


# --------------------------------------------------------------------------- the config

def test_the_optimizer_config_is_discriminated_on_algorithm():
    assert type(optimizer({})) is GA and type(optimizer({"algorithm": "ga"})) is GA
    nsga2 = optimizer({"algorithm": "nsga2", "population": 30})
    assert type(nsga2) is NSGA2 and nsga2.population == 30
    # each algorithm's config holds (and hashes) only the fields it uses
    assert set(nsga2.model_dump()) == {"algorithm", "population", "max_generations", "crossover_fraction",
                                       "encoding", "eta_crossover", "eta_mutation", "seeds"}
    ga = optimizer({}).model_dump()
    assert {"polish", "decompose", "islands", "niching", "stall_generations", "engine"} <= set(ga)
    assert "elite_count" not in ga
    assert ga["polish"] == {"method": "compass", "budget": 0, "share": 0.7}
    assert ga["decompose"] == {"enabled": False, "handoff_patience": 0}
    assert ga["islands"] == {"count": 1, "migration_fraction": 0.2, "migration_interval": 20}
    assert ga["niching"] == {"radius": 0, "capacity": 1, "polish": 1, "probe": 0}



@pytest.mark.parametrize("override, inert", [
    ({"optimizer.polish.share": 0.5}, True),  # the base's orthogonal polish has no share
    ({"optimizer.islands.migration_fraction": 0.5}, True),  # one island: nothing migrates
    ({"optimizer.islands.migration_interval": 7}, True),
    ({"optimizer.polish.method": "cma", "optimizer.polish.share": 0.5}, False),
    ({"optimizer.islands.count": 2, "optimizer.islands.migration_fraction": 0.5}, False),
    ({"optimizer.decompose.handoff_patience": 900}, False),  # the base decomposes: it acts
])
def test_a_field_that_does_nothing_does_not_change_the_run_id(override, inert):
    """Issue 20: a config field that cannot change a number is not hashed, so it gives
    no other run id; the same field where it acts does."""
    base = load_experiment("harsha9_rms_w0.5")
    changed = load_experiment("harsha9_rms_w0.5", overrides=override)
    assert base.config.optimizer != changed.config.optimizer  # the field was set
    reference = base
    if not inert:  # compare with the same acting setting but the field at its old value
        keys = [k for k in override if not k.endswith(("share", "migration_fraction", "handoff_patience"))]
        reference = load_experiment("harsha9_rms_w0.5", overrides={k: override[k] for k in keys})
    # what the run id hashes of the optimizer (the run's name also carries the override)
    assert (changed.identity()["optimizer"] == reference.identity()["optimizer"]) is inert
    off = load_experiment("harsha9_rms_w0.5", overrides={"optimizer.decompose.enabled": False})
    off2 = load_experiment("harsha9_rms_w0.5", overrides={"optimizer.decompose.enabled": False,
                                                          "optimizer.decompose.handoff_patience": 900})
    assert off.identity()["optimizer"] == off2.identity()["optimizer"]  # decompose off: patience inert

def test_a_file_that_switches_algorithm_keeps_only_the_base_fields_the_new_one_has():
    exp = load_experiment("harsha9_pareto_rms")  # extends the GA base, sets algorithm: nsga2
    o = exp.config.optimizer
    base = load_experiment("harsha9_rms_w0.5").config.optimizer
    assert type(o) is NSGA2 and type(base) is GA
    assert (o.population, o.max_generations, o.eta_crossover, o.eta_mutation) == (200, 300, 15, 20)
    assert (o.crossover_fraction, o.encoding) == (base.crossover_fraction, base.encoding)  # inherited


@pytest.mark.parametrize("old, value, new", [
    ("polish", 5000, "polish.budget"), ("polish_method", "cma", "polish.method"),
    ("cma_share", 0.5, "polish.share"), ("decompose", True, "decompose.enabled"),
    ("handoff_patience", 500, "decompose.handoff_patience"), ("islands", 2, "islands.count"),
    ("migration_fraction", 0.2, "islands.migration_fraction"),
    ("migration_interval", 20, "islands.migration_interval"), ("niche_radius", 0.2, "niching.radius"),
    ("niche_capacity", 2, "niching.capacity"), ("niche_polish", 2, "niching.polish"),
    ("niche_probe", 0.1, "niching.probe")])
def test_each_old_flat_name_says_where_it_moved(old, value, new):
    with pytest.raises(ConfigError) as err:
        optimizer({old: value})
    assert err.value.field == f"optimizer.{old}"
    assert f"moved to optimizer.{new}" in str(err.value) and str(err.value).startswith("exp.yaml")


def test_a_removed_field_and_another_algorithms_field_are_refused():
    with pytest.raises(ConfigError, match="removed: it had no effect") as err:
        optimizer({"elite_count": 3})
    assert err.value.field == "optimizer.elite_count"
    for key, value in (("polish", {"budget": 10}), ("stall_generations", 5), ("islands", {"count": 2})):
        with pytest.raises(ConfigError, match="applies to algorithm ga only, not nsga2") as err:
            optimizer({"algorithm": "nsga2", key: value})
        assert err.value.field == f"optimizer.{key}"
    with pytest.raises(ConfigError, match="unknown algorithm 'pso'; known: ga, nsga2"):
        optimizer({"algorithm": "pso"})


# --------------------------------------------------------------------------- the polishers

def test_the_polishers_are_one_registry_of_one_signature_with_the_schemas_names():
    assert set(POLISHERS) == {"compass", "orthogonal", "cma"}
    enc = Encoding(LOWER, UPPER, INTEGER, True)
    x0 = np.array([50.0, 100.0, 500.0, 100.0, 20.0])
    f0 = float(log_quadratic(x0[None])[0])
    for name, p in POLISHERS.items():
        calls = []

        def counted(X, calls=calls):
            calls.append(len(X))
            return log_quadratic(X)

        ticks = []
        search = p.bind(GA(polish={"method": name}).polish)
        r = search(counted, enc, x0, f0, 600, np.random.default_rng(1), 0.0,
                   on_iteration=lambda t=ticks: t.append(1), patience=0)
        assert isinstance(r, Polished) and r.n_eval == sum(calls) <= 600, name
        assert r.f < f0 and r.f == log_quadratic(r.x[None])[0] and r.cv == 0 and r.n_penalised == 0, name
        assert len(ticks) >= len(calls) - 1 > 0, name  # progress during the polish (cma: one check)
    # only cma takes the block's share
    assert POLISHERS["cma"].bind(GA(polish={"method": "cma", "share": 0.5}).polish).keywords == {"share": 0.5}
    assert POLISHERS["orthogonal"].bind(GA().polish).keywords == {}


# --------------------------------------------------------------------------- minimize

def test_minimize_dispatches_on_the_algorithm():
    assert type(make_algorithm(GA())) is GeneticAlgorithm
    assert type(make_algorithm(GA(decompose={"enabled": True}))) is Decomposed
    assert type(make_algorithm(NSGA2(algorithm="nsga2"))) is NSGA2Algorithm


def test_minimize_reports_every_generation_and_each_seed_as_it_stops():
    o = ga_config(population=12, max_generations=40, stall_generations=6, seeds=[0, 1, 2, 3])
    events = []
    res = minimize(SPACE, o, None, Callbacks(on_generation=lambda running, gen: events.append((running, gen)),
                                            on_seed_done=lambda r: events.append(r)))
    assert [r.seed for r in res] == [0, 1, 2, 3]
    assert len({r.n_gen for r in res}) > 1  # seeds stop at different generations
    done = [e for e in events if not isinstance(e, tuple)]
    assert sorted(r.seed for r in done) == [0, 1, 2, 3] and all(any(d is r for r in res) for d in done)
    gens = [e for e in events if isinstance(e, tuple)]
    # after generation g: the seeds that run on; a seed is reported done in the generation it stops
    assert gens == [(sum(r.n_gen > g for r in res), g) for g in range(1, max(r.n_gen for r in res) + 1)]
    for r in done:
        i = events.index(r)
        assert events[i + 1 :].count((sum(q.n_gen > r.n_gen for q in res), r.n_gen)) == 1
        assert all(e[1] < r.n_gen for e in events[:i] if isinstance(e, tuple))


def test_minimize_takes_a_config_or_an_algorithm_and_gives_the_same_numbers():
    o = ga_config(population=12, max_generations=15, polish={"budget": 60, "method": "orthogonal"},
                  seeds=[4, 5])
    a = minimize(SPACE, o)
    b = minimize(SPACE, make_algorithm(o))
    c = minimize(SPACE, GeneticAlgorithm(o), [4, 5])
    for x, y, z in zip(a, b, c, strict=True):
        assert x.x.tobytes() == y.x.tobytes() == z.x.tobytes() and x.f == y.f == z.f
        assert x.history == y.history == z.history or np.array_equal(np.array(x.history), np.array(z.history),
                                                                     equal_nan=True)
    (best,) = minimize(SPACE, GA(population=40, max_generations=200, stall_generations=40, seeds=[0]))
    np.testing.assert_array_equal(best.x, OPTIMUM)


def test_the_algorithm_hooks_step_one_generation_at_a_time():
    algo = GeneticAlgorithm(ga_config(population=10, max_generations=5, seeds=[0, 1])).setup(SPACE)
    steps = 0
    while algo.has_next():
        algo.next()
        steps += 1
    assert steps == 5 and [r.n_gen for r in algo.result()] == [5, 5]


def test_nsga2_through_minimize_gives_one_front_per_seed_and_reports_each():
    exp = load_experiment("harsha9_pareto_rms", overrides={"optimizer.population": 12,
                                                           "optimizer.max_generations": 3,
                                                           "objective.grid.df": 0.02})
    p = Problem(exp)
    done = []
    fronts = minimize(p, exp.config.optimizer, [3, 1], Callbacks(on_seed_done=done.append))
    assert [f.seed for f in fronts] == [3, 1] and done == fronts
    for f in fronts:
        # three generations of 12 (pymoo's n_gen counts one more once it has stopped)
        assert isinstance(f, ParetoResult) and f.n_eval == 3 * 12 and len(f.X) >= 1
        np.testing.assert_array_equal(f.F, p.evaluate(f.X)[0])  # the front's values are the designs'
    again = minimize(p, make_algorithm(exp.config.optimizer), [1])[0]
    assert again.X.tobytes() == fronts[1].X.tobytes()


# --------------------------------------------------------------------------- the decomposition wrapper

def test_the_decomposition_wrapper_runs_one_ga_per_group_and_all_seeds_finish_together():
    exp = load_experiment("harsha9_rms_w0.5", overrides={"objective.grid.df": 0.02})
    p = Problem(exp)
    o = ga_config(population=10, max_generations=8, polish={"budget": 40, "method": "orthogonal"},
                  decompose={"enabled": True}, seeds=[0, 1])
    events = []
    algo = make_algorithm(o).setup(p, None, Callbacks(lambda running, gen: events.append((running, gen)),
                                                      lambda r: events.append(r.seed)))
    steps = 0
    while algo.has_next():
        algo.next()
        steps += 1
    res = algo.result()
    assert steps == 2  # the horizontal and the vertical group
    assert events[-2:] == [0, 1] and all(e[0] == 2 for e in events[:-2])  # done together, at the end
    gens = [e[1] for e in events[:-2]]
    assert gens == sorted(gens) and gens[-1] <= o.max_generations
    assert all("+" in r.stop and r.n_eval <= 10 * 8 + 40 for r in res)
    # a problem the wrapper cannot split (decompose off for it): the joint GA, same numbers
    joint = ga_config(o, decompose={"enabled": False})
    for a, b in zip(minimize(p, Decomposed(joint)), minimize(p, GeneticAlgorithm(joint)), strict=True):
        assert a.x.tobytes() == b.x.tobytes() and a.f == b.f and a.n_eval == b.n_eval


def test_the_runner_refuses_nsga2_and_the_pareto_study_the_ga(tmp_path):
    from seatopt.run.runner import Job, run_jobs
    from seatopt.studies.pareto import pareto

    with pytest.raises(ConfigError, match="seatopt pareto") as err:
        run_jobs([Job("harsha9_pareto_rms", {"output": str(tmp_path)})], progress=None)
    assert err.value.field == "optimizer.algorithm"
    vector_ga = load_experiment("harsha9_pareto_rms", overrides={"optimizer.algorithm": "ga",
                                                                 "output": str(tmp_path)})
    with pytest.raises(ConfigError, match="NSGA-II") as err:
        pareto([vector_ga], progress=None)
    assert err.value.field == "optimizer.algorithm"


def test_a_run_stored_with_the_old_flat_optimizer_block_is_upgraded_when_read_back():
    stored = {"algorithm": "ga", "engine": "vectorized", "population": 100, "max_generations": 100,
              "stall_generations": 50, "function_tolerance": 1e-6, "crossover_fraction": 0.8,
              "elite_count": 3,
              "migration_fraction": 0.2, "migration_interval": 20, "islands": 1, "polish": 5000,
              "polish_method": "cma", "cma_share": 0.7, "decompose": True, "handoff_patience": 500,
              "niche_radius": 0.0, "niche_capacity": 1, "niche_polish": 1, "niche_probe": 0.0,
              "restart_on_stall": False, "encoding": "log", "eta_crossover": 3.0, "eta_mutation": 3.0,
              "seeds": [0, 1, 2, 3, 4]}
    shipped = load_experiment("headrest10_rms_w0.5").config.optimizer
    assert GA.model_validate(upgrade_optimizer(stored)) == shipped
    assert upgrade_optimizer(GA().model_dump()) == GA().model_dump()  # the current form: unchanged
    nsga2 = upgrade_optimizer({**stored, "algorithm": "nsga2", "eta_crossover": 15.0, "eta_mutation": 20.0})
    assert NSGA2.model_validate(nsga2).model_dump() == {
        "algorithm": "nsga2", "population": 100, "max_generations": 100, "crossover_fraction": 0.8,
        "encoding": "log", "eta_crossover": 15.0, "eta_mutation": 20.0, "seeds": [0, 1, 2, 3, 4]}
