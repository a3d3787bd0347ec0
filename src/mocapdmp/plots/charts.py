"""The research's figures, as functions of arrays (the services compute the arrays)."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import Any

import numpy as np

COLOURS = ["#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#8c564b", "#e377c2", "#17becf"]


def new_figure(width: float = 8.0, height: float = 4.5, **kwargs: Any):  # type: ignore[no-untyped-def]
    """A matplotlib Figure on the Agg canvas (no display needed)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    kwargs.setdefault("layout", "constrained")
    fig = Figure(figsize=(width, height), **kwargs)
    FigureCanvasAgg(fig)
    return fig


def save_figure(fig, path: Path) -> Path:  # type: ignore[no-untyped-def]
    """Save by the suffix (png, pdf, svg) to ``path``."""
    fig.savefig(path, dpi=120)
    return path


def plot_loss(ax, history: Mapping[str, np.ndarray], title: str) -> None:  # type: ignore[no-untyped-def]
    """Loss components over training steps (the research's Figure 5.1)."""
    for i, (name, values) in enumerate(history.items()):
        v = np.asarray(values, dtype=np.float64)
        if v.size:
            ax.plot(np.arange(1, v.size + 1), v, label=name, color=COLOURS[i % len(COLOURS)], lw=1.2)
    ax.set_yscale("log")
    ax.set_xlabel("training step")
    ax.set_ylabel("loss (normalised units, log scale)")
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)


def plot_rmse(ax, rmse: Mapping[str, float], title: str) -> None:  # type: ignore[no-untyped-def]
    """Per-channel rollout RMSE bars with channel names (Figure 5.2)."""
    names = list(rmse)
    values = [rmse[n] for n in names]
    x = np.arange(len(names))
    ax.bar(x, values, color=COLOURS[0], label="rollout RMSE")
    ax.axhline(float(np.mean(values)), color=COLOURS[1], lw=1, ls="--", label=f"mean {np.mean(values):.2f}")
    ax.set_xticks(x, names, rotation=90, fontsize=6)
    ax.set_ylabel("RMSE (degrees)")
    ax.set_xlabel("channel")
    ax.set_title(title)
    ax.legend()
    ax.grid(axis="y", alpha=0.3)


def plot_joints(ax, fps: float, truth: np.ndarray, generated: np.ndarray, channel: str, title: str) -> None:  # type: ignore[no-untyped-def]
    """A channel's demonstration against the generated motion over time (Figure 5.43)."""
    t = np.arange(len(truth)) / fps
    ax.plot(t, truth, color=COLOURS[0], lw=1.5, label="demonstration")
    tg = np.arange(len(generated)) / fps
    ax.plot(tg, generated, color=COLOURS[1], lw=1.2, ls="--", label="generated")
    ax.set_xlabel("time (s)")
    ax.set_ylabel(f"{channel} (degrees)")
    ax.set_title(title)
    ax.legend()
    ax.grid(alpha=0.3)


def plot_forcing(axes: Sequence[Any], fps: float, target: np.ndarray, learned: np.ndarray, title: str) -> None:
    """Target force against the learned forcing term per latent dimension (Figure 5.41)."""
    t = np.arange(target.shape[0]) / fps
    for k, ax in enumerate(axes):
        ax.plot(t, target[:, k], color=COLOURS[0], lw=1.2, label="target force")
        ax.plot(t, learned[:, k], color=COLOURS[1], lw=1.2, ls="--", label="learned forcing term")
        ax.set_ylabel(f"f, dim {k + 1}")
        ax.grid(alpha=0.3)
    axes[-1].set_xlabel("time (s)")
    axes[0].set_title(title)
    axes[0].legend(fontsize=7)


def plot_latent(fig, latents: Mapping[str, np.ndarray], title: str) -> None:  # type: ignore[no-untyped-def]
    """Scatter-plot matrix of the latent dimensions, coloured by movement (Figures 3.12, 3.13).

    Each column shares its x axis (dimension ``j``) and the off-diagonal
    panels of a row their y axis (dimension ``i``; the diagonal holds a
    histogram, counts on its own y axis); tick labels only on the outer
    panels (none on the histogram of the first row), and a fixed layout instead of the constrained one (which
    measured every one of the K x K panels' labels: 2/3 of the figure's
    time at K = 8): make ``fig`` with ``layout=None``.
    """
    K = next(iter(latents.values())).shape[1]
    axes = fig.subplots(K, K, squeeze=False, sharex="col")
    for i in range(K):
        row = [axes[i][j] for j in range(K) if j != i]
        for ax in row[1:]:
            ax.sharey(row[0])
        for j in range(K):
            ax = axes[i][j]
            for c, (label, z) in enumerate(latents.items()):
                if i == j:
                    ax.hist(z[:, i], bins=20, alpha=0.5, color=COLOURS[c % len(COLOURS)], label=label)
                else:
                    ax.scatter(z[:, j], z[:, i], s=3, alpha=0.6, color=COLOURS[c % len(COLOURS)], label=label)
            ax.tick_params(labelsize=5, labelbottom=i == K - 1, labelleft=j == 0 and i > 0)
            if i == K - 1:
                ax.set_xlabel(f"z{j + 1}")
            if j == 0:
                ax.set_ylabel(f"z{i + 1}")
    axes[0][min(1, K - 1)].legend(fontsize=6, markerscale=3)
    fig.subplots_adjust(left=0.08, right=0.98, bottom=0.08, top=0.93, wspace=0.08, hspace=0.08)
    fig.suptitle(title)


def plot_interpolation(axes: Sequence[Any], fps: float, eta: np.ndarray, z: np.ndarray, title: str) -> None:
    """eta over time with the latent path of a transition (Figures 3.14, 5.77)."""
    t = np.arange(len(eta)) / fps
    axes[0].plot(t, eta, color=COLOURS[0], label="eta (0: from, 1: to)")
    axes[0].set_ylabel("eta")
    axes[0].set_title(title)
    axes[0].legend()
    axes[0].grid(alpha=0.3)
    for k in range(z.shape[1]):
        axes[1].plot(t, z[:, k], lw=1.2, color=COLOURS[k % len(COLOURS)], label=f"z{k + 1}")
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("latent value")
    axes[1].legend(fontsize=7, ncol=min(5, z.shape[1]))
    axes[1].grid(alpha=0.3)


def plot_reconstruction(  # type: ignore[no-untyped-def]
    axes, fps: float, truth: np.ndarray, filled: np.ndarray, missing: np.ndarray, channel: str, title: str
) -> None:
    """A missing channel's truth, reconstruction and error over time (Figures 5.51-5.58)."""
    t = np.arange(len(truth)) / fps
    axes[0].plot(t, truth, color=COLOURS[0], lw=1.5, label="truth")
    axes[0].plot(t, filled, color=COLOURS[1], lw=1.2, ls="--", label="reconstruction")
    if missing.any():
        lo, hi = t[np.flatnonzero(missing)[0]], t[np.flatnonzero(missing)[-1]]
        axes[0].axvspan(lo, hi, color="0.85", label="missing", zorder=0)
    axes[0].set_ylabel(f"{channel} (degrees)")
    axes[0].set_title(title)
    axes[0].legend()
    axes[0].grid(alpha=0.3)
    axes[1].plot(t, filled - truth, color=COLOURS[2], lw=1.2, label="error")
    axes[1].axhline(0, color="0.5", lw=0.8)
    axes[1].set_xlabel("time (s)")
    axes[1].set_ylabel("error (degrees)")
    axes[1].legend()
    axes[1].grid(alpha=0.3)
