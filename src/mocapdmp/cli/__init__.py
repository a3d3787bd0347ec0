"""The ``mocapdmp`` command line: the only code that imports typer or rich."""

from .app import app, main

__all__ = ["app", "main"]
