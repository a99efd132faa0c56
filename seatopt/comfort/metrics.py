"""Comfort metrics from the model's frequency response, vectorised over a batch of designs.

For a location ``y = sum_i a_i q_i + sum_u b_u u`` (DOFs ``q``, frame inputs ``u``) and
uncorrelated frame inputs ``u`` with one-sided acceleration PSDs ``G_u(f)``:

* weighted RMS acceleration (ISO 2631-1:1997 clause 6, basic method; here computed spectrally)
  ``a_w = [sum_u int |W(f)|^2 |H_u(f)|^2 G_u(f) df]^(1/2)`` [m/s^2], ``H_u = Y/U`` (output
  acceleration over input acceleration equals output over input displacement);
* SEAT-like ratio (ISO 10326-1, spectral form of van Niekerk et al., J. Sound Vib. 260 (2003)
  867) ``SEAT = [int |W|^2 |H_u|^2 G_u df / int |W|^2 G_u df]^(1/2)`` for one reference
  input ``u``, dimensionless;
* RMS travel ``[sum_u int |H_u|^2 G_u / (2 pi f)^4 df]^(1/2)`` [m] of a relative
  displacement (e.g. the cushion's ``z2 - z0``), unweighted;
* the ISO 2631-1 Annex C comfort category of an ``a_w`` (:func:`comfort_category`).

The integrals are trapezoidal on a logarithmic grid (``grid`` of the comfort spec) that also
holds each spectrum's band edges, so a band-limited input is integrated to its edge.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from pathlib import Path
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike
from pydantic import Field, model_validator

from seatopt.comfort import spectra as sp
from seatopt.comfort.weighting import WEIGHTINGS
from seatopt.config import limits, paths
from seatopt.config.base import LocatedError, Strict, validate
from seatopt.config.expr import Coefficient, parse_coefficient
from seatopt.config.modelspec import Coef
from seatopt.config.registry import InputSpec
from seatopt.config.yamlio import load_yaml
from seatopt.errors import ConfigError
from seatopt.model.core import Model

UNITS = {"a_w": "m/s^2", "seat": "1", "travel": "m"}

# ISO 2631-1:1997 Annex C: likely reactions to a_w [m/s^2]. The standard's ranges overlap.
COMFORT_SCALE: list[tuple[str, float, float]] = [
    ("not uncomfortable", 0.0, 0.315),
    ("a little uncomfortable", 0.315, 0.63),
    ("fairly uncomfortable", 0.5, 1.0),
    ("uncomfortable", 0.8, 1.6),
    ("very uncomfortable", 1.25, 2.5),
    ("extremely uncomfortable", 2.0, math.inf),
]


def comfort_category(a_w: ArrayLike) -> np.ndarray:
    """Return the ISO 2631-1 Annex C category of each ``a_w`` [m/s^2].

    Rule for the overlapping ranges: a value takes the **highest** category whose lower
    limit it reaches (limits 0.315, 0.5, 0.8, 1.25, 2 m/s^2), e.g. 0.55 m/s^2 is "fairly
    uncomfortable" although it also lies in "a little uncomfortable" (0.315–0.63). This is
    the cautious reading; :func:`comfort_categories` lists every range a value lies in.
    """
    a = np.asarray(a_w, float)
    lows = np.array([lo for _, lo, _ in COMFORT_SCALE[1:]])
    names = np.array([n for n, _, _ in COMFORT_SCALE], dtype=object)
    return names[np.searchsorted(lows, a, side="right")]


def comfort_categories(a_w: float) -> list[str]:
    """Every Annex C range that ``a_w`` [m/s^2] lies in (one or two, as they overlap)."""
    return [n for n, lo, hi in COMFORT_SCALE if lo <= a_w < hi]


# --------------------------------------------------------------------------- specs

def check_log_grid(fmin: float, fmax: float, points_per_decade: int) -> None:
    """Refuse, before any array is made, a logarithmic grid out of order or beyond the ``grid_points`` limit.

    Parameters
    ----------
    fmin, fmax : float
        The grid's ends [Hz], ``0 < fmin < fmax``.
    points_per_decade : int
        Points per decade.

    Raises
    ------
    ValueError
        ``fmin >= fmax``.
    LocatedError
        At ``points_per_decade``: more points than ``SEATOPT_MAX_GRID_POINTS``.
    """
    if fmin >= fmax:
        raise ValueError(f"fmin {fmin} must be below fmax {fmax}")
    n = (math.log10(fmax) - math.log10(fmin)) * points_per_decade + 1  # fmax / fmin may overflow
    if not n <= limits.get("grid_points"):
        raise LocatedError(("points_per_decade",), limits.message("grid_points", f"{n:.0f}" if n < 1e15
                                                                  else f"{n:.3g}"))


class ComfortGrid(Strict):
    """A logarithmic frequency grid [Hz] for the spectral integrals."""

    fmin: float = Field(default=0.1, gt=0)
    fmax: float = Field(default=80.0, gt=0)
    points_per_decade: int = Field(default=200, ge=10)

    @model_validator(mode="after")
    def _order(self) -> ComfortGrid:
        check_log_grid(self.fmin, self.fmax, self.points_per_decade)
        return self

    def points(self, edges: Sequence[float] = ()) -> np.ndarray:
        """Return the grid [Hz], plus each edge inside it and a point just below it (a jump's two sides)."""
        n = int(math.ceil(math.log10(self.fmax / self.fmin) * self.points_per_decade)) + 1
        f = np.geomspace(self.fmin, self.fmax, n)
        extra = [e * s for e in edges for s in (1.0, 1 - 1e-9) if self.fmin < e * s < self.fmax]
        return np.unique(np.concatenate([f, extra]))


class Measure(Strict):
    """One comfort metric of one location: ``a_w``, ``seat`` or ``travel``.

    The location is a model output (``output: sth``) or a combination of DOFs and inputs
    (``of: {z2: 1, z0: -1}``; coefficients numbers or parameter expressions).
    """

    metric: Literal["a_w", "seat", "travel"]
    output: str | None = None
    of: dict[str, Coef] | None = None
    weighting: str | None = Field(default=None, description="Wk, Wd, ... (a_w and seat)")
    input: str | None = Field(default=None, description="seat: the frame input it is relative to")
    location: Literal["seat_surface", "backrest", "feet", "head", "floor", "other"] | None = Field(
        default=None, description="where the value is taken: an a_w at the seat surface or the "
        "backrest enters that point's ISO 2631-1 vibration total value a_v")
    axis: Literal["x", "y", "z"] | None = Field(default=None, description="the basicentric axis "
                                                "(x fore-aft, y lateral, z vertical) of an a_w")
    description: str = ""

    @model_validator(mode="after")
    def _check(self) -> Measure:
        if (self.output is None) == (self.of is None):
            raise ValueError("give exactly one of output (a model output) and of (a combination)")
        if self.metric in ("a_w", "seat") and self.weighting is None:
            raise ValueError(f"metric {self.metric!r} needs a weighting (one of {', '.join(WEIGHTINGS)})")
        if self.metric == "travel" and self.weighting is not None:
            raise ValueError("travel is unweighted: remove 'weighting'")
        if self.weighting is not None and self.weighting not in WEIGHTINGS:
            raise ValueError(f"unknown weighting {self.weighting!r}; one of {', '.join(WEIGHTINGS)}")
        if self.metric != "seat" and self.input is not None:
            raise ValueError("'input' belongs to metric seat only")
        if self.location in ("seat_surface", "backrest") and self.metric == "a_w" and self.axis is None:
            raise ValueError(f"an a_w at the {self.location} needs its axis (x, y or z) for the "
                             "vibration total value")
        return self

    @property
    def unit(self) -> str:
        """The measure's unit: ``m/s^2`` (a_w), ``1`` (seat) or ``m`` (travel)."""
        return UNITS[self.metric]


class ComfortSpec(Strict):
    """What a comfort evaluation computes, and from what.

    Inputs per frame input (spectra, or records for ``seatopt ride``), the integration
    grid, and the measures to compute.
    """

    name: str = "comfort"
    description: str = ""
    input: dict[str, InputSpec] = Field(min_length=1)
    grid: ComfortGrid = Field(default_factory=ComfortGrid)
    measures: dict[str, Measure] = Field(min_length=1)

    @model_validator(mode="after")
    def _one_per_axis(self) -> ComfortSpec:
        seen: dict[tuple[str, str | None], str] = {}
        for name, m in self.measures.items():
            if m.metric == "a_w" and m.location in ("seat_surface", "backrest"):
                key = (m.location, m.axis)
                if key in seen:
                    raise ValueError(f"measures {seen[key]!r} and {name!r} are both the a_w of "
                                     f"{m.location} {m.axis}: one per axis enters a_v")
                seen[key] = name
        return self


def load_comfort(source: str | Path | dict[str, Any], *, base: Path | None = None) -> ComfortSpec:
    """Read and validate a comfort spec: a name in ``configs/comfort``, a path, or a mapping.

    A table's or a record's file is relative to the spec's file (or to ``base`` for a
    mapping).
    """
    if isinstance(source, dict):
        spec = validate(ComfortSpec, source, file=None)
        folder = base
    else:
        try:
            path = paths.resolve(source, "comfort")
        except ConfigError as exc:
            raise ConfigError(f"unknown comfort spec {str(source)!r}", expected=exc.expected) from None
        if not path.is_file():
            raise ConfigError("comfort file not found", file=path)
        data, lines = load_yaml(path)
        spec = validate(ComfortSpec, data, file=path, lines=lines)
        folder = path.parent
    for s in spec.input.values():  # a table's or a record's file is read
        if hasattr(s, "prepare"):
            s.prepare(folder)
    return spec


# --------------------------------------------------------------------------- evaluation

def _monomial_values(m: Coefficient, P: np.ndarray, index: dict[str, int]) -> np.ndarray:
    return m.evaluate({k: P[:, index[k]] for k in m.names()}, P.shape[0])


def trapezoid_weights(f: np.ndarray) -> np.ndarray:
    """Return the trapezoid weights [Hz] on the grid ``f`` [Hz].

    An integral is ``sum(values * w)`` per design row (batch-independent).
    """
    w = np.zeros_like(f)
    d = np.diff(f)
    w[:-1] += d / 2
    w[1:] += d / 2
    return w


# Where a user whose model has other DOF and output names learns to write a spec.
OWN_SPEC = ("a model with other names needs a comfort spec of its own (docs/guide/comfort.md, "
            "section 'A comfort spec for your own model')")


class ComfortEvaluator:
    """Comfort metrics of a model under a :class:`ComfortSpec`, for batches of designs.

    Parameters
    ----------
    model : Model
    spec : ComfortSpec
        From :func:`load_comfort` (table spectra loaded).
    """

    def __init__(self, model: Model, spec: ComfortSpec) -> None:
        self.model, self.spec = model, spec
        where = f"comfort spec {spec.name!r}"
        model.require_linear(f"{where} (spectral comfort)")
        for u, s in spec.input.items():
            if not getattr(s, "spectral", True):
                raise ConfigError(f"{where}: input {u!r} is a record, which has no spectrum: "
                                  "use the time domain (seatopt ride)", field=f"input.{u}")
        for u in spec.input:
            if u not in model.inputs:
                raise ConfigError(f"{where}: model {model.name!r} has no input {u!r}; {OWN_SPEC}",
                                  field=f"input.{u}", expected=f"one of {', '.join(model.inputs)}")
        self.inputs = list(spec.input)
        self.input_index = [model.inputs.index(u) for u in self.inputs]
        edges = [e for s in spec.input.values() for e in _edges(s)]
        self.freq = spec.grid.points(edges)
        self.omega = 2 * np.pi * self.freq
        self.G = np.array([s.acceleration_psd(self.freq) for s in spec.input.values()])  # (U, F)
        self.w = trapezoid_weights(self.freq)
        self.rows: dict[str, list[tuple[int, Coefficient]]] = {}
        self.input_coef: dict[str, dict[int, Coefficient]] = {}
        self.W2: dict[str, np.ndarray] = {}
        self.comb: dict[str, dict] = {}
        for name, m in spec.measures.items():
            self._compile(name, m, where)
        self.locations = self._location_model()

    def _location_model(self) -> Model:
        """Add every measure's location over every input with a spectrum to the model as an output.

        The outputs are named ``_m<j>_<k>``; their responses come from the model's own
        response path.
        """
        outputs = {f"_m{j}_{k}": {"response": self.comb[name], "input": u}
                   for j, name in enumerate(self.spec.measures) if self.rows[name]
                   for k, u in enumerate(self.inputs)}
        return self.model.with_outputs(outputs, replace=True) if outputs else self.model

    def _compile(self, name: str, m: Measure, where: str) -> None:
        model, field = self.model, f"measures.{name}"
        if m.output is not None:
            if m.output not in model.outputs:
                raise ConfigError(f"{where}: model {model.name!r} has no output {m.output!r}; {OWN_SPEC}",
                                  field=f"{field}.output", expected=f"one of {', '.join(model.outputs)}")
            response = model.spec.outputs[m.output].response
            assert response is not None  # m.output is a response output of the model
            comb = dict(response)
        else:
            assert m.of is not None  # Measure: exactly one of output and of
            comb = dict(m.of)
        dof, coef = [], {}
        for q, a in comb.items():
            mono = parse_coefficient(a)
            unknown = mono.names() - set(model.param_index)
            if unknown:
                raise ConfigError(f"{where}: unknown parameter(s) {sorted(unknown)}", field=f"{field}.of.{q}")
            if q in model.dofs:
                dof.append((model.dofs.index(q), mono))
            elif q in model.inputs:
                coef[model.inputs.index(q)] = mono
            else:
                raise ConfigError(f"{where}: {q!r} is neither a DOF nor an input of model {model.name!r}; "
                                  f"{OWN_SPEC}", field=f"{field}.of.{q}",
                                  expected=f"one of {', '.join(model.dofs + model.inputs)}")
        self.rows[name], self.input_coef[name], self.comb[name] = dof, coef, comb
        if m.weighting is not None:
            self.W2[name] = np.abs(WEIGHTINGS[m.weighting].response(self.freq)) ** 2
        if m.metric == "seat":
            ref = m.input or (model.spec.outputs[m.output].input if m.output else None)
            if ref is None:
                raise ConfigError(f"{where}: seat of a combination needs 'input'", field=f"{field}.input",
                                  expected=f"one of {', '.join(self.inputs)}")
            if ref not in self.inputs:
                raise ConfigError(f"{where}: the seat reference input {ref!r} has no spectrum",
                                  field=f"{field}.input", expected=f"one of {', '.join(self.inputs)}")
            i = self.inputs.index(ref)
            power = float(np.sum(self.W2.get(name, 1.0) * self.G[i] * self.w))
            if not power > 0:  # SEAT would be 0/0
                raise ConfigError(f"{where}: the seat reference input {ref!r} has no (weighted) "
                                  "power on the grid, so SEAT is undefined (a road at a --speed so "
                                  "low that its spectrum lies below the grid?)", field=field,
                                  found=f"mean square {power:g}")

    def seat_input(self, name: str) -> int:
        """Index (into :attr:`inputs`) of the reference input of a seat measure."""
        m = self.spec.measures[name]
        if m.input:
            return self.inputs.index(m.input)
        assert m.output is not None  # _compile refuses a seat of a combination without input
        return self.inputs.index(self.model.spec.outputs[m.output].input)

    def responses(self, P: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Complex response of every measure's location to every input with a spectrum.

        Returns
        -------
        dict
            ``{measure: ndarray (B, U, F)}``, output over input (dimensionless, or [m/m] for
            displacements), on :attr:`freq`.
        """
        P = self.model.params() if P is None else np.atleast_2d(np.asarray(P, float))
        B, U, idx = P.shape[0], len(self.inputs), self.model.param_index
        names = [n for n in self.spec.measures if self.rows[n]]
        want = [f"_m{j}_{k}" for j, n in enumerate(self.spec.measures) if self.rows[n] for k in range(U)]
        H = self.locations.frequency_response(self.freq, P, outputs=want).response if want else None
        out = {}
        for name in self.spec.measures:
            if name in names:  # the model adds the output's own input part (z2 - z0 over z0)
                j = names.index(name)
                assert H is not None  # names is not empty: want is not either
                out[name] = H[:, j * U:(j + 1) * U]
            else:  # a location of inputs alone: its coefficient on its own input
                out[name] = np.zeros((B, U, self.freq.size), complex)
                for k, u in enumerate(self.input_index):
                    mono = self.input_coef[name].get(u)
                    out[name][:, k] = _monomial_values(mono, P, idx)[:, None] if mono else 0.0
        return out

    def output_psd(self, name: str, H: np.ndarray) -> np.ndarray:
        """Compute the PSD of a measure's location (B, F), summed over the inputs.

        Weighted acceleration [(m/s^2)^2/Hz] for a_w and seat, displacement [m^2/Hz] for
        travel.
        """
        m = self.spec.measures[name]
        g = np.abs(H) ** 2 * self.G[None]
        if m.metric == "seat":
            g = g[:, [self.seat_input(name)]]
        g = g.sum(axis=1)
        if m.metric == "travel":
            return g / self.omega**4
        return g * self.W2[name]

    def evaluate(self, P: np.ndarray | None = None) -> dict[str, np.ndarray]:
        """Every measure for a batch of parameter rows (:meth:`Model.params`), ``{name: (B,)}``.

        Units: ``a_w`` [m/s^2], ``seat`` [1], ``travel`` [m] (see :attr:`Measure.unit`).
        """
        H = self.responses(P)
        out = {}
        for name, m in self.spec.measures.items():
            val = np.sqrt(np.sum(self.output_psd(name, H[name]) * self.w, axis=1))
            if m.metric == "seat":
                u = self.seat_input(name)
                val = val / math.sqrt(float(np.sum(self.W2[name] * self.G[u] * self.w)))
            out[name] = val
        return out

    def input_a_w(self, weighting: str) -> dict[str, float]:
        """Weighted RMS acceleration [m/s^2] of each frame input alone (the SEAT denominator)."""
        W2 = np.abs(WEIGHTINGS[weighting].response(self.freq)) ** 2
        return {u: math.sqrt(float(np.sum(W2 * self.G[k] * self.w))) for k, u in enumerate(self.inputs)}


def _edges(s: object) -> list[float]:
    if isinstance(s, sp.WhiteSpectrum):
        return [s.fmin, s.fmax]
    if isinstance(s, sp.RoadSpectrum):
        return list(s.band)
    if isinstance(s, sp.TableSpectrum) and s._f is not None:
        return [float(s._f[0]), float(s._f[-1])]
    return []
