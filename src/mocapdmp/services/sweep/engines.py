"""Where a sweep's cells run: processes on this machine (``local``) or tasks on a Ray cluster (``ray``).

An engine gets a work function, the data every cell shares and the cells,
and yields each cell's outcome as it finishes, in whatever order they
finish. Nothing but the engine differs: both call ``work(shared, cell)``
once per attempt, give the shared data to each worker once, and run a
cell whose worker died (killed, out of memory) once more before they
record it as failed. An exception in ``work`` is not retried: it is the
cell's error, and the other cells go on.

``local``: N worker processes (started fresh, not forked: the parent may
hold torch's thread pools), each with ``threads`` CPU threads, by default
its share of the cores this process may use. ``workers=0`` runs the cells
one after another in this process (no retry: nothing to kill but this
process).

``ray``: each cell is a Ray task of one CPU; the shared data goes to the
object store once (``ray.put``) and every task reads it from there. With
no address, the engine starts a local cluster of ``workers`` CPUs that
listens on the loopback interface only, and stops it at the end; with
``auto`` or ``HOST:PORT`` it joins that cluster and leaves it running.
"""

from __future__ import annotations

import contextlib
import math
import os
import pickle
import signal
import socket
import time
from collections import deque
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass, field
from typing import Any

from ...core.errors import ConfigError, MocapDmpError

ENGINES = ("local", "ray")
THREAD_VARIABLES = ("OMP_NUM_THREADS", "MKL_NUM_THREADS", "OPENBLAS_NUM_THREADS")
ATTEMPTS = 2
"""A cell whose worker died is started once more; the second death is its error."""

Work = Callable[[Any, Any], Any]


@dataclass(frozen=True)
class Outcome:
    """What became of one cell: its metrics, or its error (one line)."""

    index: int
    metrics: dict[str, float]
    error: str
    seconds: float
    host: str
    attempts: int


def error_text(exc: BaseException) -> str:
    """One line for a cell's error: the message, with the type for anything that is not a mocapdmp error."""
    text = " ".join(str(exc).split())
    if isinstance(exc, MocapDmpError):
        return text or type(exc).__name__
    return f"{type(exc).__name__}: {text}" if text else type(exc).__name__


def run_one(work: Work, shared: Any, cell: Any) -> tuple[dict[str, float], str, float]:
    """``work(shared, cell)`` timed: ``(metrics, error, seconds)``; an exception becomes the error."""
    t0 = time.perf_counter()
    try:
        metrics = {str(k): float(v) for k, v in dict(work(shared, cell)).items()}
        error = ""
    except Exception as exc:  # noqa: BLE001 - a failing cell records its error and the rest go on
        metrics, error = {}, error_text(exc)
    bad = [k for k, v in metrics.items() if not math.isfinite(v)]
    if bad:  # a diverged training: the cell failed (its finite metrics are kept)
        error = f"{bad[0]} is {metrics[bad[0]]} (not a finite number: did the training diverge?)"
        metrics = {k: v for k, v in metrics.items() if k not in bad}
    return metrics, error, time.perf_counter() - t0


def died(exitcode: int | None) -> str:
    """How a worker process ended, in words."""
    if exitcode is None:
        return "its worker stopped answering"
    if exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = f"signal {-exitcode}"
        return f"its worker was killed ({name})"
    return f"its worker exited with code {exitcode}"


def default_threads(workers: int) -> int:
    """Each worker's share of the cores this process may run on (at least 1)."""
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count() or 1
    return max(1, cores // max(1, workers))


# --- local: worker processes ------------------------------------------------------


def _serve(conn: Any, threads: int) -> None:
    """A worker process: load the work and the shared data once, then run cells until told to stop."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle: it stops the workers
    for variable in THREAD_VARIABLES:  # torch reads these when a cell first imports it
        os.environ[variable] = str(threads)
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(limits=threads)  # the BLAS numpy already loaded
        # pickle here is interprocess communication with this sweep's own child processes over their pipe (what
        # multiprocessing does for every message), never a file: sweep files are HDF5 (mocapdmp.io.sweep)
        work, shared = pickle.loads(conn.recv_bytes())
    except (EOFError, OSError):  # the parent went away
        return
    except Exception as exc:  # noqa: BLE001 - reported to the parent, which stops the sweep with it
        conn.send(("failed", error_text(exc)))
        return
    host = socket.gethostname()
    conn.send(("ready", host))
    while True:
        try:
            message = conn.recv()
        except (EOFError, OSError):
            return
        if message is None:
            return
        index, cell = message
        metrics, error, seconds = run_one(work, shared, cell)
        conn.send(("done", index, metrics, error, seconds, host))


@dataclass
class _Worker:
    process: Any
    conn: Any
    index: int | None = None
    started: float = 0.0
    host: str = field(default_factory=socket.gethostname)
    ready: bool = False


class LocalEngine:
    """Cells in ``workers`` processes of this machine, ``threads`` CPU threads each (see the module docstring)."""

    name = "local"

    def __init__(self, workers: int = 1, threads: int | None = None) -> None:
        if workers < 0:
            raise ConfigError(f"--workers must be 0 or more, got {workers}")
        if threads is not None and threads < 1:
            raise ConfigError(f"threads must be at least 1, got {threads}")
        self.workers = workers
        self.threads = threads or default_threads(workers)

    def describe(self) -> str:
        if self.workers == 0:
            return "in this process"
        return f"{self.workers} local worker process{'es' if self.workers != 1 else ''}, {self.threads} thread{'s' if self.threads != 1 else ''} each"

    def run(self, work: Work, shared: Any, cells: Sequence[Any]) -> Iterator[Outcome]:
        if not cells:
            return
        if self.workers == 0:
            host = socket.gethostname()
            for i, cell in enumerate(cells):
                metrics, error, seconds = run_one(work, shared, cell)
                yield Outcome(i, metrics, error, seconds, host, 1)
            return
        yield from self._run_processes(work, shared, cells)

    def _run_processes(self, work: Work, shared: Any, cells: Sequence[Any]) -> Iterator[Outcome]:
        import multiprocessing
        from multiprocessing.connection import wait

        ctx = multiprocessing.get_context("spawn")
        try:
            blob = pickle.dumps((work, shared), protocol=pickle.HIGHEST_PROTOCOL)
        except (pickle.PicklingError, AttributeError, TypeError) as exc:
            raise ConfigError(f"the sweep's work cannot be sent to worker processes ({error_text(exc)}): it must be a "
                              "module-level function, and its data plain values") from None  # fmt: skip
        queue = deque(range(len(cells)))
        attempts = [0] * len(cells)
        live: list[_Worker] = []
        stillborn = 0  # workers in a row that died before they were ready

        def start() -> _Worker:
            mine, theirs = ctx.Pipe()
            process = ctx.Process(target=_serve, args=(theirs, self.threads), daemon=True, name="mocapdmp-sweep-worker")
            process.start()
            theirs.close()
            return _Worker(process, mine)

        def hand_out(w: _Worker) -> None:
            i = queue.popleft()
            attempts[i] += 1
            w.index, w.started = i, time.perf_counter()
            w.conn.send((i, cells[i]))

        try:
            live = [start() for _ in range(min(self.workers, len(cells)))]
            for w in live:
                with contextlib.suppress(OSError):  # a worker dead already is seen below
                    w.conn.send_bytes(blob)
            while queue or any(w.index is not None for w in live):
                for w in live:
                    if w.index is None and queue:
                        try:
                            hand_out(w)
                        except OSError:
                            pass  # its death is seen below; the cell goes back to the queue there
                by_object: dict[Any, _Worker] = {}
                for w in live:
                    by_object[w.conn] = w
                    by_object[w.process.sentinel] = w
                gone: set[int] = set()
                for obj in wait(list(by_object)):
                    w = by_object[obj]
                    if id(w) in gone:
                        continue
                    if obj is w.conn:
                        try:
                            message = w.conn.recv()
                        except (EOFError, OSError):
                            message = None
                        if message is not None:
                            if message[0] == "ready":
                                w.host, w.ready = message[1], True
                                stillborn = 0
                            elif message[0] == "failed":
                                raise MocapDmpError(f"a sweep worker could not load the sweep's work: {message[1]}")
                            else:
                                _, index, metrics, error, seconds, host = message
                                w.index = None
                                yield Outcome(index, metrics, error, seconds, host, attempts[index])
                            continue
                    # the worker died (its pipe closed, or its process ended)
                    gone.add(id(w))
                    w.process.join(5)
                    stillborn = 0 if w.ready else stillborn + 1
                    if stillborn >= ATTEMPTS:
                        raise MocapDmpError(f"sweep workers die as they start ({died(w.process.exitcode)})")
                    live.remove(w)
                    with contextlib.suppress(OSError):
                        w.conn.close()
                    if w.index is not None:
                        i = w.index
                        if attempts[i] < ATTEMPTS:
                            queue.appendleft(i)
                        else:
                            yield Outcome(i, {}, f"{died(w.process.exitcode)} twice", time.perf_counter() - w.started,
                                          w.host, attempts[i])  # fmt: skip
                    if queue and len(live) < self.workers:
                        fresh = start()
                        with contextlib.suppress(OSError):
                            fresh.conn.send_bytes(blob)
                        live.append(fresh)
        finally:
            _stop(live)


def _stop(workers: Sequence[_Worker]) -> None:
    """Stop every worker: idle ones are told to, busy ones (Ctrl-C, an error) are terminated."""
    for w in workers:
        with contextlib.suppress(OSError):
            if w.index is None and w.process.is_alive():
                w.conn.send(None)
            else:
                w.process.terminate()
    deadline = time.monotonic() + 5
    for w in workers:
        w.process.join(max(0.0, deadline - time.monotonic()))
        if w.process.is_alive():
            w.process.kill()
            w.process.join(1)
        with contextlib.suppress(OSError):
            w.conn.close()


# --- ray: tasks on a cluster --------------------------------------------------------


def _ray_task(payload: Any, cell: Any) -> tuple[dict[str, float], str, float, str]:
    """A cell as a Ray task: the shared payload comes from the object store."""
    work, shared = payload
    metrics, error, seconds = run_one(work, shared, cell)
    return metrics, error, seconds, socket.gethostname()


def import_ray(local: bool):  # type: ignore[no-untyped-def]
    """The ``ray`` module, or a clear error naming the extra that installs it.

    ``local``: this process is about to start a cluster of its own, which
    must listen on the loopback interface only. Ray binds every server of
    a cluster started on a machine that is "not part of a cluster" to
    127.0.0.1; ``RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER=0`` (read when ray is
    first imported) is the switch. No usage statistics are sent either way.
    """
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    if local:
        os.environ.setdefault("RAY_ENABLE_WINDOWS_OR_OSX_CLUSTER", "0")
    try:
        import ray
    except ImportError:
        raise ConfigError("--engine ray needs Ray: pip install 'mocapdmp[ray]'") from None
    return ray


def start_local_cluster(cpus: int):  # type: ignore[no-untyped-def]
    """Start a local Ray cluster of ``cpus`` CPUs on the loopback interface (this process is its driver)."""
    import logging

    ray = import_ray(local=True)
    ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR,
             configure_logging=True)  # fmt: skip
    return ray


def connect(address: str | None, cpus: int):  # type: ignore[no-untyped-def]
    """``(ray, started)``: the cluster at ``address`` (or one already joined), or a local one started here."""
    import logging

    if address is not None:
        check_reachable(address)
    ray = import_ray(local=address is None)
    if ray.is_initialized():
        return ray, False
    if address is None:
        return start_local_cluster(cpus), True
    try:
        ray.init(address=address, log_to_driver=False, logging_level=logging.ERROR)
    except (ConnectionError, ValueError, RuntimeError) as exc:
        raise ConfigError(f"--address {address}: cannot join a Ray cluster there ({' '.join(str(exc).split())[:200]})") from None
    return ray, True


def host_port(address: str) -> tuple[str, int] | None:
    """``HOST:PORT`` to ``(host, port)``; None for ``auto`` and ``ray://`` addresses; an error for anything else."""
    if address == "auto" or "://" in address:
        return None
    host, sep, port = address.rpartition(":")
    if not sep or not host or not port.isdigit():
        raise ConfigError(f"--address {address!r}: expected auto or HOST:PORT (a Ray cluster's head, e.g. 10.0.0.5:6379)")
    return host.strip("[]"), int(port)


def check_reachable(address: str, timeout: float = 5.0) -> None:
    """Refuse a ``HOST:PORT`` where nothing answers at once (Ray itself would wait minutes for it)."""
    where = host_port(address)
    if where is None:
        return  # Ray finds (or refuses) these itself, quickly
    try:
        socket.create_connection(where, timeout=timeout).close()
    except OSError as exc:
        raise ConfigError(f"--address {address}: no Ray cluster answers there ({exc.strerror or exc})") from None


def _crashed(ray: Any, exc: BaseException) -> bool:
    """Whether a Ray error says the task's worker (or its node) died, rather than the task failing."""
    kinds = tuple(getattr(ray.exceptions, n) for n in ("WorkerCrashedError", "NodeDiedError", "LocalRayletDiedError",
                                                       "OutOfMemoryError") if hasattr(ray.exceptions, n))  # fmt: skip
    return isinstance(exc, kinds)


class RayEngine:
    """Cells as one-CPU Ray tasks (see the module docstring)."""

    name = "ray"

    def __init__(self, address: str | None = None, workers: int = 1) -> None:
        if workers < 1:
            raise ConfigError(f"--workers must be at least 1 with --engine ray, got {workers}")
        if address is not None:
            host_port(address)
        self.address = address
        self.workers = workers

    def describe(self) -> str:
        if self.address is None:
            return f"Ray tasks on a local cluster of {self.workers} CPU{'s' if self.workers != 1 else ''}"
        return f"Ray tasks on the cluster at {self.address}"

    def run(self, work: Work, shared: Any, cells: Sequence[Any]) -> Iterator[Outcome]:
        if not cells:
            return
        ray, joined = connect(self.address, self.workers)
        pending: dict[Any, int] = {}
        try:
            task = ray.remote(num_cpus=1, max_retries=0)(_ray_task)
            payload = ray.put((work, shared))
            attempts = [0] * len(cells)
            started = [0.0] * len(cells)

            def submit(i: int) -> None:
                attempts[i] += 1
                started[i] = time.perf_counter()
                pending[task.remote(payload, cells[i])] = i

            for i in range(len(cells)):
                submit(i)
            while pending:
                done, _ = ray.wait(list(pending), num_returns=1)
                for ref in done:
                    i = pending.pop(ref)
                    try:
                        metrics, error, seconds, host = ray.get(ref)
                    except ray.exceptions.RayError as exc:
                        if _crashed(ray, exc) and attempts[i] < ATTEMPTS:
                            submit(i)
                            continue
                        first = " ".join(str(exc).split())[:200]
                        what = "its worker died twice" if _crashed(ray, exc) else f"Ray: {type(exc).__name__}"
                        metrics, error, seconds, host = {}, f"{what} ({first})", time.perf_counter() - started[i], ""
                    yield Outcome(i, metrics, error, seconds, host, attempts[i])
        finally:
            for ref in pending:
                with contextlib.suppress(Exception):
                    ray.cancel(ref, force=True)
            if joined:
                ray.shutdown()


def make_engine(engine: str, *, workers: int = 1, address: str | None = None, threads: int | None = None) -> LocalEngine | RayEngine:
    """The engine named ``engine`` (``local`` or ``ray``)."""
    if engine == "local":
        if address is not None:
            raise ConfigError("--address names a Ray cluster: it needs --engine ray")
        return LocalEngine(workers, threads)
    if engine == "ray":
        return RayEngine(address, workers)
    from ...core.errors import UnknownNameError

    raise UnknownNameError("engine (--engine)", engine, ENGINES)


__all__ = ["ATTEMPTS", "ENGINES", "LocalEngine", "Outcome", "RayEngine", "connect", "default_threads", "make_engine",
           "start_local_cluster"]  # fmt: skip
