"""Safe YAML reading that remembers where each field was written.

Only a ``yaml.SafeLoader`` is used: no tag can construct a Python object. Scalars are
resolved by the YAML 1.2 core schema (``1e-7`` and ``1.6e5`` are numbers, ``yes`` and
``on`` are text, ``010`` is ten), not PyYAML's YAML 1.1 rules. Duplicate keys, which
PyYAML silently overwrites, are an error, and so is what a hostile or broken file can
hold: anchors and aliases, keys that are not text, tags beyond the core ones, control
characters, nesting deeper than :data:`MAX_DEPTH`, files larger than the limit
``yaml_bytes`` (:mod:`seatopt.config.limits`), and paths that are not regular files
(FIFOs, devices, symlink loops).
"""

from __future__ import annotations

import copy
import os
import re
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from seatopt.config import limits
from seatopt.errors import ConfigError
from seatopt.io import file_problem

MAX_DEPTH = 32  # the schema needs 5 levels; a deeper document is an error, not a recursion
_CORE = "tag:yaml.org,2002:"
_ALLOWED_TAGS = {_CORE + t for t in ("str", "int", "float", "bool", "null", "map", "seq")}
# Control characters YAML forbids or no config needs (tab, LF and CR are allowed).
_CONTROL = re.compile("[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x84\x86-\x9f\ufffe\uffff]")


class Loader(yaml.SafeLoader):
    """``SafeLoader`` with the YAML 1.2 core schema's implicit types and a nesting limit.

    The limit is checked while composing (PyYAML's composer recurses once per level).
    """

    yaml_implicit_resolvers: dict = {}
    file = "<string>"
    _depth = 0

    def compose_node(self, parent: yaml.Node | None, index: Any) -> yaml.Node | None:
        """Compose one node, refusing one nested deeper than :data:`MAX_DEPTH`."""
        self._depth += 1
        try:
            if self._depth > MAX_DEPTH + 1:
                line = self.peek_event().start_mark.line + 1
                raise ConfigError(f"the document is nested deeper than {MAX_DEPTH} levels",
                                  file=self.file, line=line)
            return super().compose_node(parent, index)
        finally:
            self._depth -= 1


def _construct_int(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> int:
    text = loader.construct_scalar(node)
    sign = -1 if text.startswith("-") else 1
    body = text.lstrip("+-")
    if len(body) > 40:  # also keeps clear of Python's 4300-digit conversion limit
        raise yaml.constructor.ConstructorError(None, None, f"integer with {len(body)} digits is too "
                                                "large", node.start_mark)
    try:
        return sign * int(body, {"0o": 8, "0x": 16}.get(body[:2], 10))  # int() takes the prefix
    except ValueError:  # an explicit !!int on other text
        raise yaml.constructor.ConstructorError(None, None, f"{text!r} is not an integer",
                                                node.start_mark) from None


def _construct_float(loader: yaml.SafeLoader, node: yaml.ScalarNode) -> float:
    text = loader.construct_scalar(node).lower()
    if text.lstrip("+-") == ".inf":
        return float("-inf") if text.startswith("-") else float("inf")
    if text == ".nan":
        return float("nan")
    try:
        return float(text)
    except ValueError:  # an explicit !!float on other text
        raise yaml.constructor.ConstructorError(None, None, f"{text!r} is not a number",
                                                node.start_mark) from None


for _tag, _pattern, _first in (
    ("bool", r"^(?:true|True|TRUE|false|False|FALSE)$", "tTfF"),
    ("null", r"^(?:~|null|Null|NULL|)$", ["~", "n", "N", ""]),
    ("int", r"^(?:[-+]?[0-9]+|0o[0-7]+|0x[0-9a-fA-F]+)$", "-+0123456789"),
    ("float", r"^(?:[-+]?(?:\.[0-9]+|[0-9]+(?:\.[0-9]*)?)(?:[eE][-+]?[0-9]+)?"
              r"|[-+]?\.(?:inf|Inf|INF)|\.nan|\.NaN|\.NAN)$", "-+0123456789."),
):
    Loader.add_implicit_resolver(_CORE + _tag, re.compile(_pattern), list(_first))
Loader.add_constructor(_CORE + "int", _construct_int)
Loader.add_constructor(_CORE + "float", _construct_float)


class Dumper(yaml.SafeDumper):
    """``SafeDumper`` that quotes every string :class:`Loader` would read as another type.

    Such strings are ``1e5``, or a hexadecimal hash of digits and one ``e``.
    """

    yaml_implicit_resolvers = Loader.yaml_implicit_resolvers


def dump_yaml(obj: Any) -> str:
    """YAML text that :func:`parse_yaml` reads back as ``obj``."""
    return yaml.dump(obj, Dumper=Dumper, sort_keys=True)


# field path (a tuple of keys and indices) -> the 1-based line of the one file that wrote it
FileLines = dict[tuple, int]
# field path -> a line, or (file, line) where a merged document (``extends``) took fields
# from several files and for an override (line None: it was written on no line)
Lines = Mapping[tuple, int | tuple[str | None, int | None]]


def _index_lines(node: yaml.Node, path: tuple, lines: FileLines, file: str,
                 visited: set | None = None) -> None:
    visited = set() if visited is None else visited
    field = ".".join(map(str, path)) or None
    if len(path) > MAX_DEPTH:
        raise ConfigError(f"the document is nested deeper than {MAX_DEPTH} levels", file=file,
                          field=None, line=node.start_mark.line + 1)
    if node.tag not in _ALLOWED_TAGS:
        raise ConfigError(f"the YAML tag {node.tag!r} is not supported", file=file, field=field,
                          line=node.start_mark.line + 1,
                          expected="plain text, numbers, true/false, null, lists and mappings")
    if id(node) in visited:
        # An alias: refusing it keeps reading linear (no "billion laughs" expansion);
        # seatopt's own reuse mechanism is `extends`.
        raise ConfigError("YAML anchors and aliases (&name / *name) are not supported; use 'extends'",
                          file=file, field=field, line=node.start_mark.line + 1)
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        visited.add(id(node))
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for knode, vnode in node.value:
            line = knode.start_mark.line + 1
            if not isinstance(knode, yaml.ScalarNode) or knode.tag != _CORE + "str":
                shown = knode.value if isinstance(knode, yaml.ScalarNode) else knode.id
                raise ConfigError("a key must be plain text", file=file, field=field, line=line,
                                  expected="a name (quote it if it looks like a number)",
                                  found=repr(shown)[:40])
            key = knode.value
            if key in seen:
                raise ConfigError(
                    f"duplicate key {key!r} (first written on line {seen[key]})",
                    file=file,
                    field=".".join(map(str, path + (key,))),
                    line=line,
                )
            seen[key] = line
            lines[path + (key,)] = line
            _index_lines(vnode, path + (key,), lines, file, visited)
    elif isinstance(node, yaml.SequenceNode):
        for i, item in enumerate(node.value):
            lines[path + (i,)] = item.start_mark.line + 1
            _index_lines(item, path + (i,), lines, file, visited)


def load_yaml(path: str | Path) -> tuple[Any, FileLines]:
    """Read a YAML file safely.

    Parameters
    ----------
    path : str or Path
        The file.

    Returns
    -------
    data : Any
        The document, built from plain YAML types only.
    lines : dict
        Field path (a tuple of keys and indices) to 1-based line number.

    Raises
    ------
    ConfigError
        The path is missing, a directory, unreadable, empty, not valid YAML, or has
        duplicate keys.
    """
    p = Path(path)
    return parse_yaml(read_text(p, "a YAML file"), p)


def read_text(p: Path, what: str) -> str:
    """Read the UTF-8 text of a regular file of at most ``limits.get("yaml_bytes")`` bytes.

    Refused without opening: a missing path, a symlink loop, a directory, a FIFO, a
    device or a socket (opening a FIFO would block; a device can be endless).
    """
    if problem := file_problem(p):
        raise ConfigError(f"the file {problem}", file=p, expected=what)
    st = os.stat(p)
    cap = limits.get("yaml_bytes")
    if st.st_size > cap:
        raise ConfigError(f"the file is too large ({st.st_size} bytes; the limit is {cap}, "
                          f"lift it with {limits.env('yaml_bytes')}=N)", file=p)
    try:
        with open(p, "rb") as fh:
            data = fh.read(cap + 1)
    except OSError as exc:
        raise ConfigError(f"cannot read the file ({exc.strerror})", file=p) from None
    if len(data) > cap:  # it grew, or stat did not tell (a /proc file)
        raise ConfigError(f"the file is too large (the limit is {cap} bytes, lift it with "
                          f"{limits.env('yaml_bytes')}=N)", file=p)
    try:
        return data.decode("utf-8")
    except UnicodeDecodeError as exc:
        line = data[:exc.start].count(b"\n") + 1
        raise ConfigError(f"the file is not UTF-8 text (byte 0x{data[exc.start]:02x})", file=p,
                          line=line) from None


# Parsed documents by (text, file name): a study loads the same experiment and model
# files many times (97 parses for `make table11` before this cache). Callers get deep
# copies, so they may change what they get.
_PARSED: dict[tuple[str, str], tuple[Any, FileLines]] = {}


def parse_yaml(text: str, file: str | Path = "<string>") -> tuple[Any, FileLines]:
    """Parse YAML text; see :func:`load_yaml`."""
    key = (text, str(file))
    if key not in _PARSED:
        if len(_PARSED) >= 256:
            _PARSED.pop(next(iter(_PARSED)))
        _PARSED[key] = _parse(text, file)
    return copy.deepcopy(_PARSED[key])


def _parse(text: str, file: str | Path) -> tuple[Any, FileLines]:
    bad = _CONTROL.search(text)
    if bad:
        raise ConfigError(f"control character U+{ord(bad.group()):04X} in the text", file=file,
                          line=text.count("\n", 0, bad.start()) + 1,
                          expected="printable text (tab, newline allowed)")
    loader = Loader(text)
    loader.file = str(file)
    try:
        node = loader.get_single_node()
        if node is None:
            raise ConfigError("the file is empty", file=file, expected="a YAML mapping")
        lines: FileLines = {}
        _index_lines(node, (), lines, str(file))
        data = loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or exc.context or "invalid YAML"
        raise ConfigError(f"YAML syntax error: {' '.join(str(problem).split())}", file=file,
                          line=line) from None
    except yaml.YAMLError as exc:
        text = " ".join(str(exc).split())
        raise ConfigError(f"YAML error: {text[:200]}", file=file) from None
    except RecursionError:  # nesting deep enough to exhaust the parser's recursion
        raise ConfigError(f"the document is nested deeper than {MAX_DEPTH} levels", file=file) from None
    finally:
        loader.dispose()
    return data, lines


def line_of(lines: Lines, loc: tuple) -> int | None:
    """Return the line of the longest prefix of ``loc`` that the file wrote."""
    hit = locate(lines, loc)
    return hit[1] if hit else None


def locate(lines: Lines, loc: tuple) -> tuple[str | None, int | None] | None:
    """Find ``(file, line)`` of the longest prefix of ``loc`` in ``lines``.

    ``lines`` maps field paths to a line number, or to ``(file, line)`` where a merged
    document (``extends``) took fields from several files; ``file`` is None for the former.
    """
    for n in range(len(loc), -1, -1):
        hit = lines.get(tuple(loc[:n]))
        if hit is not None:
            return hit if isinstance(hit, tuple) else (None, hit)
    return None


def tag_lines(lines: Mapping[tuple, int], file: str | Path) -> dict[tuple, tuple[str | None, int | None]]:
    """Tag each entry of one file's ``lines`` with its file, for merging documents."""
    return {k: (str(file), v) for k, v in lines.items()}
