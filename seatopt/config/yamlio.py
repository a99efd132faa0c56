"""Safe YAML reading that remembers where each field was written.

Only ``yaml.SafeLoader`` is used: no tag can construct a Python object. Duplicate keys,
which PyYAML silently overwrites, are an error.
"""

from __future__ import annotations

import copy
from pathlib import Path
from typing import Any

import yaml

from seatopt.errors import ConfigError

Lines = dict[tuple, int]


def _index_lines(node: yaml.Node, path: tuple, lines: Lines, file: str,
                 visited: set | None = None) -> None:
    visited = set() if visited is None else visited
    if id(node) in visited:
        # An alias: refusing it keeps reading linear (no "billion laughs" expansion);
        # seatopt's own reuse mechanism is `extends`.
        raise ConfigError("YAML anchors and aliases (&name / *name) are not supported; use 'extends'",
                          file=file, field=".".join(map(str, path)) or None,
                          line=node.start_mark.line + 1)
    if isinstance(node, (yaml.MappingNode, yaml.SequenceNode)):
        visited.add(id(node))
    lines.setdefault(path, node.start_mark.line + 1)
    if isinstance(node, yaml.MappingNode):
        seen: dict[Any, int] = {}
        for knode, vnode in node.value:
            key = knode.value
            line = knode.start_mark.line + 1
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


def load_yaml(path: str | Path) -> tuple[Any, Lines]:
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
    if not p.exists():
        raise ConfigError("no such file", file=p)
    if p.is_dir():
        raise ConfigError("is a directory", file=p, expected="a YAML file")
    try:
        text = p.read_text(encoding="utf-8")
    except (OSError, UnicodeDecodeError) as exc:
        raise ConfigError(f"cannot read the file ({exc})", file=p) from None
    return parse_yaml(text, p)


# Parsed documents by (text, file name): a study loads the same experiment and model
# files many times (97 parses for `make table11` before this cache). Callers get deep
# copies, so they may change what they get.
_PARSED: dict[tuple[str, str], tuple[Any, Lines]] = {}


def parse_yaml(text: str, file: str | Path = "<string>") -> tuple[Any, Lines]:
    """Parse YAML text; see :func:`load_yaml`."""
    key = (text, str(file))
    if key not in _PARSED:
        if len(_PARSED) >= 256:
            _PARSED.pop(next(iter(_PARSED)))
        _PARSED[key] = _parse(text, file)
    return copy.deepcopy(_PARSED[key])


def _parse(text: str, file: str | Path) -> tuple[Any, Lines]:
    loader = yaml.SafeLoader(text)
    try:
        node = loader.get_single_node()
        if node is None:
            raise ConfigError("the file is empty", file=file, expected="a YAML mapping")
        lines: Lines = {}
        _index_lines(node, (), lines, str(file))
        data = loader.construct_document(node)
    except yaml.MarkedYAMLError as exc:
        mark = exc.problem_mark or exc.context_mark
        line = mark.line + 1 if mark is not None else None
        problem = exc.problem or exc.context or "invalid YAML"
        raise ConfigError(f"YAML syntax error: {problem}", file=file, line=line) from None
    except yaml.YAMLError as exc:
        raise ConfigError(f"YAML error: {exc}", file=file) from None
    finally:
        loader.dispose()
    return data, lines


def line_of(lines: Lines, loc: tuple) -> int | None:
    """The line of the longest prefix of ``loc`` that the file wrote."""
    hit = locate(lines, loc)
    return hit[1] if hit else None


def locate(lines: dict, loc: tuple) -> tuple[str | None, int] | None:
    """``(file, line)`` of the longest prefix of ``loc`` found in ``lines``.

    ``lines`` maps field paths to a line number, or to ``(file, line)`` where a merged
    document (``extends``) took fields from several files; ``file`` is None for the former.
    """
    for n in range(len(loc), -1, -1):
        hit = lines.get(tuple(loc[:n]))
        if hit is not None:
            return hit if isinstance(hit, tuple) else (None, hit)
    return None


def tag_lines(lines: Lines, file: str | Path) -> dict:
    """``lines`` with each entry tagged by its file, for merging documents."""
    return {k: (str(file), v) for k, v in lines.items()}
