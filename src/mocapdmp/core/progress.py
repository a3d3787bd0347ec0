"""Progress events: how long operations report without printing.

A service takes ``progress``, a callable that receives events; the CLI
draws them, tests record them, and the default does nothing. Raising
``KeyboardInterrupt`` from the callback stops training the way Ctrl-C does.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field


@dataclass(frozen=True)
class TrainStep:
    """One reported training step.

    Attributes
    ----------
    step : int
        Steps done so far (1-based), counting any resumed ones.
    total : int
        Steps this run will reach.
    losses : dict of str to float
        The loss components at this step (``total`` included).
    seconds : float
        Wall time since this run started.
    """

    step: int
    total: int
    losses: dict[str, float] = field(default_factory=dict)
    seconds: float = 0.0


Progress = Callable[[TrainStep], None]


def no_progress(event: TrainStep) -> None:
    """The default reporter: does nothing."""
