"""Design problems: a resolved experiment and the problem an optimiser sees (F, G per batch)."""

from seatopt.design.experiment import Resolved, load_experiment
from seatopt.design.problem import Problem

__all__ = ["Problem", "Resolved", "load_experiment"]
