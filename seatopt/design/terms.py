"""Term aggregates: how one output's response becomes one number per design.

A *term* of an experiment (``objective.terms.<name>`` or ``constraints.<name>``) names an
output, where it is evaluated (a frequency ``band`` or a static ``load`` case), an
``aggregate`` and a ``weight``; a constraint adds a limit (``max:`` or ``min:``). The
aggregate is looked up by name in the registry :data:`seatopt.config.registry.AGGREGATES`,
which lists the built-ins of this module (``rms``, ``max``, ``abs``, ``value``) and of
:mod:`seatopt.comfort.terms` (``a_w``, ``seat``, ``travel``).

Extension point
---------------
A new aggregate is registered without editing the core::

    from seatopt.config.registry import AggregateOptions, register_aggregate

    class WeightedRms(AggregateOptions):
        weighting: Literal["Wk", "Wd"]          # the aggregate's own option fields
        spectrum: str = "white"

    def weighted_rms(values, freq, opts):     # values (B, F) = |H| at freq (F,) [Hz]
        return ...                            # -> (B,)

    register_aggregate("weighted_rms", weighted_rms, options=WeightedRms,
                       description="frequency-weighted RMS acceleration (ISO 2631-1)")

The term's keys other than the common ones (``output``, ``band``, ``load``, ``aggregate``,
``weight``, ``occupants``, ``max``, ``min``) are validated against the aggregate's
``options`` model (a strict pydantic model: unknown keys, wrong types and out-of-range
values are errors naming the file, the field and the line) and passed to the evaluation
function as ``opts``. The module that registers must be imported before experiments are
read; a built-in is listed by ``"module:attribute"`` in :mod:`seatopt.config.registry`.

An aggregate is either

* ``domain="frequency"``: ``evaluate(values, freq, opts)`` gets ``values`` (B, F), the
  transmissibility ``|H|`` (dimensionless; for a displacement output, metres per metre
  of input) at the term's frequencies ``freq`` (F,) [Hz]: by default the experiment grid's
  points inside ``band``; an aggregate may choose its own with ``points(band, grid, opts)``.
* ``domain="static"``: ``evaluate(values, None, opts)`` gets ``values`` (B, 1), the static
  output [m or rad] under the term's ``load`` case (solution of K q = load).

It returns one float per design (B,). Built in: ``rms`` (paper Eq. 6), ``max`` (Eq. 8)
for frequency terms; ``abs`` and ``value`` for static terms.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

from seatopt.config.registry import AGGREGATES, Aggregate, AggregateOptions

if TYPE_CHECKING:  # annotations only
    from seatopt.config.terms import Term
    from seatopt.model.core import Model


# --------------------------------------------------------------------------- built-ins
# Over the band's points (axis 1): paper Eq. 6 and the max of Eq. 8.

def _rms(values: np.ndarray, freq: np.ndarray | None, opts: AggregateOptions) -> np.ndarray:
    return np.sqrt(np.mean(values**2, axis=1))


def _max(values: np.ndarray, freq: np.ndarray | None, opts: AggregateOptions) -> np.ndarray:
    return values.max(axis=1)


def _abs(values: np.ndarray, freq: np.ndarray | None, opts: AggregateOptions) -> np.ndarray:
    return np.abs(values[:, 0])


def _value(values: np.ndarray, freq: np.ndarray | None, opts: AggregateOptions) -> np.ndarray:
    return values[:, 0]


RMS = Aggregate("rms", _rms, description="RMS of |H| over the band's grid points (paper Eq. 6)")
MAX = Aggregate("max", _max, description="peak of |H| over the band's grid points (paper Eq. 8)")
ABS = Aggregate("abs", _abs, domain="static", description="magnitude of a static response [m, rad]")
VALUE = Aggregate("value", _value, domain="static", description="signed static response [m, rad]")


def term_unit(term: Term, model: Model) -> str:
    """Return the unit of a term's value.

    Its aggregate's own unit when it has one (a comfort aggregate: m/s^2, m), else the
    domain's: for a frequency term the unit of its output's response over its input
    (``1`` for a transmissibility), for a static term that of the output itself (m or
    rad); see :meth:`seatopt.model.core.Model.output_unit`.
    """
    agg = AGGREGATES[term.aggregate]
    if agg.unit is not None:
        return agg.unit
    if agg.domain == "time":  # a simulated value of the output itself (a peak)
        unit = model.output_unit(term.output, static=True)
        convert = getattr(term.options, "value_unit", None)
        return convert(unit) if convert is not None else unit
    return model.output_unit(term.output, static=agg.domain == "static")


def unit_suffix(unit: str) -> str:
    """Return the suffix printed after a value of ``unit``, as `` m/s^2``.

    Nothing for a dimensionless one, and `` (mixed units)`` for a sum of terms of
    different units.
    """
    return "" if unit in ("1", "") else " (mixed units)" if unit == "mixed" else f" {unit}"
