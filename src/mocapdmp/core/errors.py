"""The one exception hierarchy of mocapdmp.

Every error a user can cause (a malformed file, an unknown name, a bad
option value) is a :class:`MocapDmpError`. Its message is one line that
names the file, the line and what was expected, so the CLI can show it as
is and exit with code 1. ``assert`` is kept for internal invariants only.
"""

from __future__ import annotations

from collections.abc import Iterable
from os import PathLike


class MocapDmpError(Exception):
    """Base class of every error mocapdmp raises for bad input.

    Parameters
    ----------
    message
        What went wrong and what was expected.
    path
        The file concerned, if any.
    line
        The 1-based line number in ``path``, if the error is in a text file.
    """

    def __init__(
        self,
        message: str,
        *,
        path: str | PathLike[str] | None = None,
        line: int | None = None,
    ) -> None:
        self.message = message
        self.path = None if path is None else str(path)
        self.line = line
        super().__init__(self._format())

    def _format(self) -> str:
        where = ""
        if self.path is not None:
            where = self.path
            if self.line is not None:
                where += f", line {self.line}"
            where += ": "
        return where + self.message


class ParseError(MocapDmpError):
    """A text file (ASF, AMC, BVH) does not follow its format."""


class SkeletonMismatchError(MocapDmpError):
    """Motion data does not fit the skeleton (bones, dof or channels differ)."""


class UnknownNameError(MocapDmpError):
    """A name (bone, channel, group, model, method, ...) is not one of the valid ones."""

    def __init__(
        self,
        kind: str,
        name: str,
        valid: Iterable[str],
        *,
        path: str | PathLike[str] | None = None,
    ) -> None:
        self.kind = kind
        self.name = name
        self.valid = tuple(valid)
        shown = ", ".join(self.valid[:60])
        if len(self.valid) > 60:
            shown += f", ... ({len(self.valid)} in all)"
        quoted = repr(name) if len(name) <= 80 else f"{name[:80]!r}..."
        if self.valid:
            super().__init__(f"unknown {kind} {quoted}; valid: {shown}", path=path)
        else:
            super().__init__(f"unknown {kind} {quoted}: there are none", path=path)


class FileFormatError(MocapDmpError):
    """An HDF5 file is not the mocapdmp file it should be, or is damaged."""


class SchemaVersionError(FileFormatError):
    """A file was written by a newer schema than this mocapdmp can read."""


class OutputExistsError(MocapDmpError):
    """An output file exists and ``force`` was not given."""


class ConfigError(MocapDmpError):
    """An option or configuration value is invalid."""


class DataError(MocapDmpError):
    """Data cannot be used for the requested operation (empty, mismatched, all missing)."""


class DownloadError(MocapDmpError):
    """A download failed after its retries."""


class Interrupted(MocapDmpError):
    """A long operation was stopped by the user; what it had done was saved."""
