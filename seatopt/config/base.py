"""The base of every config schema: strict models, located errors, and :func:`validate`.

:func:`validate` turns a pydantic error into a :class:`~seatopt.errors.SeatoptError`
naming the file, the field and the line.
"""

from __future__ import annotations

import json
import re
import typing
from pathlib import Path
from typing import Any

import pydantic
from pydantic import BaseModel, ConfigDict

from seatopt.config.expr import NAME_RE
from seatopt.config.yamlio import Lines, locate
from seatopt.errors import ConfigError, SeatoptError


def folder_name(v: str) -> str:
    """Check a name that is also a folder name: letters, digits, ``_``, ``-`` and ``.``."""
    if not re.fullmatch(r"[A-Za-z0-9][A-Za-z0-9_.-]*", v):
        raise ValueError("name must be letters, digits, '_', '-' or '.', as it names a folder")
    return v


class Strict(BaseModel):
    """Base for every schema class: unknown keys are errors, no silent coercion."""

    model_config = ConfigDict(extra="forbid", frozen=True, allow_inf_nan=False)


class LocatedError(ValueError):
    """A validation error raised by a model-level check, with the field path it is about.

    Parameters
    ----------
    loc : tuple
        The field path, relative to the model that raises it.
    message : str
        What is wrong.
    found : str, optional
        The value found there.
    """

    def __init__(self, loc: tuple, message: str, found: str | None = None) -> None:
        super().__init__(message)
        self.loc = loc
        self.found = found


def _check_name(name: str, what: str) -> str:
    if not NAME_RE.match(name):
        raise ValueError(f"{what} name {name!r} must be a letter or _ followed by letters, digits or _")
    return name


def _loc_text(loc: tuple) -> str:
    return ".".join(str(p) for p in loc if not (isinstance(p, str) and p.startswith("function-")))


def validate(
    cls: type[BaseModel],
    data: Any,
    *,
    file: str | Path | None,
    lines: Lines | None = None,
    error: type[SeatoptError] = ConfigError,
    context: dict | None = None,
) -> Any:
    """Validate ``data`` against ``cls``, raising a located :class:`SeatoptError`.

    Only the first error is reported, with its field path and line; the others are
    counted, since one fix often clears several.

    Parameters
    ----------
    cls : type of BaseModel
        The schema class.
    data : Any
        The file's content, as read.
    file : str or Path or None
        The file, for the error.
    lines : Lines, optional
        Where each field path was written (:func:`~seatopt.config.yamlio.load_yaml`).
    error : type of SeatoptError
        The error to raise.
    context : dict, optional
        pydantic's validation context.

    Returns
    -------
    BaseModel
        The validated instance of ``cls``.

    Raises
    ------
    SeatoptError
        Of type ``error``: the first error, with its file, field and line.
    """
    if not isinstance(data, dict):
        raise error(
            "the file must hold a YAML mapping of keys to values",
            file=file,
            expected="a mapping",
            found=type(data).__name__,
        )
    try:
        # Strict validation of the JSON form: numbers must be numbers and integers integers
        # (no silent "50" -> 50), while strings may still name enum members and YAML lists
        # fill tuples, as they would in a JSON document.
        text = json.dumps(data, default=str, allow_nan=True)
        return cls.model_validate_json(text, strict=True, context=context)
    except pydantic.ValidationError as exc:
        loc, msg, found = first_error(exc, cls)
        where = locate(lines or {}, loc)
        raise error(
            msg,
            file=(where[0] or file) if where else file,
            field=_loc_text(loc) or None,
            line=where[1] if where else None,
            found=found,
        ) from None


def validate_located(cls: type[BaseModel], data: Any) -> Any:
    """Validate ``data`` strictly in its JSON form, inside a schema that locates the error.

    For a part validated on its own (an input kind, the objective's shorthand): the first
    error is raised as a :class:`LocatedError` at its field, relative to ``data``
    (:func:`first_error`), for the enclosing :func:`validate` to place in the file.
    """
    try:
        return cls.model_validate_json(json.dumps(data, allow_nan=True), strict=True)
    except pydantic.ValidationError as exc:
        raise LocatedError(*first_error(exc, cls)) from None


def first_error(exc: pydantic.ValidationError, cls: type[BaseModel]) -> tuple[tuple, str, str | None]:
    """Word a validation error's first error as a YAML file's reader would.

    Parameters
    ----------
    exc : pydantic.ValidationError
        The error.
    cls : type of BaseModel
        The schema class that raised it.

    Returns
    -------
    tuple of (tuple, str, str or None)
        The field path, the message (counting the other errors), and the value found.
    """
    errs = exc.errors(include_url=False)
    first = errs[0]
    loc = tuple(p for p in first["loc"] if p != "__root__")
    # Strip pydantic's union/tag markers from the path shown to the user.
    loc = tuple(p for p in loc if not (isinstance(p, str) and ("[" in p or p in
                ("float", "str", "int", "constrained-str", "function-after"))))
    msg = first["msg"].removeprefix("Value error, ")
    # pydantic's JSON-mode wording, in YAML terms
    msg = msg.replace("an object", "a mapping (key: value)").replace("a valid array", "a list")
    raw, loc = loc, _walk(cls, loc)[0]
    typ = first["type"]
    located = first.get("ctx", {}).get("error")
    found = None
    if isinstance(located, LocatedError):  # a model-level check that knows its field
        loc, msg, typ, found = loc + located.loc, str(located), "located", located.found
    if typ == "extra_forbidden":
        msg = "unknown key (misspelled?)"
        allowed = _allowed_keys(cls, raw[:-1])
        if allowed:
            msg += f"; allowed here: {', '.join(allowed)}"
    elif typ == "missing":
        msg = "required key is missing"
    if typ not in ("extra_forbidden", "missing", "located") and "input" in first:
        shown = repr(first["input"])
        found = shown if len(shown) < 80 else shown[:77] + "..."
    more = f" (and {len(errs) - 1} more error(s))" if len(errs) > 1 else ""
    return loc, msg + more, found if found and "found" not in msg else None


def _allowed_keys(cls: type[BaseModel], loc: tuple) -> list[str]:
    """Return the keys a schema class accepts at ``loc`` (best effort, for error messages)."""
    target = _walk(cls, loc)[1]
    if target is None:
        return []
    return sorted({*target.model_fields, *getattr(target, "ALSO_ACCEPTED", ())})


def _tagged(annotation: Any) -> dict[str, Any]:
    """Return the members of a tagged union (``Annotated[A, Tag("a")] | ...``) by tag, else {}."""
    return {m.tag: typing.get_args(a)[0] for a in typing.get_args(annotation)
            for m in getattr(a, "__metadata__", ()) if isinstance(m, pydantic.Tag)}


def _walk(cls: type[BaseModel], loc: tuple) -> tuple[tuple, Any]:
    """Walk ``loc`` through the schema from ``cls``.

    Returns ``loc`` without the tags pydantic puts after a tagged union's field, and the
    schema class at its end (None where it is not a schema class).
    """
    out: list = []
    target: Any = cls
    skip = False
    tags: dict[str, Any] = {}
    for part in loc:
        if part in tags:
            target, tags = tags[part], {}
            continue
        out.append(part)
        if skip or target is None:  # the key or index inside a dict or list field
            skip = False
            continue
        field = target.model_fields.get(part) if isinstance(part, str) else None
        if field is None:
            target = None
            continue
        tags = _tagged(field.annotation)
        target = None if tags else _inner(field.annotation)
        skip = _is_container(field.annotation)
        if not (isinstance(target, type) and issubclass(target, BaseModel)):
            target = None
    return tuple(out), target


def _is_container(annotation: Any) -> bool:
    origin = typing.get_origin(annotation)
    if origin in (dict, list, tuple):
        return True
    return any(_is_container(a) for a in typing.get_args(annotation) if a is not type(None))


def _inner(annotation: Any) -> Any:
    for a in reversed(typing.get_args(annotation)):
        inner = _inner(a)
        if isinstance(inner, type) and issubclass(inner, BaseModel):
            return inner
    return annotation
