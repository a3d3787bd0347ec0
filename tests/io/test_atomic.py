"""Atomic writes under Ctrl-C: rolled back, finished (checkpoints), or left alone when SIGINT is ignored."""

from __future__ import annotations

import os
import signal

import pytest

from mocapdmp.core import Interrupted
from mocapdmp.io import atomic_path
from mocapdmp.io.atomic import deferred_interrupts


@pytest.fixture(autouse=True)
def sigint_as_in_a_terminal():  # type: ignore[no-untyped-def]
    """Python's own SIGINT handler, whatever the suite inherited (a background job's SIGINT is ignored)."""
    previous = signal.signal(signal.SIGINT, signal.default_int_handler)
    yield
    signal.signal(signal.SIGINT, previous)


def write_with_ctrl_c(path, times: int, **kwargs) -> None:  # type: ignore[no-untyped-def]
    with atomic_path(path, force=True, **kwargs) as tmp:
        tmp.write_text("new")
        for _ in range(times):
            try:
                os.kill(os.getpid(), signal.SIGINT)
            except KeyboardInterrupt:  # as h5py swallows it in its callbacks
                pass
        tmp.write_text("new, complete")


def test_rollback_keeps_the_old_file(tmp_path):
    path = tmp_path / "f.txt"
    path.write_text("old")
    with pytest.raises(KeyboardInterrupt):
        write_with_ctrl_c(path, 1)
    assert path.read_text() == "old" and sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_finish_writes_in_full_then_says_so(tmp_path):
    path = tmp_path / "f.txt"
    path.write_text("old")
    with pytest.raises(Interrupted, match="was written in full"):
        write_with_ctrl_c(path, 2, on_interrupt="finish")
    assert path.read_text() == "new, complete" and sorted(p.name for p in tmp_path.iterdir()) == ["f.txt"]


def test_ignored_sigint_stays_ignored(tmp_path):
    path = tmp_path / "f.txt"
    previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
    try:
        write_with_ctrl_c(path, 1)
        with deferred_interrupts() as state:
            os.kill(os.getpid(), signal.SIGINT)
        assert not state.pending
    finally:
        signal.signal(signal.SIGINT, previous)
    assert path.read_text() == "new, complete"


def test_handler_restored_after_the_write(tmp_path):
    before = signal.getsignal(signal.SIGINT)
    write_with_ctrl_c(tmp_path / "f.txt", 0)
    assert signal.getsignal(signal.SIGINT) is before
