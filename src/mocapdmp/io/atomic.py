"""Atomic output: write to a temporary file in the same folder, then rename.

An interrupted or failing command leaves every existing file as it was, and
no output is overwritten unless ``force`` is given.
"""

from __future__ import annotations

import contextlib
import os
import shutil
import tempfile
from collections.abc import Iterator
from pathlib import Path

from ..core.errors import MocapDmpError, OutputExistsError


def check_writable(path: Path, *, force: bool) -> None:
    """Raise :class:`OutputExistsError` if ``path`` exists and ``force`` is false."""
    if path.exists() and not force:
        raise OutputExistsError("exists; pass --force to overwrite it", path=path)
    if path.is_dir():
        raise MocapDmpError("is a folder, expected a file name", path=path)
    if not path.parent.exists():
        raise MocapDmpError(f"folder {str(path.parent)!r} does not exist", path=path)


@contextlib.contextmanager
def atomic_path(
    path: str | os.PathLike[str], *, force: bool = False, copy_existing: bool = False, keep_suffix: bool = False
) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; on success it replaces ``path``.

    Parameters
    ----------
    path
        The final file.
    force
        Allow replacing an existing file. Ignored with ``copy_existing``,
        which edits the file rather than replacing it.
    copy_existing
        Start the temporary file as a copy of ``path`` (to add to a file
        without risking it).
    keep_suffix
        Give the temporary file the final file's suffix (for writers that
        choose the format by it, such as matplotlib's).
    """
    final = Path(path)
    if copy_existing:
        if final.is_dir():
            raise MocapDmpError("is a folder, expected a file name", path=final)
        if not final.parent.exists():
            raise MocapDmpError(f"folder {str(final.parent)!r} does not exist", path=final)
    else:
        check_writable(final, force=force)
    suffix = final.suffix if keep_suffix else ".tmp"
    fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=suffix, dir=final.parent)
    os.close(fd)
    tmp = Path(tmp_name)
    try:
        if copy_existing and final.exists():
            shutil.copyfile(final, tmp)
        else:
            tmp.unlink()
        yield tmp
        if final.exists() and final.stat().st_mode:
            with contextlib.suppress(OSError):
                shutil.copymode(final, tmp)
        os.replace(tmp, final)
    except BaseException:
        with contextlib.suppress(FileNotFoundError):
            tmp.unlink()
        raise


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, *, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically."""
    final = Path(path)
    with atomic_path(final, force=force) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
            fh.flush()
            os.fsync(fh.fileno())
    return final


def atomic_write_text(path: str | os.PathLike[str], text: str, *, force: bool = False) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"), force=force)
