"""The one ``extends:`` resolver, shared by model, experiment and sweep files.

A file may name a base with ``extends:``: a path (relative to the extending file, never
to the working directory) or a bare name looked up in ``configs/<kind>/``. The resolver
reads the chain from the file to its root base, refuses cycles and bad names with the
file, field and line, and hands the chain to a kind-specific merge rule.
"""

from __future__ import annotations

import copy
from collections.abc import Callable
from pathlib import Path
from typing import Any

from seatopt.config import paths
from seatopt.config.yamlio import FileLines, load_yaml
from seatopt.errors import SeatoptError
from seatopt.io import file_problem


def read_chain(path: str | Path, kind: str, error: type[SeatoptError],
               what: str) -> list[tuple[Path, dict[str, Any], FileLines]]:
    """Files of an ``extends`` chain, root base first, each ``(path, mapping, lines)``.

    Parameters
    ----------
    path : str or Path
        The extending file.
    kind : str
        The config folder bare names are looked up in (``"models"``, ``"experiments"``).
    error : type
        The :class:`~seatopt.errors.SeatoptError` subclass to raise.
    what : str
        What a file of this kind is called in messages (``"model"``, ``"experiment"``).

    Returns
    -------
    list of (Path, dict, dict)
        Each file's resolved path, its mapping (``extends`` removed) and its field lines.
    """
    chain: list[tuple[Path, dict[str, Any], FileLines]] = []
    seen: list[Path] = []
    problem = file_problem(Path(path), allow=("missing",))  # missing: load_yaml's message
    if problem:
        raise error(f"the file {problem}", file=path, expected="a YAML file")
    try:
        current: Path | None = Path(path).resolve()
    except (OSError, RuntimeError, ValueError) as exc:  # a symlink loop (RuntimeError in 3.11), NUL
        raise error(f"cannot open the file ({' '.join(str(exc).split())[:80]})", file=path) from None
    while current is not None:
        if current in seen:
            cycle = " -> ".join(p.name for p in [*seen, current])
            raise error(f"'extends' forms a cycle: {cycle}", file=seen[-1], field="extends")
        seen.append(current)
        data, lines = load_yaml(current)
        if not isinstance(data, dict):
            a = "an" if what[0] in "aeiou" else "a"
            raise error(f"{a} {what} file must be a YAML mapping", file=current,
                        expected="a mapping", found=type(data).__name__)
        base = data.pop("extends", None)
        chain.append((current, data, lines))
        current = None if base is None else _base_path(base, chain[-1][0], lines, kind, error, what)
    return chain[::-1]


def _base_path(base: Any, file: Path, lines: FileLines, kind: str, error: type[SeatoptError],
               what: str) -> Path:
    where: dict[str, Any] = {"file": file, "field": "extends", "line": lines.get(("extends",))}
    a = "an" if what[0] in "aeiou" else "a"
    if not isinstance(base, str) or not base:
        raise error(f"'extends' names {a} {what} file", **where,
                    expected=f"{a} {what} name or a path relative to this file", found=repr(base))
    if paths.looks_like_path(base):
        candidate = file.parent / base
        problem = file_problem(candidate)
        if problem:
            raise error(f"the file it extends {problem}: {candidate}", **where,
                        expected=f"{a} {what} file (path relative to this file)")
        return candidate.resolve()
    try:
        return paths.resolve(base, kind).resolve()
    except SeatoptError as exc:
        raise error(exc.message, **where, expected=exc.expected) from None


def resolve(path: str | Path, kind: str, error: type[SeatoptError], what: str,
            merge: Callable[[dict, dict, Path, FileLines], dict]) -> tuple[dict, list]:
    """Read ``path``'s chain and fold it with ``merge(base, patch, file, lines)``.

    Returns the merged mapping and the chain (see :func:`read_chain`).
    """
    chain = read_chain(path, kind, error, what)
    merged: dict = {}
    for file, data, lines in chain:
        merged = merge(merged, data, file, lines)
    return merged, chain


# --------------------------------------------------------------------------- removing entries

def at_path(mapping: dict, path: tuple[str, ...]) -> Any:
    """Return the value at ``path`` in nested mappings, None where a step is missing."""
    node: Any = mapping
    for key in path:
        node = node.get(key) if isinstance(node, dict) else None
    return node


def remove_entries(base: dict, remove: Any, sections: dict[str, tuple[str, ...]], file: Path,
                   lines: FileLines, error: type[SeatoptError], what: str, *,
                   written: dict | None = None, hints: dict[str, str] | None = None) -> dict:
    """Return ``base`` without the inherited entries an extending file's ``remove:`` names.

    ``remove`` maps a section (a key of ``sections``, e.g. ``constraints`` or
    ``objective.report``) to a list of entry names. Every name must be an entry of the
    base's section, and the extending file (``written``) must not also write it: a name
    that is not there, or an entry both removed and written, is an error naming the file,
    the field ``remove.<section>.<i>`` and its line.

    Parameters
    ----------
    base : dict
        The merged base (the chain so far), as written; not changed.
    remove : object
        The extending file's ``remove:`` value, as parsed.
    sections : dict
        Section name as written under ``remove:`` -> its path in the mapping
        (``"occupants": ("occupants", "members")``).
    file, lines : Path, dict
        The extending file and its field lines.
    error : type
        The :class:`~seatopt.errors.SeatoptError` subclass to raise.
    what : str
        What a file of this kind is called in messages (``"experiment"``).
    written : dict, optional
        The extending file's own mapping (without ``remove``), to refuse an entry it both
        removes and writes.
    hints : dict, optional
        Section -> text appended to the message when a name is missing (why it may be).

    Returns
    -------
    dict
        A deep copy of ``base`` without the named entries.
    """
    example = f"e.g. remove: {{{next(iter(sections))}: [name, ...]}}"
    if not isinstance(remove, dict) or not remove:
        raise error("'remove' maps a section to the names of the inherited entries to delete",
                    file=file, field="remove", line=lines.get(("remove",)), expected=example,
                    found=repr(remove) if not isinstance(remove, dict) else "{}")
    out = copy.deepcopy(base)
    for section, names in remove.items():
        where: dict[str, Any] = {"file": file, "field": f"remove.{section}",
                                 "line": lines.get(("remove", section))}
        if section not in sections:
            raise error(f"cannot remove entries of {section!r}", **where,
                        expected=f"one of {', '.join(sections)}")
        if not isinstance(names, list) or not names or not all(isinstance(n, str) for n in names):
            raise error("not a list of entry names", **where,
                        expected=f"e.g. {section}: [name, ...]", found=repr(names))
        path = sections[section]
        entries = at_path(out, path)
        have = list(entries) if isinstance(entries, dict) else []
        mine = at_path(written or {}, path)
        for i, name in enumerate(names):
            at: dict[str, Any] = {"file": file, "field": f"remove.{section}.{i}",
                                  "line": lines.get(("remove", section, i)) or where["line"]}
            if name not in have:
                known = ", ".join(have) if have else "none"
                hint = (hints or {}).get(section, "")
                raise error(f"cannot remove {name!r}: the base {what} has no such entry in "
                            f"{section} (it has: {known}){'; ' + hint if hint else ''}", **at)
            if isinstance(mine, dict) and name in mine:
                raise error(f"{name!r} is both removed and written in {section} by this file; "
                            "to replace an inherited entry, write it without removing it", **at)
            del entries[name]
    return out


def refuse_empty(base: dict, patch: dict, file: Path, lines: FileLines, error: type[SeatoptError],
                 sections: dict[str, tuple[str, ...]], loc: tuple = ()) -> None:
    """Refuse what an extending file writes that would silently change nothing.

    An extending file merges into its base, so an empty mapping (``constraints: {}``) over
    a base mapping that has entries keeps them all; and ``null`` over such a section
    does not remove its entries either. Either is an error that names the field and its
    line and says how to drop inherited entries (``remove:``, for ``sections``).

    Parameters
    ----------
    base, patch : dict
        The merged base and the extending file's mapping (as written).
    file, lines : Path, dict
        The extending file and its field lines.
    error : type
        The :class:`~seatopt.errors.SeatoptError` subclass to raise.
    sections : dict
        The sections ``remove:`` can delete entries of: name -> path (as for
        :func:`remove_entries`).
    """
    for key, value in patch.items():
        here = (*loc, key)
        inherited = base.get(key) if isinstance(base, dict) else None
        if isinstance(value, dict) and value and isinstance(inherited, dict):
            refuse_empty(inherited, value, file, lines, error, sections, here)
            continue
        if not isinstance(inherited, dict) or not inherited:
            continue
        removable = next((s for s, p in sections.items() if p[:len(here)] == here), None)
        if value != {} and (value is not None or removable is None):
            continue
        entries = at_path(inherited, sections[removable][len(here):]) if removable else None
        names = list(entries) if isinstance(entries, dict) and entries else []
        parent = next((s for s, p in sections.items() if p == here[:-1]), None)
        if names:
            how = f"to drop inherited entries write remove: {{{removable}: [{_few(names)}]}}"
        elif parent is not None:
            names = list(inherited)
            how = f"to drop this entry write remove: {{{parent}: [{here[-1]}]}}"
        else:
            names = list(inherited)
            how = "to change inherited fields, write them with their new values"
        said = ("an empty mapping here keeps everything the base has" if value == {} else
                "null is not how inherited entries are removed")
        raise error(f"{said} ({_few(names)}): an extending file merges into its base; {how}",
                    file=file, field=".".join(map(str, here)), line=lines.get(here))


def _few(names: list) -> str:
    return ", ".join(map(str, names[:4])) + (", ..." if len(names) > 4 else "")
