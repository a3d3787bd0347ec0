"""Running the CLI in-process."""

from __future__ import annotations

from typer.testing import CliRunner

from mocapdmp.cli import app

runner = CliRunner()


def run(*args: object):  # type: ignore[no-untyped-def]
    """Invoke ``mocapdmp ARGS``; returns the click Result (exit_code, stdout, stderr)."""
    return runner.invoke(app, [str(a) for a in args], catch_exceptions=False, env={"COLUMNS": "200"})
