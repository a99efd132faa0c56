"""seatopt: vehicle seat design on lumped-parameter seated-occupant models."""

from typing import Any

from seatopt.design.experiment import load_experiment
from seatopt.errors import ConfigError, ModelError, SeatoptError
from seatopt.model import Model, load_model
from seatopt.model.frequency_response import FrequencyResponse

__version__ = "0.1.0"

# Imported on first use (they pull in the run machinery): seatopt.run_experiment, ...
_LAZY = {
    "run_experiment": ("seatopt.run.runner", "run_experiment"),
    "RunResult": ("seatopt.run.result", "RunResult"),
    "load_run": ("seatopt.run.result", "load_run"),
    "Design": ("seatopt.design.export", "Design"),
    "load_design": ("seatopt.design.export", "load_design"),
}


def __getattr__(name: str) -> Any:
    """Import a name of :data:`_LAZY` on first use (PEP 562)."""
    if name in _LAZY:
        import importlib

        module, attr = _LAZY[name]
        return getattr(importlib.import_module(module), attr)
    raise AttributeError(f"module 'seatopt' has no attribute {name!r}")


__all__ = ["ConfigError", "Design", "FrequencyResponse", "Model", "ModelError", "RunResult",
           "SeatoptError", "__version__", "load_design", "load_experiment", "load_model",
           "load_run", "run_experiment"]
