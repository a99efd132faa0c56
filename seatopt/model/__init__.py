"""Models as data: model files, assembly of M, C, K, and the frequency response."""

from seatopt.model.core import Model, load_model

__all__ = ["Model", "load_model"]
