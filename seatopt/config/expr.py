"""Coefficients: numbers or products of parameter names, parsed and never evaluated.

A coefficient in a model file is a number (``1``, ``-0.5``) or a product/quotient of
numbers and parameter names (``l``, ``-m5*g*l``, ``2*k/m``). It is parsed by a regular
grammar into a constant and a map of parameter exponents; no Python is evaluated.
"""

from __future__ import annotations

import math
import re
from dataclasses import dataclass, field

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_NUMBER = r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_TOKEN = re.compile(rf"\s*(?:(?P<num>{_NUMBER})|(?P<name>{_NAME})|(?P<op>[*/]))\s*")
NAME_RE = re.compile(rf"^{_NAME}$")


@dataclass(frozen=True)
class Monomial:
    """``const * prod(param**power)``: the parsed form of a coefficient."""

    const: float
    powers: dict[str, int] = field(default_factory=dict)

    def __mul__(self, other: Monomial) -> Monomial:
        powers = dict(self.powers)
        for name, p in other.powers.items():
            powers[name] = powers.get(name, 0) + p
        return Monomial(self.const * other.const, {k: v for k, v in powers.items() if v})

    def names(self) -> set[str]:
        return set(self.powers)

    def value(self, params: dict[str, float]) -> float:
        out = self.const
        for name, p in self.powers.items():
            out *= params[name] ** p
        return out

    def __str__(self) -> str:
        parts = [] if self.const == 1 and self.powers else [repr(self.const)]
        for name, p in sorted(self.powers.items()):
            parts.append(name if p == 1 else f"{name}^{p}")
        return "*".join(parts)


def parse_coefficient(value: object) -> Monomial:
    """Parse a coefficient.

    Parameters
    ----------
    value : int, float or str
        A finite number, or a string such as ``"l"``, ``"-m5*g*l"``, ``"0.5*k/m"``.

    Returns
    -------
    Monomial

    Raises
    ------
    ValueError
        The value is not a finite number nor a product of numbers and names.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a number or a parameter expression, found {value!r}")
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise ValueError(f"expected a finite number, found {value!r}")
        return Monomial(float(value))
    if not isinstance(value, str):
        raise ValueError(f"expected a number or a parameter expression, found {value!r}")
    text = value.strip()
    sign = 1.0
    while text[:1] in "+-" and text:
        sign = -sign if text[0] == "-" else sign
        text = text[1:].lstrip()
    if not text:
        raise ValueError(f"empty coefficient expression {value!r}")
    result = Monomial(sign)
    pos, expect_operand, op = 0, True, "*"
    while pos < len(text):
        m = _TOKEN.match(text, pos)
        if not m or m.end() == pos:
            raise ValueError(
                f"cannot parse coefficient {value!r} at {text[pos:]!r}; expected numbers "
                "and parameter names joined by * or /"
            )
        pos = m.end()
        if m.group("op"):
            if expect_operand:
                raise ValueError(f"cannot parse coefficient {value!r}: misplaced {m.group('op')}")
            op, expect_operand = m.group("op"), True
            continue
        if not expect_operand:
            raise ValueError(f"cannot parse coefficient {value!r}: missing * or / between terms")
        if m.group("num"):
            num = float(m.group("num"))
            if not math.isfinite(num):
                raise ValueError(f"coefficient {value!r}: {m.group('num')} is not a finite number")
            if op == "/" and num == 0:
                raise ValueError(f"coefficient {value!r} divides by zero")
            factor = Monomial(num if op == "*" else 1.0 / num)
        else:
            factor = Monomial(1.0, {m.group("name"): 1 if op == "*" else -1})
        result = result * factor
        expect_operand = False
    if expect_operand:
        raise ValueError(f"cannot parse coefficient {value!r}: it ends with an operator")
    return result
