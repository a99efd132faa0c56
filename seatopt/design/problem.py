"""The design problem an optimiser sees: objective terms F and constraints G per batch.

:class:`Problem` follows pymoo's convention: ``evaluate(X) -> (F, G)`` with F of shape
(designs, objectives) and G of shape (designs, constraints), ``G <= 0`` feasible. Every
optimiser (the GA's scalar path, NSGA-II) sees the same numbers.

Terms (:mod:`seatopt.design.terms`) are evaluated for a batch of designs, and for each
occupant (:class:`seatopt.config.experiment.Occupants`) in the same call: the parameter rows
are designs x occupants, design-major. Each term is then aggregated over the occupants
(mean or worst case). A frequency term aggregates ``|H|`` of its output on its band; a
static term the output of ``K q = f`` under its load case (relative to the frame). A
term on a biodynamic output (apparent mass, impedance, interface force), or whose
aggregate takes the complex response (``fit`` against a target's phase), is solved
complex by :func:`seatopt.model.biodynamic.evaluate_output` instead of the fast ``|H|``
path.

A time-domain term (:meth:`Resolved.domain`: ``vdv``, ``peak``, and ``a_w``, ``seat``,
``travel`` on a model with end stops or friction or under a record) is computed from one
batched simulation (:func:`seatopt.model.timedomain.simulate`) of every design and
occupant under its input: the terms that share an input and its time settings share one
simulation, each recording its own channels. A design the simulator cannot evaluate
(inadmissible parts, a force iteration that did not converge) gets NaN, which the
optimisers penalise.

A run stores, per design, every term, report entry and constraint (:meth:`Problem.metrics`);
the report entries are evaluated like terms but enter no objective. What the fast
evaluator's tiers solved is counted in :attr:`Problem.counts`.
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from seatopt.config.registry import AGGREGATES
from seatopt.config.terms import Term
from seatopt.design.experiment import Resolved
from seatopt.model.biodynamic import evaluate_output
from seatopt.model.response import EvaluatorCounts
from seatopt.model.timedomain import simulate


class Problem:
    """Vectorised objective and constraints for one resolved experiment.

    Parameters
    ----------
    exp : Resolved
        The experiment: model, variables, terms, constraints, occupants, grid.

    Attributes
    ----------
    term_names, constraint_names : list of str
        Objective terms and constraints, in evaluation order.
    counts : EvaluatorCounts
        What the fast evaluator's tiers solved for this problem so far.
    objective_names : list of str
        The columns of F: ``["objective"]`` (``combine: sum``) or the term names
        (``combine: vector``).
    n_var, n_obj, n_constr : int
    """

    def __init__(self, exp: Resolved) -> None:
        self.exp = exp
        self.model = exp.model
        self.cfg = exp.config.objective
        self.base = exp.base
        self.var_index = np.array([exp.model.param_index[n] for n in exp.names])
        self.terms: dict[str, Term] = dict(exp.terms)
        self.report: dict[str, Term] = dict(exp.report)
        self.constraints: dict[str, Term] = dict(exp.constraints)
        self.term_names = list(self.terms)
        self.constraint_names = list(self.constraints)
        self.counts = EvaluatorCounts()
        self._histories: dict[tuple, Any] = {}  # input histories by simulation key
        self.domains = {n: exp.domain(n) for n in {**self.terms, **self.report, **self.constraints}}
        # names that evaluate the same values (output, frequencies, modulus or complex),
        # solved once per call
        self._same = {n: (t.output, exp.term_freq[n].tobytes(), self._complex(t)) for n, t in
                      {**self.terms, **self.report, **self.constraints}.items() if n in exp.term_freq}
        self.vector = self.cfg.combine == "vector"
        self.objective_names = self.term_names if self.vector else ["objective"]
        self.n_var = len(exp.names)
        self.n_obj = len(self.objective_names)
        self.n_constr = len(self.constraint_names)
        self.occupant_rows = np.array(list(exp.occupants.values())) if exp.occupants else None
        default = exp.config.occupants.aggregate if exp.config.occupants else "mean"
        self.over_occupants = {n: t.occupants or default for n, t in {**self.terms, **self.report}.items()}
        self.over_occupants.update({n: t.occupants or "worst" for n, t in self.constraints.items()})

    def _complex(self, t: Term) -> bool:
        """Whether a frequency term is solved complex, else ``|H|`` by the fast path.

        It is (by :func:`seatopt.model.biodynamic.evaluate_output`) when its aggregate takes
        the complex response, or its output is of a biodynamic kind.
        """
        return (AGGREGATES[t.aggregate].values == "complex"
                or self.model.output_kinds[t.output] != "response")

    # ----------------------------------------------------------------- parameters
    def params(self, X: np.ndarray) -> np.ndarray:
        """Full parameter rows for design variables ``X`` (B, n_var), nominal occupant."""
        P = np.tile(self.base, (X.shape[0], 1))
        P[:, self.var_index] = X
        return P

    def occupant_params(self, X: np.ndarray) -> np.ndarray:
        """Return parameter rows for every design and occupant, (B * O, P), design-major.

        The nominal occupant alone, (B, P), when the experiment lists none.
        """
        X = np.asarray(X, float)
        if self.occupant_rows is None:
            return self.params(X)
        P = np.repeat(self.occupant_rows[None], X.shape[0], axis=0)  # (B, O, P)
        P[:, :, self.var_index] = X[:, None, :]
        return P.reshape(X.shape[0] * self.occupant_rows.shape[0], -1)

    # ----------------------------------------------------------------- terms
    def per_occupant(self, X: np.ndarray, names: list[str] | None = None) -> dict[str, np.ndarray]:
        """Return each term's (report entry's, constraint's) value before aggregating over occupants.

        Returns
        -------
        dict
            ``{name: (B, O)}`` (O = 1 without occupants).
        """
        X = np.asarray(X, float)
        B = X.shape[0]
        allterms = {**self.terms, **self.report, **self.constraints}
        names = list(allterms) if names is None else list(names)
        P = self.occupant_params(X)
        out: dict[str, np.ndarray] = {}
        freq_names = [n for n in names if self.domains[n] == "frequency"]
        if freq_names:
            # |H| once per output and frequencies (a report entry shares its term's band)
            first: dict[tuple, str] = {}
            for n in freq_names:
                first.setdefault(self._same[n], n)
            fast = [k for k in first if not k[2]]
            pairs = [(allterms[first[k]].output, self.exp.term_freq[first[k]]) for k in fast]
            solved = dict(zip(fast, self.model._magnitudes(pairs, P, counts=self.counts), strict=True))
            for k in first:
                if k[2]:  # the optimiser's path: a non-physical design gives NaN, no exception
                    n = first[k]
                    with np.errstate(invalid="ignore", divide="ignore", over="ignore"):
                        solved[k] = evaluate_output(self.model, allterms[n].output,
                                                    self.exp.term_freq[n], P, check=False).values
            for n in freq_names:
                t = allterms[n]
                v = solved[self._same[n]]
                agg = AGGREGATES[t.aggregate]
                if agg.values == "modulus" and np.iscomplexobj(v):
                    v = np.abs(v)
                out[n] = agg.evaluate(v, self.exp.term_freq[n], t.options)
        time_names = [n for n in names if self.domains[n] == "time"]
        if time_names:
            out.update(self.simulated_terms(P, {n: allterms[n] for n in time_names}))
        static_names = [n for n in names if self.domains[n] == "static"]
        for case in dict.fromkeys(allterms[n].load for n in static_names):
            these = [n for n in static_names if allterms[n].load == case]
            assert case is not None  # a static term names its load case (Term checks it)
            values = self.static(P, case, [allterms[n].output for n in these])
            for j, n in enumerate(these):
                t = allterms[n]
                out[n] = AGGREGATES[t.aggregate].evaluate(values[:, j:j + 1], None, t.options)
        n_occ = 1 if self.occupant_rows is None else len(self.occupant_rows)
        return {n: out[n].reshape(B, n_occ) for n in names}

    def simulated_terms(self, P: np.ndarray, terms: dict[str, Term]) -> dict[str, np.ndarray]:
        """Compute time-domain terms for parameter rows ``P`` (B, P): ``{name: (B,)}``.

        One simulation per input and time settings (the histories made once per problem).
        """
        groups: dict[tuple, list[str]] = {}
        for n, t in terms.items():
            u = self.model.spec.outputs[t.output].input
            groups.setdefault(t.options.simulation(u), []).append(n)
        out = {}
        for key, these in groups.items():
            u = key[0]
            if key not in self._histories:
                where = ".".join(map(str, self.exp.where.get(these[0], (these[0],))))
                self._histories[key] = terms[these[0]].options.history(where)
            h, fs, warmup, substeps = self._histories[key]
            channels = []
            for n in these:
                t = terms[n]
                channels += AGGREGATES[t.aggregate].time.channels(n, t.output, u, t.options, fs)
            res = simulate(self.model, P, {u: h}, fs, channels, warmup=warmup,
                           substeps=substeps, check=False)
            failed = ~res.admissible | (res.unconverged > 0)
            for n in these:
                t = terms[n]
                v = np.array(AGGREGATES[t.aggregate].time.reduce(res, n, t.options), float)
                v[failed] = np.nan  # penalised and counted by the optimiser
                out[n] = v
        return out

    def static(self, P: np.ndarray, case: str, outputs: list[str]) -> np.ndarray:
        """Solve the static outputs [m, rad] under load case ``case`` for parameter rows ``P``.

        Returns
        -------
        ndarray, shape (len(P), len(outputs))
        """
        lc = self.exp.config.load_cases[case]
        acc: dict[str, float] = {k: v for k, v in lc.frame_acceleration.items()}  # str keys
        acc["vertical"] = acc.get("vertical", 0.0) + lc.gravity
        return self.model.static_response(P, acc, outputs)

    def _over_occupants(self, name: str, v: np.ndarray) -> np.ndarray:
        if v.shape[1] == 1:
            return v[:, 0]
        if self.over_occupants[name] == "mean":
            return v.mean(axis=1)
        limit = self.constraints[name].limit if name in self.constraints else None
        return v.min(axis=1) if limit and limit[0] == "min" else v.max(axis=1)

    def values(self, X: np.ndarray, names: list[str] | None = None) -> dict[str, np.ndarray]:
        """Return each term's, report entry's and constraint's value per design.

        Each is aggregated over the occupants: ``{name: (B,)}``.
        """
        return {n: self._over_occupants(n, v) for n, v in self.per_occupant(X, names).items()}

    def violations(self, values: dict[str, np.ndarray]) -> np.ndarray:
        """G (B, n_constr) from constraint values: ``value - max`` or ``min - value``."""
        cols = []
        for n, t in self.constraints.items():
            assert t.limit is not None  # a constraint has exactly one of max and min
            kind, lim = t.limit
            cols.append(values[n] - lim if kind == "max" else lim - values[n])
        B = len(next(iter(values.values()))) if values else 0
        return np.stack(cols, axis=1) if cols else np.zeros((B, 0))

    def combine(self, metrics: dict[str, np.ndarray]) -> np.ndarray:
        """Return the weighted sum of the objective terms from :meth:`metrics`."""
        # (B,) arrays, at least one term (Objective checks it): the sum is an array
        return cast(np.ndarray, sum(t.weight * metrics[n] for n, t in self.terms.items()))

    # ----------------------------------------------------------------- what optimisers call
    def __call__(self, X: np.ndarray) -> np.ndarray | tuple[np.ndarray, np.ndarray]:
        """Evaluate the GA's scalar path: the weighted sum of the terms with non-zero weight (B,).

        When the experiment has constraints, G (B, n_constr) is returned beside it.

        A design whose response is not finite (a singular system) gets ``inf`` or ``nan``;
        :mod:`seatopt.optimize` penalises and counts it.
        """
        if self.vector:
            raise ValueError("a vector objective (combine: vector) has no scalar value; "
                             "use evaluate() or `seatopt pareto`")
        active = [n for n, t in self.terms.items() if t.weight > 0]
        vals = self.values(X, active + self.constraint_names)
        y = np.zeros(np.shape(X)[0])
        for n in active:
            y += self.terms[n].weight * vals[n]
        # non-finite values are penalised and counted by the optimiser
        return (y, self.violations(vals)) if self.n_constr else y

    def evaluate(self, X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Return F (B, n_obj) and G (B, n_constr), as pymoo's ``Problem`` returns them."""
        X = np.asarray(X, float)
        if not self.vector:
            out = self(X)
            y, G = out if isinstance(out, tuple) else (out, np.zeros((X.shape[0], 0)))
            return y[:, None], G
        vals = self.values(X)
        return np.stack([vals[n] for n in self.term_names], axis=1), self.violations(vals)

    # ----------------------------------------------------------------- stored metrics
    def metrics(self, X: np.ndarray) -> dict[str, np.ndarray]:
        """Return what a run stores per design: every term, report entry and constraint by name.

        Each is aggregated over the occupants: ``{name: (B,)}``.
        """
        return self.values(X)

    def feasibility(self, values: dict[str, np.ndarray]) -> dict[str, np.ndarray]:
        """Return per constraint ``<name>_ok`` (it holds), plus ``feasible`` and ``violation``.

        From constraint values; ``violation`` is the sum of positive G.
        """
        G = self.violations(values)
        out = {f"{n}_ok": G[:, j] <= 0 for j, n in enumerate(self.constraint_names)}
        out["violation"] = np.maximum(G, 0).sum(axis=1)
        out["feasible"] = np.all(G <= 0, axis=1)
        return out
