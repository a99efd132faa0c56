"""Reading stored run folders back, when they may be damaged.

A run folder found on disk (``collect``, ``pareto``'s weighted-sum optima, ``load_run``)
may have been damaged or replaced by anything: a ``run.json`` that is not JSON, or a FIFO
or a link to a device; an ``optima.parquet`` of random bytes, empty, without the columns
a run writes, or of 10^8 rows. These readers turn each into one
:class:`~seatopt.errors.ConfigError` that names the file, never open a FIFO or device
(the file type is checked first), bound the size read (``yaml_bytes`` for a record,
``table_rows`` for a table: :mod:`seatopt.config.limits`), and :func:`find_folders`
walks a tree without recursion.
"""

from __future__ import annotations

import json
import os
from collections.abc import Iterable, Sequence
from pathlib import Path
from typing import Any

import pandas as pd

from seatopt.config import limits
from seatopt.config.yamlio import read_text
from seatopt.errors import ConfigError
from seatopt.io import file_problem, read_metadata, read_parquet

__all__ = ["find_folders", "read_record", "read_table"]


def read_record(path: str | Path, keys: Iterable[str] = ("config",)) -> dict[str, Any]:
    """Read a run's JSON record (``run.json``, ``pareto.json``) as a mapping.

    Parameters
    ----------
    path : str or Path
        The record.
    keys : iterable of str
        Keys it must hold, each a mapping (``config``).

    Returns
    -------
    dict
        The record.

    Raises
    ------
    ConfigError
        Not a regular file (a FIFO or device is not opened), too large, not UTF-8 JSON,
        not a mapping, or a key missing.
    """
    path = Path(path)
    text = read_text(path, "a run record (JSON)")
    try:
        info = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ConfigError(f"not JSON ({exc.msg})", file=path, line=exc.lineno,
                          expected="the run record seatopt wrote") from None
    if not isinstance(info, dict):
        raise ConfigError("not a JSON mapping", file=path, expected="the run record seatopt wrote",
                          found=type(info).__name__)
    for key in keys:
        if not isinstance(info.get(key), dict):
            raise ConfigError(f"no '{key}' mapping", file=path, field=key,
                              expected="the run record seatopt wrote")
    return info


def read_table(path: str | Path, columns: Iterable[str] = (), *, min_rows: int = 1,
               limit: bool = True) -> pd.DataFrame:
    """Read a stored Parquet table, its units in ``attrs["units"]``.

    Parameters
    ----------
    path : str or Path
        The Parquet file.
    columns : iterable of str
        Columns it must have.
    min_rows : int
        The fewest rows it may hold.
    limit : bool
        Bound its rows by the ``table_rows`` limit (False: a run's own tables, read back by
        :func:`~seatopt.run.result.load_run`).

    Returns
    -------
    DataFrame
        The table.

    Raises
    ------
    ConfigError
        Missing, not a regular file, not Parquet, a page whose checksum does not match
        its bytes (:func:`~seatopt.io.read_parquet`), more rows than ``table_rows``
        allows (checked in its metadata, before reading; with ``limit``), fewer than
        ``min_rows``, or a column missing.
    """
    import pyarrow as pa
    import pyarrow.parquet as pq

    path = Path(path)
    if problem := file_problem(path):
        raise ConfigError(f"the table {problem}", file=path, expected="the Parquet table seatopt wrote")
    try:  # the ConfigErrors raised inside are neither OSError nor ArrowException
        meta = pq.ParquetFile(path).metadata  # the footer alone: checked before reading
        rows, names = int(meta.num_rows), set(meta.schema.names)
        if limit and rows > limits.get("table_rows"):
            raise ConfigError(limits.message("table_rows", rows), file=path)
        if rows < min_rows:
            raise ConfigError(f"holds {rows} row(s)", file=path, expected=f"at least {min_rows}")
        missing = [c for c in columns if c not in names]
        if missing:
            raise ConfigError(f"has no column {', '.join(missing)}", file=path,
                              expected="the table seatopt wrote")
        df = read_parquet(path)  # a stored table, its pages' checksums verified
        df.attrs["units"] = read_metadata(path).get("units", {})
    except (OSError, pa.ArrowException) as exc:
        raise ConfigError(f"not a readable Parquet file ({' '.join(str(exc).split())[:120]})",
                          file=path, expected="the table seatopt wrote") from None
    return df


def find_folders(dirs: Sequence[str | Path], record: str = "run.json",
                 beside: str = "optima.parquet") -> list[Path]:
    """Folders under ``dirs`` (themselves included) holding ``record`` beside ``beside``.

    Walked without recursion (a tree of any depth) and without following links to folders
    (no loop); sorted by path. A folder that cannot be listed is passed by.

    Raises
    ------
    ConfigError
        One of ``dirs`` is not a folder.
    """
    found: list[Path] = []
    for d in dirs:
        top = Path(d)
        if not top.is_dir():
            raise ConfigError("no such folder", file=top, expected="a folder of run folders")
        stack = [str(top)]
        while stack:
            folder = stack.pop()
            try:
                with os.scandir(folder) as it:
                    entries = list(it)
            except OSError:
                continue
            names = {e.name for e in entries}
            if record in names and beside in names:
                found.append(Path(folder))
            stack += [e.path for e in entries if e.is_dir(follow_symlinks=False)]
    return sorted(dict.fromkeys(found))
