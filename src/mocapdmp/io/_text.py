"""Reading text files with one clear error for missing, empty or binary input."""

from __future__ import annotations

from os import PathLike
from pathlib import Path

from ..core.errors import MocapDmpError, ParseError

ENCODING = "utf-8"
ERRORS = "surrogateescape"  # any byte survives decode -> encode unchanged


def read_bytes(path: str | PathLike[str]) -> bytes:
    """The file's bytes; :class:`MocapDmpError` if it cannot be read."""
    p = Path(path)
    try:
        return p.read_bytes()
    except FileNotFoundError:
        raise MocapDmpError("no such file", path=p) from None
    except IsADirectoryError:
        raise MocapDmpError("is a folder, expected a file", path=p) from None
    except OSError as exc:
        raise MocapDmpError(f"cannot read: {exc.strerror}", path=p) from None


def decode_text(data: bytes, *, path: str | PathLike[str], kind: str) -> str:
    """Text of a file; :class:`ParseError` if it is empty or binary."""
    if not data.strip():
        raise ParseError(f"empty file, expected {kind} text", path=path, line=1)
    if b"\x00" in data[:65536]:
        line = data[: data.index(b"\x00")].count(b"\n") + 1
        raise ParseError(f"binary data (a NUL byte), expected {kind} text", path=path, line=line)
    return data.decode(ENCODING, ERRORS)


def read_text(path: str | PathLike[str], *, kind: str) -> str:
    """Decode a text file; see :func:`decode_text`."""
    return decode_text(read_bytes(path), path=path, kind=kind)


def encode_text(text: str) -> bytes:
    """The inverse of :func:`decode_text`."""
    return text.encode(ENCODING, ERRORS)
