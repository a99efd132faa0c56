"""User-facing errors.

Every error a user can cause by a bad file or argument is a :class:`SeatoptError`
(a ``ValueError``) that carries where it happened: the file, the field path inside it,
the line where the YAML parser knows it, what was expected and what was found. The CLI
prints ``str(err)`` and exits with status 2, without a traceback.
"""

from __future__ import annotations

from pathlib import Path


class SeatoptError(ValueError):
    """A user error with its location.

    Parameters
    ----------
    message : str
        What is wrong, in one sentence.
    file : str or Path, optional
        The file the error is in.
    field : str, optional
        Dotted path of the field inside the file (``variables.k1v.lower``).
    line : int, optional
        1-based line number in ``file``.
    expected, found : str, optional
        What was expected and what was found.
    """

    def __init__(
        self,
        message: str,
        *,
        file: str | Path | None = None,
        field: str | None = None,
        line: int | None = None,
        expected: str | None = None,
        found: str | None = None,
    ) -> None:
        self.message = message
        self.file = str(file) if file is not None else None
        self.field = field
        self.line = line
        self.expected = expected
        self.found = found
        super().__init__(str(self))

    def where(self) -> str:
        """Return the location prefix, ``file:line: field``, of what is known.

        Returns
        -------
        str
            The known parts joined by ``": "``; empty when nothing is known.
        """
        parts = []
        if self.file:
            parts.append(self.file + (f":{self.line}" if self.line else ""))
        if self.field:
            parts.append(self.field)
        return ": ".join(parts)

    def __str__(self) -> str:
        """Return the one line the CLI prints: ``where: message; expected E, found F``."""
        text = self.message
        if self.expected is not None:
            text += f"; expected {self.expected}"
        if self.found is not None:
            text += f", found {self.found}"
        where = self.where()
        return one_line(f"{where}: {text}" if where else text)


def one_line(text: str) -> str:
    r"""Return ``text`` with every character that is not printable escaped (``\n``, ``\x00``).

    A file name or a quoted YAML key may hold a newline: the error line stays one line.
    """
    if text.isprintable():
        return text
    return "".join(c if c.isprintable() else c.encode("unicode_escape").decode("ascii") for c in text)


class SeatoptWarning(UserWarning):
    """A notice about a user's input that does not stop the work.

    The CLI prints each one once, as one line ``seatopt: warning: <message>`` on stderr.
    """


class ConfigError(SeatoptError):
    """An invalid experiment configuration or command-line argument."""

    override: str | None = None  # the ``--set`` field it is blamed on (config.overrides.blamed)


class ModelError(SeatoptError):
    """An invalid model file, or a model that cannot be evaluated (e.g. singular M)."""


class OutputError(SeatoptError):
    """An output cannot be written.

    The disk is full, a file-size limit is reached, or the path names a device, FIFO or
    other non-regular file.
    """
