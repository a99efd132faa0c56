"""Picking one design from a Pareto front: ``min <term> where <term> <= v and ...``.

Grammar (keywords case-sensitive, whitespace free)::

    pick      := ("min" | "max") TERM [ "where" condition ( "and" condition )* ]
    condition := TERM ( "<=" | "<" | ">=" | ">" ) NUMBER
    TERM      := [A-Za-z_][A-Za-z0-9_]*      (a column of the front, not a keyword)
    NUMBER    := [+-]? digits [. digits] [(e|E) [+-] digits]   (also .5, 5.; ASCII digits,
                 finite: 1e999 is refused)

The expression is read by a small tokenizer and a recursive-descent parser (never
``eval``). :func:`pick_row` returns the row of the front that minimises (``min``) or
maximises (``max``) the term among the rows meeting every condition; on a tie, the first
such row in the front's order. :func:`pick_index` selects by position. Every error is a
one-line :class:`~seatopt.errors.ConfigError` naming the expression, the position (1-based
character) and what was expected; when no row meets the conditions it gives the best
value of each condition's term on the front.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from dataclasses import dataclass

import numpy as np
import pandas as pd

from seatopt.errors import ConfigError

# Numbers are ASCII (Python's float() would also read "\u0661" or a fullwidth "\uff10.5");
# a name token takes every word character, so that "rms_\u00e9" is named whole when refused.
_NUMBER = r"[+-]?(?:[0-9]+\.?[0-9]*|\.[0-9]+)(?:[eE][+-]?[0-9]+)?"
_TOKEN = re.compile(r"\s*(?:(?P<op><=|>=|<|>)|(?P<num>[+-]?[\d.][\w.+-]*)|"
                    r"(?P<name>[^\W\d]\w*)|(?P<bad>\S))")
_SHOWN = 80  # characters of an expression or a name an error quotes
KEYWORDS = ("min", "max", "where", "and")


@dataclass(frozen=True)
class Token:
    """A lexical token of a pick expression."""

    kind: str  # "op", "num", "name", "bad", "end"
    text: str
    pos: int  # 1-based character position


@dataclass(frozen=True)
class Condition:
    """``term op value``.

    Attributes
    ----------
    term : str
    op : {"<=", "<", ">=", ">"}
    value : float
    """

    term: str
    op: str
    value: float

    def holds(self, v: np.ndarray) -> np.ndarray:
        """Where the condition holds for values ``v`` (NaN never holds)."""
        v = np.asarray(v, float)
        return {"<=": v <= self.value, "<": v < self.value, ">=": v >= self.value,
                ">": v > self.value}[self.op]

    def __str__(self) -> str:
        """Write the condition as it is parsed, ``term op value``."""
        return f"{self.term} {self.op} {self.value:g}"


@dataclass(frozen=True)
class Pick:
    """A parsed pick expression.

    Attributes
    ----------
    sense : {"min", "max"}
    term : str
    conditions : tuple of Condition
    text : str
        The expression as given.
    """

    sense: str
    term: str
    conditions: tuple[Condition, ...]
    text: str

    def __str__(self) -> str:
        """Write the expression in its canonical form, ``sense term [where ...]``."""
        where = " where " + " and ".join(map(str, self.conditions)) if self.conditions else ""
        return f"{self.sense} {self.term}{where}"


def tokenize(expr: str) -> list[Token]:
    """Split ``expr`` into tokens, ending with an ``end`` token."""
    out, i = [], 0
    while i < len(expr):
        m = _TOKEN.match(expr, i)
        if m is None:  # only trailing whitespace is left
            break
        group = m.lastgroup
        assert group is not None  # every alternative of _TOKEN is a named group
        kind, text = group, m.group(group)
        if kind == "num" and not re.fullmatch(_NUMBER, text):
            kind = "bad"  # 0.1x, 1e, 1.2.3: not a number
        out.append(Token(kind, text, m.start(group) + 1))
        i = m.end()
    out.append(Token("end", "", len(expr) + 1))
    return out


def _shown(text: str, quote: bool = True) -> str:
    """``text`` (quoted), its middle cut when it is longer than :data:`_SHOWN` characters."""
    q = repr if quote else str
    if len(text) <= _SHOWN:
        return q(text)
    return q(text[:_SHOWN - 20]) + f" ... ({len(text)} characters) ... " + q(text[-12:])


def _error(expr: str, tok: Token, expected: str) -> ConfigError:
    found = "the end of the expression" if tok.kind == "end" else _shown(tok.text)
    return ConfigError(f"cannot read the pick expression {_shown(expr)} at position {tok.pos}",
                       field="--pick", expected=expected, found=found)


def parse_pick(expr: str, terms: Sequence[str]) -> Pick:
    """Parse ``expr`` against the terms a front has.

    Parameters
    ----------
    expr : str
        ``min <term> [where <term> <op> <number> [and ...]]``.
    terms : sequence of str
        The names a term may take (the front's numeric columns).

    Returns
    -------
    Pick

    Raises
    ------
    ConfigError
        One line: the expression, the 1-based position, what was expected there.
    """
    toks = tokenize(expr)
    names = list(terms)
    i = 0

    def take(kind: str, expected: str, text: str | None = None) -> Token:
        nonlocal i
        t = toks[i]
        if t.kind != kind or (text is not None and t.text != text):
            raise _error(expr, t, expected)
        i += 1
        return t

    def term() -> str:
        t = toks[i]
        if t.kind == "name" and t.text not in KEYWORDS and t.text not in names:
            raise ConfigError(f"unknown term {_shown(t.text)} in the pick expression {_shown(expr)} "
                              f"at position {t.pos}", field="--pick",
                              expected="one of " + ", ".join(names))
        if t.kind == "name" and t.text in KEYWORDS:  # "min where": a keyword is not a term
            raise _error(expr, t, "a term (one of " + ", ".join(names) + ")")
        return take("name", "a term (one of " + ", ".join(names) + ")").text

    first = toks[0]
    if first.kind != "name" or first.text not in ("min", "max"):
        raise _error(expr, first, "'min' or 'max'")
    i = 1
    sense = first.text
    target = term()
    conds: list[Condition] = []
    if toks[i].kind == "name" and toks[i].text == "where":
        i += 1
        while True:
            name = term()
            op = take("op", "a comparison (<=, <, >=, >)").text
            num = take("num", "a number (e.g. 0.1 or 1e-3)")
            if not np.isfinite(float(num.text)):  # 1e999 overflows to inf
                raise _error(expr, num, "a finite number (1e999 is beyond the float range)")
            conds.append(Condition(name, op, float(num.text)))
            if toks[i].kind == "name" and toks[i].text == "and":
                i += 1
                continue
            break
    if toks[i].kind != "end":
        raise _error(expr, toks[i], "'and' or the end of the expression" if conds
                     else "'where' or the end of the expression")
    return Pick(sense, target, tuple(conds), expr)


def front_terms(front: pd.DataFrame) -> list[str]:
    """List the columns a pick may name: numeric, not boolean, not ``seed``."""
    return [c for c in front.columns if c != "seed" and pd.api.types.is_numeric_dtype(front[c])
            and not pd.api.types.is_bool_dtype(front[c])]


def pick_row(front: pd.DataFrame, expr: str | Pick, *, terms: Sequence[str] | None = None) -> pd.Series:
    """Select the row of ``front`` that ``expr`` names.

    Parameters
    ----------
    front : DataFrame
        One row per design (e.g. ``pareto.parquet``).
    expr : str or Pick
    terms : sequence of str, optional
        The names a term may take (default :func:`front_terms`).

    Returns
    -------
    Series
        The chosen row (its ``name`` is the front's index label).

    Raises
    ------
    ConfigError
        A bad expression, an empty front, or no row meeting the conditions (the message
        gives the best value each condition's term reaches on the front).
    """
    names = list(terms) if terms is not None else front_terms(front)
    p = expr if isinstance(expr, Pick) else parse_pick(expr, names)
    if front.empty:
        raise ConfigError("the front has no designs to pick from", field="--pick")
    ok = np.ones(len(front), bool)
    for c in p.conditions:
        ok &= c.holds(front[c.term].to_numpy(float))
    y = front[p.term].to_numpy(float)
    ok &= np.isfinite(y)
    if not ok.any() and not np.isfinite(y).any():
        raise ConfigError(f"no design of the front has a finite {p.term} (pick {_shown(p.text)})",
                          field="--pick", expected="a term with values on the front")
    if not ok.any():
        best = []
        for c in {(c.term, c.op in ("<=", "<")): c for c in p.conditions}.values():  # once each
            v = front[c.term].to_numpy(float)
            v = v[np.isfinite(v)]
            reach = (f"min {v.min():.6g}" if c.op in ("<=", "<") else f"max {v.max():.6g}") if v.size \
                else "no finite value"
            best.append(f"{c.term} {reach}")
        raise ConfigError(f"no design of the front meets "
                          f"{_shown(' and '.join(map(str, p.conditions)), quote=False)} "
                          f"(pick {_shown(p.text)}); on the front: {', '.join(best)}", field="--pick",
                          expected="bounds the front can meet")
    idx = np.flatnonzero(ok)
    pos = idx[np.argmin(y[idx])] if p.sense == "min" else idx[np.argmax(y[idx])]
    return front.iloc[int(pos)]


def pick_index(front: pd.DataFrame, index: int) -> pd.Series:
    """Row ``index`` (0-based position, negative from the end) of ``front``.

    Raises
    ------
    ConfigError
        Not a whole number, or out of range.
    """
    n = len(front)
    if isinstance(index, bool) or not isinstance(index, (int, np.integer)):
        raise ConfigError("a row of the front is chosen by a whole number", field="--index",
                          expected="0 to the front's size - 1, or negative from the end",
                          found=repr(index))
    if not -n <= index < n:
        raise ConfigError(f"no design {index} on the front", field="--index",
                          expected=f"0 to {n - 1}" if n else "a front with designs", found=str(index))
    return front.iloc[index]
