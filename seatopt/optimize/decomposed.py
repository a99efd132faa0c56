"""Decomposition as a wrapper algorithm (:class:`Decomposed`): one lockstep GA per group.

With ``optimizer.decompose.enabled`` and a separable problem
(:func:`seatopt.design.separable.decompose`), the groups are optimised in turn, the other
variables at their fixed values (:func:`~seatopt.design.separable.fixed_design`), then
every seed's combined design is evaluated ONCE by the full problem: that is the result.
Budget: the joint run's ``population * max_generations + polish.budget`` evaluations per
seed, one of them the final check, the rest split between the groups in proportion to their
number of variables (:func:`budget_split`); every sub-problem evaluation counts as one.

With ``decompose.handoff_patience`` (> 0) the split adapts per seed, from that seed's own
history alone: a group's polish (orthogonal or cma) that has not improved for that many
evaluations stops (the group has converged), and what its seed has left is shared by the
groups after it in proportion to their number of variables (:func:`handoff_budget`; the
extra becomes whole generations of their GA); the last group spends all that is left. For
the paper's headrest10 Eq. 8 cell the horizontal group (first) converges within about 4000
evaluations and the vertical one, which needs GA generations most, gets the rest.
"""

from __future__ import annotations

import time
from typing import Any

import numpy as np

from seatopt.config.optimizer import GA
from seatopt.design.problem import Problem
from seatopt.design.separable import Decomposition, GroupObjective, decompose, fixed_design
from seatopt.optimize.common import PENALTY, Callbacks, SearchSpace, SeedResult, split
from seatopt.optimize.ga import GeneticAlgorithm


def budget_split(opt: GA, sizes: list[int]) -> list[tuple[int, int]]:
    """Split the joint budget into ``(max_generations, polish)`` per group.

    Together, with the final check, the groups spend at most the joint run's
    ``population * max_generations + polish.budget`` evaluations per seed.

    Each group gets ``floor((budget - 1) * size / sum(sizes))`` evaluations: its share of
    the polish budget (rounded down), whole generations of ``population`` from the rest,
    and, when the polish budget is > 0, what those generations leave added to its polish.
    (With ``handoff_patience``, :func:`handoff_budget` gives the groups after the first
    their budgets from what each seed has left.)

    Raises
    ------
    ValueError
        When a group's share is less than one generation (the caller runs the joint GA).
    """
    polish = opt.polish.budget
    total = opt.population * opt.max_generations + polish - 1
    out = []
    for size in sizes:
        share = size / sum(sizes)
        b = int(total * share)
        gens = (b - int(polish * share)) // opt.population
        if gens < 1:
            raise ValueError(f"a group's share of the budget ({b} evaluations) is less than one "
                             f"generation of {opt.population}")
        out.append((gens, b - gens * opt.population if polish else 0))
    return out


def handoff_budget(opt: GA, sizes: list[int], k: int, left: int) -> tuple[int, int]:
    """Give group ``k`` its ``(max_generations, polish)`` from what a seed has ``left``.

    ``left`` is the seed's evaluations still unspent (of the joint budget less the final
    check) when groups ``0..k-1`` are done, with ``decompose.handoff_patience``.

    The group gets ``floor(left * size_k / sum(sizes[k:]))`` evaluations (all of ``left``
    when it is the last): what the groups before it left unspent is shared by it and the
    groups after it in proportion to their number of variables. Its polish keeps the
    share of the polish budget :func:`budget_split` gives it; the extra goes to whole
    generations, and what they leave to the polish. When no group stops early, group 0 gets
    exactly its :func:`budget_split` budget and the others at least theirs.
    """
    polish = opt.polish.budget
    b = left if k == len(sizes) - 1 else int(left * sizes[k] / sum(sizes[k:]))
    gens = max(1, (b - int(polish * sizes[k] / sum(sizes))) // opt.population)
    return gens, max(0, b - gens * opt.population) if polish else 0


def plan(problem: Problem, opt: GA) -> tuple[Decomposition, list[tuple[int, int]]] | None:
    """Plan the groups and their ``(max_generations, polish)`` of ``problem`` under ``opt``.

    None when :class:`Decomposed` runs the joint GA: ``decompose`` off, a vector objective,
    nothing to separate, or a budget share below one generation.
    """
    if not opt.decompose.enabled or not isinstance(problem, Problem) or problem.vector:
        return None
    parts = decompose(problem)
    if not parts.separable:
        return None
    try:
        return parts, budget_split(opt, [g.variables.size for g in parts.groups])
    except ValueError:
        return None


def describe(problem: Problem, opt: Any) -> dict | None:
    """Describe what :class:`Decomposed` does with ``problem`` beyond the joint GA, for a run's record.

    Per group its variables, terms, constraints, generations and polish (with hand-off,
    the shares before any hand-off, see :func:`handoff_budget`); the idle variables and
    the values they are held at. None for a joint run (and for an optimizer that does not
    split).
    """
    planned = plan(problem, opt) if isinstance(opt, GA) else None
    if planned is None:
        return None
    parts, shares = planned
    names = problem.exp.names
    fixed = fixed_design(problem)
    return {
        "groups": [{"variables": [names[i] for i in g.variables], "terms": list(g.terms),
                    "constraints": list(g.constraints), "max_generations": gens, "polish": pol}
                   for g, (gens, pol) in zip(parts.groups, shares, strict=True)],
        "idle": {names[i]: float(fixed[i]) for i in parts.idle},
        "idle_rule": "no active term or constraint depends on these: held at the nominal "
                     "value, rounded to an integer and clipped to the bounds",
        "constant": list(parts.constant),
        "handoff_patience": opt.decompose.handoff_patience if len(parts.groups) > 1 else 0,
    }


class Decomposed:
    """The GA per separable group, wrapped as one algorithm.

    It runs the joint GA when :func:`plan` finds nothing to split.

    Each :meth:`next` runs one group's whole GA for every seed. The generation count
    reported runs on through the groups (at most ``max_generations``); every seed counts as
    running until the final check, then all are done (a killed decomposed run has no
    finished seed to resume from). A seed's result (depending on its seed alone): ``x`` the
    combined design, ``f`` and ``cv`` its full-problem value and violation, ``n_eval`` every
    sub-problem evaluation plus the check, ``n_gen`` and ``restarts`` summed over the groups,
    ``stop`` the groups' reasons joined by ``+``, ``history`` each group's generations in
    turn (best and mean of the group's own objective) and a last row with the full value.
    """

    def __init__(self, config: GA) -> None:
        self.config = config

    def setup(self, problem: Problem, seeds: list[int] | None = None,
              callbacks: Callbacks | None = None) -> Decomposed:
        """Start on the design ``problem`` for ``seeds`` (default: the config's)."""
        opt = self.config
        self.problem, self.callbacks = problem, callbacks or Callbacks()
        self.seeds = list(opt.seeds if seeds is None else seeds)
        self.planned = plan(problem, opt)
        self.results: list[SeedResult] | None = None
        self.done: list[list[SeedResult]] = []  # per group, per seed
        self.joint: GeneticAlgorithm | None = None
        if self.planned is None:
            self.joint = GeneticAlgorithm(opt).setup(problem, self.seeds, self.callbacks)
            return self
        self.t0, self.fixed = time.perf_counter(), fixed_design(problem)
        self.X = np.tile(self.fixed, (len(self.seeds), 1))
        return self

    def has_next(self) -> bool:
        """Whether a group (or the joint GA) is still to run."""
        return self.joint.has_next() if self.joint else self.results is None

    def next(self) -> None:
        """Run the joint GA's next generation, or the next group's GA (after the last, the check)."""
        if self.joint:
            return self.joint.next()
        assert self.planned is not None  # set up without a joint GA: there is a plan
        opt, (parts, shares), k = self.config, self.planned, len(self.done)
        sizes = [g.variables.size for g in parts.groups]
        handoff = opt.decompose.handoff_patience > 0 and len(sizes) > 1
        total = opt.population * opt.max_generations + opt.polish.budget - 1
        left = [total - sum(g[i].n_eval for g in self.done) for i in range(len(self.seeds))]
        budgets = [handoff_budget(opt, sizes, k, b) for b in left] if handoff else [shares[k]] * len(left)
        offset = sum(max(r.n_gen for r in g) for g in self.done)

        def progress(running: int, gen: int) -> None:  # no seed is done before the last group
            self.callbacks.generation(len(self.seeds), min(offset + gen, opt.max_generations))

        v, exp = parts.groups[k].variables, self.problem.exp
        space = SearchSpace(GroupObjective(self.problem, parts.groups[k], self.fixed), exp.lower[v],
                            exp.upper[v], exp.integer[v])
        patience = opt.decompose.handoff_patience if handoff and k < len(sizes) - 1 else 0
        ga = GeneticAlgorithm(opt, budgets, patience).setup(space, self.seeds, Callbacks(progress))
        while ga.has_next():
            ga.next()
        self.done.append(ga.result())
        for i, r in enumerate(self.done[-1]):
            self.X[i, v] = r.x
        if len(self.done) == len(sizes):
            self._finish()

    def _finish(self) -> None:
        """Evaluate the combined designs by the full problem: every seed's result."""
        f, cv = split(self.problem(self.X), len(self.X))
        results: list[SeedResult] = []
        self.results = results
        for i, s in enumerate(self.seeds):
            rs = [g[i] for g in self.done]
            hist, g0 = [], 0
            for r in rs:
                hist += [(g0 + g, b, m) for g, b, m in r.history]
                g0 += r.history[-1][0] if r.history else 0
            hist.append((g0 + 1, float(f[i]), float("nan")))
            result = SeedResult(
                s, self.X[i].copy(), float(f[i]), sum(r.n_gen for r in rs), sum(r.n_eval for r in rs) + 1,
                "+".join(r.stop for r in rs), hist, time.perf_counter() - self.t0,
                sum(r.n_penalised for r in rs) + int(f[i] == PENALTY), sum(r.restarts for r in rs),
                float(cv[i]))
            results.append(result)
            self.callbacks.seed_done(result)

    def result(self) -> list[SeedResult]:
        """Return per seed its result, in seed order (once :meth:`has_next` is false)."""
        if self.joint:
            return self.joint.result()
        if self.results is None:
            raise RuntimeError("result() before the final check")
        return self.results
