"""What every command shares: consoles, error mapping, small parsers."""

from __future__ import annotations

import contextlib
import functools
import json
from collections.abc import Callable, Iterator
from typing import Any, TypeVar

import typer
from rich.console import Console

from ..core.errors import MocapDmpError

out = Console(highlight=False, soft_wrap=True)
err = Console(stderr=True, highlight=False, soft_wrap=True)

F = TypeVar("F", bound=Callable[..., Any])


def fail(message: str, code: int = 1) -> typer.Exit:
    """Print one red line on stderr; return the exit to raise."""
    err.print(f"error: {message}", style="bold red", markup=False)
    return typer.Exit(code)


@contextlib.contextmanager
def user_errors() -> Iterator[None]:
    """Map a :class:`MocapDmpError` to one red line and exit code 1; Ctrl-C to 130."""
    try:
        yield
    except MocapDmpError as exc:
        raise fail(str(exc)) from None
    except KeyboardInterrupt:
        raise fail("interrupted; no file was changed", 130) from None


def command(func: F) -> F:
    """Wrap a command body in :func:`user_errors`."""

    @functools.wraps(func)
    def wrapper(*args: Any, **kwargs: Any) -> Any:
        with user_errors():
            return func(*args, **kwargs)

    return wrapper  # type: ignore[return-value]


def print_json(obj: object) -> None:
    """One JSON object on stdout, nothing else."""
    typer.echo(json.dumps(obj, indent=None, sort_keys=False, allow_nan=False))
