"""A warm process that runs ``mocapdmp`` commands (and example scripts) for the document and example tests, in forks.

test_docs.py runs every command of README.md and docs/guide.md as written,
in bash; about a hundred commands, and most of their time on 2 cores was
Python importing the same libraries again (numpy, scipy, h5py, matplotlib:
0.7-1.3 s a command; torch: 2 s more for each training). The server here
imports those third-party libraries once (never mocapdmp itself, so that
each command imports the package and reads its environment afresh, as a
new process does) and then, for each command, forks: the child takes the
caller's working folder, environment, standard input, output and error
(passed as file descriptors), runs ``mocapdmp.cli.main`` with its
arguments (or an example script as ``__main__``), and sends back its exit
status. The ``mocapdmp`` that bash finds on PATH (:func:`install_client`)
is a small client that hands its arguments and descriptors to the server
and exits with that status.

What the fork does not reproduce, the rest of the suite checks with real
processes: the installed console script (tests/cli/test_processes.py,
CI's ``mocapdmp demo``), start-up without torch (test_model_commands.py,
dynamics/test_commands.py), signals and interrupted writes
(test_processes.py). The server never runs torch, so the forks inherit no
thread pool.

Usage: ``python -m tests.forkserver SOCKET`` (started by :func:`serve`).
"""

from __future__ import annotations

import json
import os
import signal
import socket
import struct
import subprocess
import sys
import time
from collections.abc import Iterator, Mapping
from contextlib import contextmanager
from dataclasses import dataclass
from pathlib import Path

WARM = ("numpy", "scipy.linalg", "scipy.optimize", "scipy.interpolate", "scipy.signal", "h5py", "rich.console",
        "rich.progress", "typer", "click", "matplotlib.figure", "matplotlib.backends.backend_agg", "PIL.Image",
        "torch", "mujoco", "filelock")  # fmt: skip
"""Third-party modules the server imports before it forks (what the commands spend their start-up on)."""

SOCKET_ENV = "MOCAPDMP_TEST_FORKSERVER"

CLIENT = '''#!{python} -S
# {name}, as the document and example tests run it: it runs in a fork of the warm server (tests/forkserver.py).
import json, os, socket, struct, sys
conn = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
conn.connect(os.environ["{env}"])
request = {{"argv": sys.argv[1:], "cwd": os.getcwd(), "env": dict(os.environ), "script": {script}}}
header = json.dumps(request).encode()
socket.send_fds(conn, [struct.pack("!I", len(header)) + header], [0, 1, 2])
status = b""
while len(status) < 4:
    chunk = conn.recv(4 - len(status))
    if not chunk:
        sys.stderr.write("mocapdmp (test fork server): the command's process died without an exit status\\n")
        sys.exit(1)
    status += chunk
sys.exit(struct.unpack("!i", status)[0])
'''


def install_client(folder: Path) -> Path:
    """Write the clients into ``folder``: ``mocapdmp`` (put the folder first on PATH) and ``python-script``.

    ``python-script SCRIPT ARGS`` runs a Python script as ``python SCRIPT
    ARGS`` would (``__main__``, its folder first on ``sys.path``). Returns
    the folder.
    """
    folder.mkdir(parents=True, exist_ok=True)
    for name, script in (("mocapdmp", "False"), ("python-script", "True")):
        path = folder / name
        path.write_text(CLIENT.format(python=sys.executable, env=SOCKET_ENV, name=name, script=script))
        path.chmod(0o755)
    return folder


@dataclass(frozen=True)
class Commands:
    """How a test starts ``mocapdmp`` and example scripts: through a running server's clients, or as real processes.

    ``Commands()`` (no folder) is the real thing: where there is no ``fork``
    (Windows) the tests run their commands so, with the same assertions.
    """

    folder: Path | None = None
    socket: Path | None = None

    def environment(self, env: Mapping[str, str]) -> dict[str, str]:
        """``env`` with the clients' folder first on PATH and the server's socket (unchanged for real processes)."""
        out = dict(env)
        if self.folder is not None:
            out[SOCKET_ENV] = str(self.socket)
            out["PATH"] = os.pathsep.join([str(self.folder), out.get("PATH", "")])
        return out

    def python(self) -> list[str]:
        """The command that runs ``SCRIPT ARGS`` as ``python SCRIPT ARGS`` would."""
        return [sys.executable] if self.folder is None else [str(self.folder / "python-script")]


@contextmanager
def serve(socket_path: Path, env: dict[str, str]) -> Iterator[None]:
    """The server running on ``socket_path`` (started with ``env``) for the duration of the block."""
    root = Path(__file__).resolve().parents[1]
    proc = subprocess.Popen([sys.executable, "-m", "tests.forkserver", str(socket_path)], cwd=root, env=env,
                            stdin=subprocess.DEVNULL)  # fmt: skip
    try:  # stopped with SIGTERM and waited for, so that its CPU time and its commands' count in the caller's
        deadline = time.monotonic() + 600  # a hang guard: it is ready as soon as its imports are done
        while not socket_path.exists():
            if proc.poll() is not None:
                raise RuntimeError(f"the test fork server exited with {proc.returncode} before listening")
            if time.monotonic() > deadline:
                raise RuntimeError("the test fork server did not start")
            time.sleep(0.02)
        yield
    finally:
        proc.terminate()
        proc.wait()


def _receive(conn: socket.socket) -> tuple[dict, list[int]]:
    msg, fds, _, _ = socket.recv_fds(conn, 1 << 20, 3)
    (size,) = struct.unpack("!I", msg[:4])
    body = msg[4:]
    while len(body) < size:
        chunk = conn.recv(size - len(body))
        if not chunk:
            raise ConnectionError("the client went away")
        body += chunk
    return json.loads(body), fds


def _run_command(conn: socket.socket, request: dict, fds: list[int]) -> None:
    """In the fork: become the command's process, run it, send its exit status; never returns."""
    import atexit
    import io

    code = 1
    try:
        signal.signal(signal.SIGCHLD, signal.SIG_DFL)
        signal.signal(signal.SIGINT, signal.default_int_handler)
        signal.signal(signal.SIGTERM, signal.SIG_DFL)
        for target, fd in enumerate(fds):
            os.dup2(fd, target)
            os.close(fd)
        os.chdir(request["cwd"])
        os.environ.clear()
        os.environ.update(request["env"])
        sys.stdin = io.TextIOWrapper(open(0, "rb", closefd=False), encoding="utf-8")
        sys.stdout = io.TextIOWrapper(open(1, "wb", closefd=False), encoding="utf-8", line_buffering=os.isatty(1))
        sys.stderr = io.TextIOWrapper(open(2, "wb", closefd=False), encoding="utf-8", errors="backslashreplace",
                                      line_buffering=True)  # fmt: skip
        try:
            if request.get("script"):
                import runpy

                sys.argv = list(request["argv"])
                sys.path.insert(0, str(Path(sys.argv[0]).resolve().parent))
                runpy.run_path(sys.argv[0], run_name="__main__")
            else:
                sys.argv = ["mocapdmp", *request["argv"]]
                from mocapdmp.cli import main

                main()
            code = 0
        except SystemExit as exc:
            if exc.code is None or isinstance(exc.code, int):
                code = exc.code or 0
            else:
                print(exc.code, file=sys.stderr)
                code = 1
        except KeyboardInterrupt:
            code = 128 + signal.SIGINT
        atexit._run_exitfuncs()
    except BaseException:  # the server's own failure, reported as a process would report it
        import traceback

        traceback.print_exc()
        code = 1
    finally:
        for stream in (sys.stdout, sys.stderr):
            try:
                stream.flush()
            except Exception:
                pass
        try:
            conn.sendall(struct.pack("!i", code))
        finally:
            os._exit(code)


def main(socket_path: str) -> None:
    import importlib

    for name in WARM:
        importlib.import_module(name)

    def reap(signum: int, frame: object) -> None:
        # each finished command waited for, so that its CPU time counts in this process's children, and so in
        # the suite's (benchmarks/suite_time.py reads it)
        try:
            while os.waitpid(-1, os.WNOHANG)[0]:
                pass
        except ChildProcessError:
            pass

    signal.signal(signal.SIGCHLD, reap)
    listener = socket.socket(socket.AF_UNIX, socket.SOCK_STREAM)
    partial = socket_path + ".tmp"
    listener.bind(partial)
    listener.listen(16)
    os.rename(partial, socket_path)  # the socket appears when the server is ready
    while True:
        conn, _ = listener.accept()
        try:
            request, fds = _receive(conn)
        except (OSError, ValueError):
            conn.close()
            continue
        if os.fork() == 0:
            listener.close()
            _run_command(conn, request, fds)
        conn.close()
        for fd in fds:
            os.close(fd)


if __name__ == "__main__":
    main(sys.argv[1])
