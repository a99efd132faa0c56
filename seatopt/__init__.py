"""seatopt: vehicle seat design on lumped-parameter seated-occupant models."""

from .errors import ConfigError, ModelError, SeatoptError
from .experiment import load_experiment
from .model import Model, load_model

__version__ = "0.1.0"

__all__ = ["ConfigError", "Model", "ModelError", "SeatoptError", "__version__", "load_experiment",
           "load_model"]
