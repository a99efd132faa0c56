"""Design problems: a resolved experiment and the problem an optimiser sees (F, G per batch).

Term aggregates are registered in :data:`seatopt.design.terms.AGGREGATES` (see that
module for the extension point).
"""

from seatopt.comfort import terms as _comfort_terms  # noqa: F401  (registers a_w, seat, travel)
from seatopt.design import terms  # noqa: F401  (registers the built-in aggregates)
from seatopt.design.experiment import Resolved, load_experiment
from seatopt.design.problem import Problem
from seatopt.design.terms import AGGREGATES, AggregateOptions, register_aggregate

__all__ = ["AGGREGATES", "AggregateOptions", "Problem", "Resolved", "load_experiment", "register_aggregate"]
