"""The ``mocapdmp`` command line: the only code that imports typer or rich.

Ctrl-C while the command starts (importing typer, numpy, h5py, which the
console script does when it imports this package) ends in one line and exit
code 130, like Ctrl-C anywhere else, instead of a traceback.

``mocapdmp.cli.app`` is the Typer application with every command (for
``typer.testing.CliRunner`` and for embedding); the console script imports
only the module of the command it runs (see :mod:`mocapdmp.cli.commands`).
"""

from __future__ import annotations

import sys
from typing import Any


def _redeliver_interrupts(unraisable: Any, _default: Any = sys.unraisablehook) -> None:
    """Ctrl-C that lands in a finaliser or a weakref callback (which Python only reports as ignored) is delivered again.

    Python cannot raise from those callbacks: it would print "Exception
    ignored in ..." with a traceback and go on as if the key had never been
    pressed. Simulating the signal once more, a moment later from another
    thread (in this one it would land in the same callback), lets it arrive
    where the command can act on it (one line, exit 130, files whole).
    """
    if isinstance(unraisable.exc_value, KeyboardInterrupt) or unraisable.exc_type is KeyboardInterrupt:
        import _thread
        import signal
        import threading

        timer = threading.Timer(0.01, _thread.interrupt_main, args=(signal.SIGINT,))
        timer.daemon = True
        timer.start()
        return
    _default(unraisable)


sys.unraisablehook = _redeliver_interrupts

try:
    from .commands import run
except KeyboardInterrupt:
    sys.stderr.write("error: interrupted; no file was changed\n")
    raise SystemExit(130) from None


def main() -> None:
    """Entry point of the ``mocapdmp`` console script."""
    try:
        run()
    except KeyboardInterrupt:
        # outside a command body: typer building the commands, or after the command
        try:
            from ._common import error_line, interrupted_message

            error_line(interrupted_message())
        except BaseException:  # noqa: BLE001 - a second Ctrl-C here still ends in one line
            sys.stderr.write("error: interrupted\n")
        sys.exit(130)
    finally:
        # The command has finished (or reported its interruption). The
        # interpreter restores the default SIGINT action while it shuts down,
        # so a Ctrl-C now would kill the process (exit -2) after its files
        # were written; an ignored SIGINT stays ignored.
        import signal

        signal.signal(signal.SIGINT, signal.SIG_IGN)


def __getattr__(name: str) -> Any:
    if name == "app":
        from .commands import full_app

        return full_app()
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")


__all__ = ["app", "main"]
