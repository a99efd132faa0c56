"""seatopt: vehicle seat design on lumped-parameter seated-occupant models."""

from seatopt.design.experiment import load_experiment
from seatopt.errors import ConfigError, ModelError, SeatoptError
from seatopt.model import Model, load_model

__version__ = "0.1.0"

__all__ = ["ConfigError", "Model", "ModelError", "SeatoptError", "__version__", "load_experiment",
           "load_model"]
