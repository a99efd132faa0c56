"""One entry point for every optimiser, :func:`minimize`, in the manner of pymoo's.

An algorithm has pymoo-like hooks: ``setup(problem, seeds, callbacks)``, then ``next()``
while ``has_next()``, then ``result()``. :func:`make_algorithm` makes one from an optimizer
config (:data:`seatopt.config.optimizer.Optimizer`, discriminated on ``algorithm``) through
:data:`ALGORITHMS`: ``ga`` is :class:`~seatopt.optimize.ga.GeneticAlgorithm` (wrapped by
:class:`~seatopt.optimize.decomposed.Decomposed` with ``decompose.enabled``), ``nsga2`` is
:class:`~seatopt.optimize.nsga2.NSGA2Algorithm`.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from seatopt.config.optimizer import GA, NSGA2
from seatopt.optimize.common import Callbacks, SearchSpace, SeedResult
from seatopt.optimize.decomposed import Decomposed
from seatopt.optimize.ga import GeneticAlgorithm
from seatopt.optimize.nsga2 import NSGA2Algorithm, ParetoResult

__all__ = ["ALGORITHMS", "Callbacks", "ParetoResult", "SearchSpace", "SeedResult", "make_algorithm",
           "minimize"]

# algorithm name (the config's discriminator) -> its algorithm, made from its config
ALGORITHMS: dict[str, Callable[[Any], Any]] = {
    "ga": lambda c: Decomposed(c) if c.decompose.enabled else GeneticAlgorithm(c),
    "nsga2": NSGA2Algorithm}


def make_algorithm(config: GA | NSGA2) -> Any:
    """Make the algorithm an optimizer config names (its ``algorithm``), set up from it.

    Parameters
    ----------
    config : GA or NSGA2
        The resolved optimizer config.

    Returns
    -------
    GeneticAlgorithm, Decomposed or NSGA2Algorithm
        An algorithm with the hooks ``setup``, ``has_next``, ``next`` and ``result``.
    """
    return ALGORITHMS[config.algorithm](config)


def minimize(problem: Any, algorithm: Any, seeds: list[int] | None = None,
             callbacks: Callbacks | None = None) -> list:
    """Run an algorithm on a problem for every seed.

    Parameters
    ----------
    problem : Problem or SearchSpace
        A design problem (:class:`seatopt.design.problem.Problem`: scalar for the GA, a
        vector for NSGA-II) or, for the GA, any :class:`~seatopt.optimize.common.SearchSpace`.
    algorithm : algorithm or GA or NSGA2
        An algorithm with the hooks above, or an optimizer config to make one from.
    seeds : list of int, optional
        The seeds to run; default the config's.
    callbacks : Callbacks, optional
        Told of every generation and finished seed.

    Returns
    -------
    list
        Per seed, in seed order: :class:`~seatopt.optimize.common.SeedResult` (GA) or
        :class:`~seatopt.optimize.nsga2.ParetoResult` (NSGA-II). A seed's result depends on
        its seed alone.
    """
    if isinstance(algorithm, GA | NSGA2):
        algorithm = make_algorithm(algorithm)
    algorithm.setup(problem, seeds, callbacks)
    while algorithm.has_next():
        algorithm.next()
    return algorithm.result()
