"""Figures and stick-figure animations.

Every function draws on matplotlib objects it is given or creates through
:mod:`matplotlib.figure` (never pyplot), so nothing depends on a display
and matplotlib is imported only when a figure is drawn.
"""

from .charts import (
    new_figure,
    plot_forcing,
    plot_interpolation,
    plot_joints,
    plot_latent,
    plot_loss,
    plot_reconstruction,
    plot_rmse,
    save_figure,
)
from .render import VIEWS, render_motion

__all__ = [
    "VIEWS",
    "new_figure",
    "plot_forcing",
    "plot_interpolation",
    "plot_joints",
    "plot_latent",
    "plot_loss",
    "plot_reconstruction",
    "plot_rmse",
    "render_motion",
    "save_figure",
]
