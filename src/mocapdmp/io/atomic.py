"""Atomic output: write to a temporary file in the same folder, then rename.

An interrupted or failing command leaves every existing file as it was, and
no output is overwritten unless ``force`` is given. Three more guarantees:

- **One writer at a time.** Writers of the same file take an advisory lock
  (``fcntl.flock``) on a sidecar file ``.NAME.lock`` beside it, waiting up
  to :data:`LOCK_TIMEOUT` seconds (``MOCAPDMP_LOCK_TIMEOUT``) before giving
  up with a message; a writer that edits a file (``copy_existing``) copies
  it only once it holds the lock, so two appends never lose one another's
  changes. The sidecar is removed when the lock is released.
- **Ctrl-C is deferred** while the file is written (libraries such as h5py
  would otherwise swallow it half-way): the write is then rolled back and
  :class:`KeyboardInterrupt` raised, or, with ``on_interrupt="finish"``
  (checkpoints), it is finished and :class:`Interrupted` raised.
- **Stale temporary files** (``.NAME.XXXXXXXX.tmp`` older than an hour, left
  by a killed process) are removed on the next write to that folder.
"""

from __future__ import annotations

import contextlib
import errno
import os
import re
import shutil
import signal
import tempfile
import threading
import time
from collections.abc import Iterator
from pathlib import Path
from typing import Literal

from ..core.errors import Interrupted, MocapDmpError, OutputExistsError

LOCK_TIMEOUT = 60.0
"""Seconds a writer waits for another writer of the same file (``MOCAPDMP_LOCK_TIMEOUT`` overrides)."""
STALE_SECONDS = 3600.0
"""Temporary files older than this are debris of a killed process."""

_TMP_RE = re.compile(r"^\..+\.[A-Za-z0-9_]{8}\.tmp$")  # what tempfile.mkstemp makes with our prefix and suffix
_held: dict[Path, int] = {}  # locks this process holds, with their depth (re-entrant)
_held_guard = threading.Lock()
written: list[Path] = []
"""Files this process has replaced (so an interrupted command can say what it already wrote)."""


def check_writable(path: Path, *, force: bool) -> None:
    """Raise :class:`OutputExistsError` if ``path`` exists and ``force`` is false."""
    if path.exists() and not force:
        raise OutputExistsError("exists; pass --force to overwrite it", path=path)
    if path.is_dir():
        raise MocapDmpError("is a folder, expected a file name", path=path)
    if not path.parent.exists():
        raise MocapDmpError(f"folder {str(path.parent)!r} does not exist", path=path)


class DeferredInterrupt:
    """How many Ctrl-C came while :func:`deferred_interrupts` held them."""

    def __init__(self, escalate: bool) -> None:
        self.count = 0
        self.escalate = escalate

    @property
    def pending(self) -> bool:
        return self.count > 0


@contextlib.contextmanager
def deferred_interrupts(*, escalate: bool = False) -> Iterator[DeferredInterrupt]:
    """Hold SIGINT for the block: a Ctrl-C is counted in the state yielded instead of raised.

    With ``escalate`` a second Ctrl-C raises :class:`KeyboardInterrupt` at
    once (for work that can be rolled back); without it none does (for work
    that must finish, such as writing a checkpoint). Outside the main
    thread, where signals cannot be handled, it changes nothing. Nested
    blocks share the outermost one's state.
    """
    state = DeferredInterrupt(escalate)
    if threading.current_thread() is not threading.main_thread() or signal.getsignal(signal.SIGINT) is None:
        yield state
        return
    previous = signal.getsignal(signal.SIGINT)
    if previous is signal.SIG_IGN:  # Ctrl-C is ignored (nohup, a background job): nothing to defer
        yield state
        return
    if isinstance(previous, _Recorder):
        yield previous.state
        return
    recorder = _Recorder(state)
    signal.signal(signal.SIGINT, recorder)
    try:
        yield state
    finally:
        signal.signal(signal.SIGINT, previous)


class _Recorder:
    def __init__(self, state: DeferredInterrupt) -> None:
        self.state = state

    def __call__(self, signum: int, frame: object) -> None:
        self.state.count += 1
        if self.state.escalate and self.state.count > 1:
            raise KeyboardInterrupt


def _lock_timeout() -> float:
    try:
        return float(os.environ.get("MOCAPDMP_LOCK_TIMEOUT", LOCK_TIMEOUT))
    except ValueError:
        return LOCK_TIMEOUT


@contextlib.contextmanager
def writer_lock(path: str | os.PathLike[str], *, timeout: float | None = None) -> Iterator[None]:
    """Hold the advisory lock of ``path``'s writers (re-entrant within a process).

    Raises
    ------
    MocapDmpError
        When another process holds it for longer than ``timeout`` seconds.
    """
    import fcntl  # POSIX; imported here so that the module still imports elsewhere

    final = Path(os.path.abspath(path))
    with _held_guard:
        depth = _held.get(final)
        if depth is not None:
            _held[final] = depth + 1
    if depth is not None:
        try:
            yield
        finally:
            with _held_guard:
                _held[final] -= 1
        return
    if not final.parent.is_dir():
        raise MocapDmpError(f"folder {str(final.parent)!r} does not exist", path=final)
    lock = final.with_name(f".{final.name}.lock")
    wait = _lock_timeout() if timeout is None else timeout
    deadline = time.monotonic() + wait
    while True:
        try:
            fd = os.open(lock, os.O_RDWR | os.O_CREAT, 0o644)
        except OSError as exc:
            raise MocapDmpError(f"cannot create the lock file {lock.name}: {exc.strerror}", path=final) from None
        try:
            while True:
                try:
                    fcntl.flock(fd, fcntl.LOCK_EX | fcntl.LOCK_NB)
                    break
                except OSError as exc:
                    if exc.errno not in (errno.EAGAIN, errno.EACCES, errno.EWOULDBLOCK):
                        raise MocapDmpError(f"cannot lock {lock.name}: {exc.strerror}", path=final) from None
                    if time.monotonic() >= deadline:
                        raise MocapDmpError(
                            f"another process is writing this file (waited {wait:g} s for its lock {lock.name}); "
                            "try again when it has finished",
                            path=final,
                        ) from None
                    time.sleep(0.02)
            # the holder before us may have removed the sidecar: lock the file that is there now
            try:
                same = os.path.samestat(os.fstat(fd), os.stat(lock))
            except FileNotFoundError:
                same = False
        except BaseException:
            os.close(fd)
            raise
        if same:
            break
        os.close(fd)
    with _held_guard:
        _held[final] = 1
    try:
        yield
    finally:
        with _held_guard:
            del _held[final]
        with contextlib.suppress(OSError):
            os.unlink(lock)  # while still locked: a waiter then sees it gone and retries
        os.close(fd)


def clean_stale(folder: Path, *, older_than: float = STALE_SECONDS) -> list[Path]:
    """Remove mocapdmp's temporary files (``.NAME.XXXXXXXX.tmp``) older than ``older_than`` seconds."""
    removed: list[Path] = []
    now = time.time()
    try:
        entries = list(os.scandir(folder))
    except OSError:
        return removed
    for entry in entries:
        if not _TMP_RE.match(entry.name):
            continue
        try:
            if entry.is_file(follow_symlinks=False) and now - entry.stat(follow_symlinks=False).st_mtime > older_than:
                os.unlink(entry.path)
                removed.append(Path(entry.path))
        except OSError:
            continue
    return removed


def _fsync(path: Path, *, folder: bool = False) -> None:
    try:
        fd = os.open(path, os.O_RDONLY | (getattr(os, "O_DIRECTORY", 0) if folder else 0))
    except OSError:
        return
    try:
        os.fsync(fd)
    except OSError:
        pass
    finally:
        os.close(fd)


@contextlib.contextmanager
def atomic_path(
    path: str | os.PathLike[str],
    *,
    force: bool = False,
    copy_existing: bool = False,
    keep_suffix: bool = False,
    on_interrupt: Literal["rollback", "finish"] = "rollback",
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
        without risking it); the copy is taken under the writers' lock.
    keep_suffix
        Give the temporary file the final file's suffix (for writers that
        choose the format by it, such as matplotlib's).
    on_interrupt
        What a Ctrl-C during the write does: ``rollback`` (remove the
        temporary file, leave ``path`` as it was, raise
        :class:`KeyboardInterrupt`) or ``finish`` (complete the write, then
        raise :class:`mocapdmp.core.Interrupted`), for files that hold work
        that would be lost otherwise, such as a checkpoint.

    Raises
    ------
    OutputExistsError
        ``path`` exists and neither ``force`` nor ``copy_existing`` is given.
    MocapDmpError
        The folder is missing, ``path`` is a folder, or another writer holds the lock too long.
    """
    final = Path(path)
    if copy_existing:
        if final.is_dir():
            raise MocapDmpError("is a folder, expected a file name", path=final)
        if not final.parent.exists():
            raise MocapDmpError(f"folder {str(final.parent)!r} does not exist", path=final)
    else:
        check_writable(final, force=force)
    with writer_lock(final), deferred_interrupts(escalate=on_interrupt == "rollback") as interrupt:
        if not copy_existing:
            check_writable(final, force=force)  # again, now that no other writer can create it
        clean_stale(final.parent)
        suffix = final.suffix if keep_suffix else ".tmp"
        try:
            fd, tmp_name = tempfile.mkstemp(prefix=f".{final.name}.", suffix=suffix, dir=final.parent)
        except OSError as exc:
            raise MocapDmpError(f"cannot write in {str(final.parent)!r}: {exc.strerror}", path=final) from None
        os.close(fd)
        tmp = Path(tmp_name)
        try:
            if copy_existing and final.exists():
                shutil.copyfile(final, tmp)
            else:
                tmp.unlink()
            yield tmp
            if interrupt.pending and on_interrupt == "rollback":
                raise KeyboardInterrupt
            if not tmp.exists():
                raise MocapDmpError("the writer produced no file", path=final)
            if final.exists():
                with contextlib.suppress(OSError):
                    shutil.copymode(final, tmp)
            _fsync(tmp)
            os.replace(tmp, final)
            written.append(final)
            _fsync(final.parent, folder=True)
        except BaseException:
            with contextlib.suppress(OSError):
                tmp.unlink()
            raise
    if interrupt.pending:
        raise Interrupted(f"interrupted; {final} was written in full first", path=None)


def atomic_write_bytes(path: str | os.PathLike[str], data: bytes, *, force: bool = False) -> Path:
    """Write ``data`` to ``path`` atomically."""
    final = Path(path)
    with atomic_path(final, force=force) as tmp:
        with open(tmp, "wb") as fh:
            fh.write(data)
    return final


def atomic_write_text(path: str | os.PathLike[str], text: str, *, force: bool = False) -> Path:
    """Write UTF-8 ``text`` to ``path`` atomically."""
    return atomic_write_bytes(path, text.encode("utf-8"), force=force)
