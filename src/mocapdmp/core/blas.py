"""Small numerical work on one BLAS thread.

The solvers that run a trained model (the constraints' L-BFGS over a few
hundred frames, the online filters' per-frame updates) multiply small
matrices and solve batches of 6 x 6 systems. numpy's BLAS splits each such
call over every core and its threads then wait on each other: on 2 busy
cores a Bandai ``generate --cycles 4`` took 9.0 s wall on two threads and
3.9 s on one, measured once when this was written; docs/benchmarks.md
("Start-up of the commands that run a trained model") times the commands
as they are.
"""

from __future__ import annotations

from collections.abc import Iterator
from contextlib import contextmanager
from typing import Any

_CONTROLLER: Any = None


@contextmanager
def one_blas_thread() -> Iterator[None]:
    """Run the block with one BLAS thread (numpy's and scipy's); the previous limits come back after it."""
    global _CONTROLLER
    if _CONTROLLER is None:  # finding the BLAS libraries takes a while: once per process
        from threadpoolctl import ThreadpoolController

        _CONTROLLER = ThreadpoolController()
    with _CONTROLLER.limit(limits=1, user_api="blas"):
        yield


__all__ = ["one_blas_thread"]
