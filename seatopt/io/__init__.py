"""The ground floor: atomic, self-describing Parquet and JSON output, and hashing.

Every file is written to a temporary name in the same folder and renamed into place,
so an interrupted run never leaves a half-written file under the final name
(:func:`atomic_open`, :func:`write_text`, :func:`write_json`, :func:`write_parquet`,
:func:`write_table`). Parquet columns carry their units in the field metadata
(:func:`read_metadata` reads the block back), and every page a CRC-32 checksum, which
:func:`read_parquet` verifies: bytes changed inside a page are an error, not other
numbers. :func:`file_problem` says what a path is without opening it (missing, a dangling
symlink, a symlink loop, a directory, a FIFO, a device or socket, not readable), in one
phrase per kind (:data:`FILE_KINDS`) that every reader and writer of files uses.
:func:`config_hash` and :func:`digest` are the hashes of a config and of a frame's numbers.
What every output records beside its numbers (versions, commit, code identity) is
:mod:`seatopt.io.provenance`.
"""

from __future__ import annotations

import errno
import hashlib
import json
import os
import stat
import tempfile
from collections.abc import Collection, Iterator
from contextlib import contextmanager
from pathlib import Path
from typing import IO, Any

import numpy as np
import pandas as pd
import pyarrow as pa
import pyarrow.parquet as pq

from seatopt.errors import ConfigError, OutputError

_UMASK = os.umask(0o022)
os.umask(_UMASK)


@contextmanager
def atomic_open(path: str | Path, mode: str = "wb") -> Iterator[IO[Any]]:
    """Open a temporary file beside ``path``; on success fsync and rename it to ``path``.

    On any error (or Ctrl-C) the temporary file is removed and ``path`` is untouched, so a
    file under its final name is always complete.

    Parameters
    ----------
    path : str or Path
        The final name.
    mode : str
        ``"wb"`` or ``"w"`` (text, UTF-8).

    Yields
    ------
    IO
        The temporary file, open for writing.

    Raises
    ------
    OutputError
        The file cannot be written (disk full, file-size limit, not a regular file).
    """
    path = Path(path)
    check_output_path(path)
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp_name = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    except OSError as exc:
        raise OutputError(f"cannot write output ({_reason(exc)})", file=path) from None
    tmp = Path(tmp_name)
    try:
        os.fchmod(fd, 0o666 & ~_UMASK)  # mkstemp makes 0600; outputs get the usual mode
        with os.fdopen(fd, mode) if "b" in mode else os.fdopen(fd, mode, encoding="utf-8") as fh:
            yield fh
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except OSError as exc:  # disk full (ENOSPC), file-size limit (EFBIG), quota, I/O error
        tmp.unlink(missing_ok=True)
        raise OutputError(f"cannot write output ({_reason(exc)}); nothing was written under this name",
                          file=path) from None
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def _reason(exc: OSError) -> str:
    return exc.strerror or " ".join(str(exc).split())[:120] or type(exc).__name__


def count_rows(path: str | Path) -> int:
    """Count the data rows of a CSV (lines after the header) or a Parquet file (its metadata).

    The table is not read (a CSV is streamed): a size limit is checked before anything is
    allocated.
    """
    path = Path(path)
    if path.suffix.lower() == ".parquet":
        return int(pq.ParquetFile(path).metadata.num_rows)
    lines, last = 0, b"\n"
    with open(path, "rb") as fh:
        while chunk := fh.read(1 << 20):
            lines += chunk.count(b"\n")
            last = chunk[-1:]
    lines += last != b"\n"  # a last line without a newline
    return max(lines - 1, 0)


# What a path is when it is not a readable regular file: one phrase, after the file's name
# ("the target table is a FIFO, not a regular file"), keyed by kind.
FILE_KINDS = {"missing": "does not exist", "unreadable": "is not readable",
              **{k: f"is a {k}, not a regular file" for k in (
                  "dangling symlink", "symlink loop", "symlink", "directory", "FIFO", "socket", "device")}}
_MODE_KINDS = ((stat.S_ISREG, "file"), (stat.S_ISDIR, "directory"), (stat.S_ISLNK, "symlink"),
               (stat.S_ISFIFO, "FIFO"), (stat.S_ISSOCK, "socket"))


def file_problem(path: str | Path | int, *, follow: bool = True,
                 allow: Collection[str] = ()) -> str | None:
    """Say what ``path`` is when it is not a readable regular file, or None; opens nothing.

    A FIFO is never opened (a read would block), nor a device (it can be endless).

    Parameters
    ----------
    path : str, Path or int
        The path, or an open file descriptor (then ``follow`` must be true).
    follow : bool
        Follow a symlink (False: a symlink is itself refused, as ``"symlink"``).
    allow : collection of str
        Kinds of :data:`FILE_KINDS` that are no problem here (an output may be missing).

    Returns
    -------
    str or None
        The phrase of :data:`FILE_KINDS` for its kind, or ``"cannot be examined
        (<reason>)"`` (a name too long, a NUL character); None for a readable regular
        file or a kind in ``allow``.
    """
    try:
        mode = os.stat(path, follow_symlinks=follow).st_mode
    except (FileNotFoundError, NotADirectoryError):  # missing, or a file on its path
        kind = "dangling symlink" if os.path.islink(path) else "missing"
    except OSError as exc:  # ELOOP, EACCES (a folder on its path not searchable), ENAMETOOLONG
        kind = {errno.ELOOP: "symlink loop", errno.EACCES: "unreadable"}.get(
            exc.errno or 0, f"cannot be examined ({_reason(exc)})")
    except ValueError:  # os.stat refuses a NUL character: no file name may hold one
        kind = "cannot be examined (the name holds a NUL character)"
    else:
        kind = next((k for is_kind, k in _MODE_KINDS if is_kind(mode)), "device")
        if kind == "file" and not isinstance(path, int) and not os.access(path, os.R_OK):
            kind = "unreadable"
    return None if kind == "file" or kind in allow else FILE_KINDS.get(kind, kind)


def check_output_path(path: str | Path, *, dangling: bool = True) -> None:
    """Refuse an output path that exists and is not a regular file.

    Such a path is a device such as ``/dev/full`` or ``/dev/null``, a FIFO, a socket, a
    directory or a symlink loop (:func:`file_problem`): the atomic rename would replace it
    by a regular file. A symlink to nothing is refused too unless ``dangling``.

    Raises
    ------
    OutputError
        The path is not a regular file, or cannot be examined.
    """
    allow = {"missing", "unreadable"} | ({"dangling symlink"} if dangling else set())
    if problem := file_problem(path, allow=allow):
        raise OutputError(f"the output {problem}; refusing to replace it", file=path,
                          expected="a regular file name")


def folder_problem(folder: str | Path) -> str | None:
    """Say why ``folder`` could not be created and written, or None; creates nothing.

    The reasons: a file in its place or on its path, a read-only parent, a symlink to
    nothing (``mkdir`` would fail on it) or a symlink loop on its path.
    """
    if "\0" in str(folder):  # os.stat would raise ValueError: no file system name has one
        return f"{str(folder)!r} holds a NUL character, which no file name may"
    probe = Path(folder).absolute()
    while True:
        try:
            mode = os.stat(probe).st_mode
            break
        except (FileNotFoundError, NotADirectoryError):  # missing, or a file on the path
            if os.path.islink(probe):
                return f"{probe} is a symlink to nothing (a dangling symlink)"
            if probe == probe.parent:
                return f"{probe} does not exist"
            probe = probe.parent
        except OSError as exc:  # ELOOP (a symlink loop), ENOTDIR, ENAMETOOLONG, EACCES
            return f"{probe} cannot be examined ({_reason(exc)})"
    if not stat.S_ISDIR(mode):
        return f"{probe} is a file (it is not a folder)" if stat.S_ISREG(mode) else f"{probe} is not a folder"
    if not os.access(probe, os.W_OK | os.X_OK):
        return f"{probe} is not writable"
    return None


def check_output_folder(folder: str | Path, files: tuple[str, ...] = ()) -> None:
    """Refuse, before any work, an output folder that could not be created and written.

    That is a file in its place or on its path, a read-only parent, or a file of ``files``
    inside it that :func:`check_output_path` refuses. Creates nothing.
    """
    folder = Path(folder)
    if problem := folder_problem(folder):
        raise OutputError(f"the output folder cannot be written: {problem}", file=folder)
    for name in files:
        check_output_path(folder / name)


def check_output_file(path: str | Path) -> None:
    """Refuse an output file name before any work.

    Refused are a folder that cannot be written, a device, FIFO or folder in its place, a
    symlink loop, or a symlink to nothing (the atomic rename would replace the link by a
    file instead of writing where it points).

    Raises
    ------
    OutputError
        One of those, naming the path.
    """
    check_output_path(path, dangling=False)
    check_output_folder(Path(path).parent)


def write_parquet(df: pd.DataFrame, path: str | Path, *, units: dict[str, str] | None = None,
                  metadata: dict[str, Any] | None = None) -> Path:
    """Write ``df`` atomically, with column units and ``metadata`` in the schema.

    Units go into each field's metadata (``unit``) and, with ``metadata``, into the
    schema metadata under the key ``seatopt`` as JSON.

    Parameters
    ----------
    df : DataFrame
        The table.
    path : str or Path
        The file.
    units : dict, optional
        Column -> unit (``"Hz"``, ``"N/m"``, ``"-"``).
    metadata : dict, optional
        JSON-serialisable block stored beside the units.

    Returns
    -------
    Path
        ``path``.
    """
    path = Path(path)
    table = pa.Table.from_pandas(df, preserve_index=False)
    units = units or {}
    fields = [f.with_metadata({"unit": units[f.name]}) if f.name in units else f
              for f in table.schema]
    meta = dict(table.schema.metadata or {})
    meta[b"seatopt"] = json.dumps({"units": units, **(metadata or {})}, default=str).encode()
    table = pa.Table.from_arrays(table.columns, schema=pa.schema(fields, metadata=meta))
    with atomic_open(path, "wb") as fh:
        pq.write_table(table, fh, write_page_checksum=True)  # a CRC per page: read_parquet
    return path


def read_parquet(path: str | Path, columns: list[str] | None = None) -> pd.DataFrame:
    """Read a Parquet file seatopt wrote, verifying every page's checksum.

    :func:`write_parquet` stores a CRC-32 of every page (``write_page_checksum``); a page
    whose bytes were changed on disk (a flipped bit, a partial overwrite) then fails to
    read instead of reading back as other numbers. A page without a checksum (a file
    written before pages had one) is read unverified.

    Parameters
    ----------
    path : str or Path
        The file.
    columns : list of str, optional
        The columns to read (default: all).

    Returns
    -------
    DataFrame
        The table.

    Raises
    ------
    OSError
        A page's checksum does not match its bytes (pyarrow's "CRC checksum verification
        failed"), or the file cannot be read.
    pyarrow.ArrowException
        The file is not Parquet.
    """
    return pd.read_parquet(path, engine="pyarrow", columns=columns, page_checksum_verification=True)


def read_metadata(path: str | Path) -> dict[str, Any]:
    """Read the ``seatopt`` metadata block of a Parquet file written by :func:`write_parquet`."""
    meta = pq.read_schema(path).metadata or {}
    return json.loads(meta.get(b"seatopt", b"{}"))


def write_text(path: str | Path, text: str) -> Path:
    """Write text atomically."""
    path = Path(path)
    with atomic_open(path, "w") as fh:
        fh.write(text)
    return path


def write_json(path: str | Path, obj: Any, *, sort_keys: bool = True) -> Path:
    """Write JSON atomically, indented.

    Keys are sorted unless ``sort_keys`` is false, for a record whose mappings' order
    means something, such as an objective's terms.
    """
    return write_text(path, json.dumps(obj, indent=2, sort_keys=sort_keys, default=str) + "\n")


TABLE_FORMATS = {".parquet": "Parquet", ".csv": "CSV"}


def check_table_path(path: str | Path, field: str = "--out") -> str:
    """Refuse, before any work, a table file that :func:`write_table` could not write.

    Parameters
    ----------
    path : str or Path
        The file; its suffix names the format (``.parquet`` or ``.csv``).
    field : str
        The option or field that names it, for the error.

    Returns
    -------
    str
        The format, ``"Parquet"`` or ``"CSV"``.

    Raises
    ------
    ConfigError
        Another suffix, or a path :func:`check_output_file` refuses (a device, a FIFO, a
        folder, a dangling symlink).
    """
    path = Path(path)
    check_output_file(path)  # a device, FIFO, folder or dangling link: before anything else
    fmt = TABLE_FORMATS.get(path.suffix.lower())
    if fmt is None:
        raise ConfigError(f"cannot tell the output format from the suffix {path.suffix!r}",
                          file=path, field=field, expected=" or ".join(TABLE_FORMATS))
    return fmt


def write_table(df: pd.DataFrame, path: str | Path, *, units: dict[str, str] | None = None,
                metadata: dict[str, Any] | None = None) -> Path:
    """Write ``df`` atomically in the format its suffix names.

    ``.parquet``: units and metadata in the schema (:func:`write_parquet`); ``.csv``: plain
    comma-separated values, a header row of column names, full float precision.

    Parameters
    ----------
    df : DataFrame
        The table.
    path : str or Path
        The file; its suffix names the format.
    units, metadata : dict, optional
        As for :func:`write_parquet` (Parquet only).

    Returns
    -------
    Path
        ``path``.

    Raises
    ------
    ConfigError
        Any other suffix.
    """
    path = Path(path)
    fmt = check_table_path(path)
    if fmt == "Parquet":
        return write_parquet(df, path, units=units, metadata=metadata)
    return write_text(path, df.to_csv(index=False))  # floats as shortest round-trip text


def canonical_json(obj: Any) -> str:
    """JSON with sorted keys and no whitespace: the form that is hashed."""
    return json.dumps(obj, sort_keys=True, separators=(",", ":"), default=str)


def config_hash(obj: Any) -> str:
    """SHA-256 (hex, first 16 characters) of the canonical JSON of ``obj``."""
    return hashlib.sha256(canonical_json(obj).encode()).hexdigest()[:16]


def file_digest(path: str | Path) -> str:
    """Return the SHA-256 (hex) of a file's bytes, read in chunks.

    A run id adds it for an input file (a PSD table, a record), so another content is
    another run.
    """
    h = hashlib.sha256()
    with open(path, "rb") as fh:
        while chunk := fh.read(1 << 20):
            h.update(chunk)
    return h.hexdigest()


def digest(df: pd.DataFrame) -> str:
    """Hash a frame's column names, dtypes and values (bit patterns of numbers) by SHA-256.

    It is stored in a seed file's metadata, so a file whose numbers were altered on disk,
    yet still reads as Parquet, is detected.
    """
    h = hashlib.sha256()
    for name in df.columns:
        col = df[name]
        h.update(f"{name}\0{col.dtype.kind}\0".encode())
        values = col.to_numpy()
        if values.dtype.kind in "biuf":
            h.update(np.ascontiguousarray(values).tobytes())
        else:
            h.update("\0".join(map(str, values.tolist())).encode())
    return h.hexdigest()
