"""Coefficients: numbers or parameter expressions, parsed and never evaluated as code.

A coefficient in a model file is a number (``1``, ``-0.5``) or an expression of numbers
and parameter names. Two forms:

- a **monomial**: a product/quotient of numbers and names (``l``, ``-m5*g*l``,
  ``2*k/m``). It is parsed by a regular grammar into a constant and a map of parameter
  exponents (:class:`Monomial`), exactly as before expressions existed, and compiles
  into the matrices' monomial terms;
- an **expression**: anything else the small grammar below accepts (``k*cos(a)^2``,
  ``l1 + l2*sin(b)``, ``sqrt(h^2 + d^2)``). It is parsed by a tokenizer and a
  recursive-descent parser into a tree (:class:`Expression`) that is evaluated
  vectorised from the parameter rows of a batch; the model uses its value as a derived
  parameter (see :class:`seatopt.model.core.Model`).

Grammar (whitespace is ignored; angles are in radians)::

    expr   := term (("+" | "-") term)*
    term   := unary (("*" | "/") unary)*
    unary  := ("+" | "-") unary | power
    power  := atom ("^" ["+" | "-"] number)?
    atom   := number | name | func "(" expr ")" | "(" expr ")"
    func   := "sin" | "cos" | "sqrt"

Nothing else is accepted: no other function, no attribute, no call of a name, no
``**``. A sub-expression made of numbers only is folded to its value at parse time
(and must be finite); a product, quotient or whole-number power of numbers and names
(``(l)^2``, ``-(k/m)``) is reduced to a :class:`Monomial`.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field

import numpy as np

_NAME = r"[A-Za-z_][A-Za-z0-9_]*"
_NUMBER = r"(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?"
_TOKEN = re.compile(rf"\s*(?:(?P<num>{_NUMBER})|(?P<name>{_NAME})|(?P<op>[*/]))\s*")
NAME_RE = re.compile(rf"^{_NAME}$")

FUNCTIONS = ("sin", "cos", "sqrt")
MAX_CHARS = 1000  # of one coefficient expression
MAX_DEPTH = 64  # nesting of parentheses, signs and functions


@dataclass(frozen=True)
class Monomial:
    """``const * prod(param**power)``: the parsed form of a coefficient."""

    const: float
    powers: dict[str, int] = field(default_factory=dict)

    def __mul__(self, other: Monomial) -> Monomial:
        """Multiply: the constants multiply and the exponents add."""
        powers = dict(self.powers)
        for name, p in other.powers.items():
            powers[name] = powers.get(name, 0) + p
        return Monomial(self.const * other.const, {k: v for k, v in powers.items() if v})

    def names(self) -> set[str]:
        """Return the parameter names the monomial reads."""
        return set(self.powers)

    def value(self, params: dict[str, float]) -> float:
        """Return the monomial at one set of parameter values (SI units)."""
        out = self.const
        for name, p in self.powers.items():
            out *= params[name] ** p
        return out

    def evaluate(self, columns: Mapping[str, np.ndarray], size: int | None = None) -> np.ndarray:
        """Evaluate the monomial for a batch.

        Parameters
        ----------
        columns : mapping
            ``{parameter name: ndarray (B,)}`` in SI units.
        size : int, optional
            B, if ``columns`` does not tell it (a constant).

        Returns
        -------
        ndarray, shape (B,)
            The values.
        """
        n = size if size is not None else max([np.size(c) for c in columns.values()] + [1])
        out = np.full(n, self.const)
        for name, p in self.powers.items():
            out = out * columns[name] ** p
        return out

    def __str__(self) -> str:
        """Return the canonical text, ``const*name^power*...``."""
        parts = [] if self.const == 1 and self.powers else [repr(self.const)]
        for name, p in sorted(self.powers.items()):
            parts.append(name if p == 1 else f"{name}^{p}")
        return "*".join(parts)


# --------------------------------------------------------------------------- expression tree

@dataclass(frozen=True)
class _Num:
    value: float


@dataclass(frozen=True)
class _Name:
    name: str


@dataclass(frozen=True)
class _Neg:
    arg: _Node


@dataclass(frozen=True)
class _Bin:
    op: str  # + - * /
    left: _Node
    right: _Node


@dataclass(frozen=True)
class _Pow:
    base: _Node
    exponent: float


@dataclass(frozen=True)
class _Call:
    func: str  # one of FUNCTIONS
    arg: _Node


_Node = _Num | _Name | _Neg | _Bin | _Pow | _Call
_PRECEDENCE = {"+": 1, "-": 1, "*": 2, "/": 2}


def _names(node: _Node) -> set[str]:
    if isinstance(node, _Name):
        return {node.name}
    if isinstance(node, _Num):
        return set()
    if isinstance(node, _Bin):
        return _names(node.left) | _names(node.right)
    return _names(node.base if isinstance(node, _Pow) else node.arg)


def _evaluate(node: _Node, columns: Mapping[str, np.ndarray]) -> np.ndarray | np.float64:
    if isinstance(node, _Num):
        return np.float64(node.value)
    if isinstance(node, _Name):
        return columns[node.name]
    if isinstance(node, _Neg):
        return -_evaluate(node.arg, columns)
    if isinstance(node, _Pow):
        return np.power(_evaluate(node.base, columns), node.exponent)
    if isinstance(node, _Call):
        return getattr(np, node.func)(_evaluate(node.arg, columns))
    a, b = _evaluate(node.left, columns), _evaluate(node.right, columns)
    return {"+": np.add, "-": np.subtract, "*": np.multiply, "/": np.divide}[node.op](a, b)


def _number_text(v: float) -> str:
    return repr(int(v)) if v == int(v) and abs(v) < 1e15 else repr(v)


def _text(node: _Node, parent: int = 0) -> str:
    """Canonical text of ``node`` (full parentheses only where precedence needs them)."""
    if isinstance(node, _Num):
        text = _number_text(node.value)
        return f"({text})" if node.value < 0 and parent >= 2 else text
    if isinstance(node, _Name):
        return node.name
    if isinstance(node, _Call):
        return f"{node.func}({_text(node.arg)})"
    if isinstance(node, _Pow):
        return f"{_text(node.base, 3)}^{_number_text(node.exponent)}"
    if isinstance(node, _Neg):
        s = f"-{_text(node.arg, 3)}"
        return f"({s})" if parent >= 2 else s
    p = _PRECEDENCE[node.op]
    right = _text(node.right, p + 1)  # a - (b - c), a / (b * c)
    s = f"{_text(node.left, p)} {node.op} {right}" if p == 1 else f"{_text(node.left, p)}{node.op}{right}"
    return f"({s})" if parent > p else s


@dataclass(frozen=True)
class Expression:
    """A coefficient that is not a monomial: a parsed tree of numbers and parameter names.

    The tree joins them by ``+ - * /``, ``^`` with a number exponent and ``sin``, ``cos``,
    ``sqrt`` (radians). It is evaluated vectorised, never as Python code. :attr:`text` is its canonical
    form (the same expression written with other spacing gives the same text).
    """

    root: _Node
    text: str

    def names(self) -> set[str]:
        """Return the parameter names the expression reads."""
        return _names(self.root)

    def evaluate(self, columns: Mapping[str, np.ndarray], size: int | None = None) -> np.ndarray:
        """Evaluate the expression for a batch.

        Parameters
        ----------
        columns : mapping
            ``{parameter name: ndarray (B,)}`` in SI units (angles in radians).
        size : int, optional
            B, if ``columns`` does not tell it.

        Returns
        -------
        ndarray, shape (B,)
            The values; NaN or inf where the expression is not defined (``sqrt`` of a
            negative number, a division by zero), with no warning.
        """
        if size is None:
            size = max([np.size(c) for c in columns.values()] + [1])
        with np.errstate(all="ignore"):
            out = _evaluate(self.root, columns)
        return np.broadcast_to(np.asarray(out, float), (size,)).copy()

    def value(self, params: dict[str, float]) -> float:
        """Return the expression at one set of parameter values (NaN where undefined)."""
        cols = {k: np.array([float(params[k])]) for k in self.names()}
        return float(self.evaluate(cols)[0])

    def __str__(self) -> str:
        """Return the canonical text."""
        return self.text


Coefficient = Monomial | Expression


# --------------------------------------------------------------------------- parsing

def parse_coefficient(value: object) -> Coefficient:
    """Parse a coefficient.

    Parameters
    ----------
    value : int, float or str
        A finite number, or a string such as ``"l"``, ``"-m5*g*l"``, ``"0.5*k/m"``
        (monomials), ``"k*cos(a)^2"``, ``"l1 + l2*sin(b)"`` (expressions).

    Returns
    -------
    Monomial or Expression
        A :class:`Monomial` for numbers, for what the monomial grammar accepts (parsed
        exactly as before expressions existed) and for an expression that reduces to one;
        otherwise an :class:`Expression`.

    Raises
    ------
    ValueError
        The value is not a finite number nor an expression of the grammar (see the
        module docstring), or a part made of numbers only is not finite.
    """
    if isinstance(value, bool):
        raise ValueError(f"expected a number or a parameter expression, found {value!r}")
    if isinstance(value, (int, float)):
        if not math.isfinite(value):
            raise ValueError(f"expected a finite number, found {value!r}")
        return Monomial(float(value))
    if not isinstance(value, str):
        raise ValueError(f"expected a number or a parameter expression, found {value!r}")
    try:
        mono = _parse_monomial(value)
        if not mono.names() & set(FUNCTIONS):
            return mono
    except ValueError:
        if not re.search(r"[-+()^]", value.strip().lstrip("+- ")):
            raise  # not an expression either: the monomial grammar's message says why
    return _parse_expression(value)


def _parse_monomial(value: str) -> Monomial:
    """Parse by the monomial grammar (the only one before expressions).

    The grammar: a sign, then numbers and names joined by ``*`` or ``/``.
    """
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


_EXPR_TOKEN = re.compile(rf"\s*(?:(?P<num>{_NUMBER})|(?P<name>{_NAME})|(?P<op>[-+*/^()]))")


def _tokenize(text: str) -> list[tuple[str, str, int]]:
    """``(kind, text, position)`` tokens: ``num``, ``name``, ``op``, then ``end``."""
    tokens, pos = [], 0
    while pos < len(text):
        if text[pos:].strip() == "":
            break
        m = _EXPR_TOKEN.match(text, pos)
        if not m:
            bad = text[pos:].lstrip()[:20]
            raise ValueError(f"cannot parse coefficient {text!r} at {bad!r}: expected a number, a "
                             f"parameter name, + - * / ^ ( ) or one of {', '.join(FUNCTIONS)}")
        kind = m.lastgroup or "op"
        tokens.append((kind, m.group(kind), m.start(kind)))
        pos = m.end()
    tokens.append(("end", "", len(text)))
    return tokens


class _Parser:
    """Recursive descent over the tokens of one coefficient (see the module grammar)."""

    def __init__(self, text: str) -> None:
        self.text, self.tokens, self.i, self.depth = text, _tokenize(text), 0, 0

    def fail(self, what: str) -> ValueError:
        kind, tok, pos = self.tokens[self.i]
        at = "the end" if kind == "end" else f"{tok!r} (character {pos + 1})"
        return ValueError(f"cannot parse coefficient {self.text!r} at {at}: {what}")

    def peek(self) -> tuple[str, str, int]:
        return self.tokens[self.i]

    def take(self, op: str) -> bool:
        kind, tok, _ = self.peek()
        if kind == "op" and tok == op:
            self.i += 1
            return True
        return False

    def nest(self) -> None:
        self.depth += 1
        if self.depth > MAX_DEPTH:
            raise self.fail(f"nested deeper than {MAX_DEPTH} levels")

    def parse(self) -> _Node:
        node = self.expr()
        if self.peek()[0] != "end":
            raise self.fail("expected an operator (+ - * / ^) or the end")
        return node

    def expr(self) -> _Node:
        return self.chain("+-", self.term)

    def term(self) -> _Node:
        return self.chain("*/", self.unary)

    def chain(self, ops: str, operand: Callable[[], _Node]) -> _Node:
        """Parse ``operand (op operand)*`` for ``op`` in ``ops``, left-associative."""
        node = operand()
        while op := next((o for o in ops if self.take(o)), None):
            right = operand()
            if op == "/" and isinstance(right, _Num) and right.value == 0:
                raise ValueError(f"coefficient {self.text!r} divides by zero")
            node = _fold(_Bin(op, node, right), self.text)
        return node

    def unary(self) -> _Node:
        if self.take("+"):
            self.nest()
            node = self.unary()
        elif self.take("-"):
            self.nest()
            node = _fold(_Neg(self.unary()), self.text)
        else:
            return self.power()
        self.depth -= 1
        return node

    def power(self) -> _Node:
        base = self.atom()
        if not self.take("^"):
            return base
        sign = -1.0 if self.take("-") else 1.0
        if sign > 0:
            self.take("+")
        kind, tok, _ = self.peek()
        if kind != "num":
            raise self.fail("the exponent after ^ must be a number")
        self.i += 1
        exponent = sign * float(tok)
        if not math.isfinite(exponent):
            raise ValueError(f"coefficient {self.text!r}: exponent {tok} is not a finite number")
        if self.peek()[:2] == ("op", "^"):
            raise self.fail("write a^(n*m) as one number exponent; ^ does not chain")
        return _fold(_Pow(base, exponent), self.text)

    def atom(self) -> _Node:
        kind, tok, _ = self.peek()
        if kind == "num":
            self.i += 1
            num = float(tok)
            if not math.isfinite(num):
                raise ValueError(f"coefficient {self.text!r}: {tok} is not a finite number")
            return _Num(num)
        if kind == "name":
            self.i += 1
            if self.peek()[:2] == ("op", "("):
                if tok not in FUNCTIONS:
                    self.i -= 1
                    raise self.fail(f"unknown function; the functions are {', '.join(FUNCTIONS)}")
                self.i += 1
                return _fold(_Call(tok, self.group()), self.text)
            if tok in FUNCTIONS:
                self.i -= 1
                raise self.fail(f"{tok} needs an argument in parentheses, {tok}(...)")
            return _Name(tok)
        if self.take("("):
            return self.group()
        raise self.fail("expected a number, a parameter name, a function or '('")

    def group(self) -> _Node:
        """Parse ``expr ")"``, after a ``(``."""
        self.nest()
        node = self.expr()
        if not self.take(")"):
            raise self.fail("expected ')'")
        self.depth -= 1
        return node


def _fold(node: _Neg | _Bin | _Pow | _Call, text: str) -> _Node:
    """Replace a node whose operands are numbers by its (finite) value."""
    parts = ([node.left, node.right] if isinstance(node, _Bin)
             else [node.base] if isinstance(node, _Pow) else [node.arg])
    if not all(isinstance(p, _Num) for p in parts):
        return node
    if isinstance(node, _Bin) and node.op == "/" and isinstance(node.right, _Num) and node.right.value == 0:
        raise ValueError(f"coefficient {text!r} divides by zero")
    with np.errstate(all="ignore"):
        value = float(_evaluate(node, {}))
    if not math.isfinite(value):
        raise ValueError(f"coefficient {text!r}: {_text(node)} is not a finite number")
    return _Num(value)


def _monomial(node: _Node) -> Monomial | None:
    """Reduce ``node`` to a :class:`Monomial`, or None.

    It reduces if it is a product, quotient or whole-number power of numbers and names.
    """
    if isinstance(node, _Num):
        return Monomial(node.value)
    if isinstance(node, _Name):
        return Monomial(1.0, {node.name: 1})
    if isinstance(node, _Neg):
        m = _monomial(node.arg)
        return None if m is None else Monomial(-1.0) * m
    if isinstance(node, _Pow):
        m = _monomial(node.base)
        e = node.exponent
        if m is None or e != int(e) or m.const == 0 and e < 0:
            return None
        const = m.const ** int(e)
        if not math.isfinite(const):
            return None
        return Monomial(const, {k: v * int(e) for k, v in m.powers.items() if v * int(e)})
    if isinstance(node, _Bin) and node.op in "*/":
        a, b = _monomial(node.left), _monomial(node.right)
        if a is None or b is None or node.op == "/" and b.const == 0:
            return None
        if node.op == "/":
            b = Monomial(1.0 / b.const, {k: -v for k, v in b.powers.items()})
        return a * b
    return None


def _parse_expression(value: str) -> Coefficient:
    if len(value) > MAX_CHARS:
        raise ValueError(f"coefficient expression of {len(value)} characters; at most {MAX_CHARS}")
    root = _Parser(value).parse()
    mono = _monomial(root)
    if mono is not None:
        return mono
    return Expression(root, _text(root))
