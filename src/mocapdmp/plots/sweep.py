"""The sweep figure: a metric against the values of one swept setting, the spread over folds as bars."""

from __future__ import annotations

from collections.abc import Mapping, Sequence
import numpy as np

from .charts import COLOURS


def plot_sweep(  # type: ignore[no-untyped-def]
    ax,
    values: Sequence[str],
    lines: Mapping[str, tuple[np.ndarray, np.ndarray]],
    *,
    key: str,
    metric: str,
    best: tuple[str, str] | None = None,
) -> None:
    """Draw ``metric`` against ``key``'s values: one line per combination of the other settings.

    Parameters
    ----------
    values
        The key's values as text, in the grid's order (the x positions).
    lines
        ``{label: (mean, spread)}``, arrays of shape ``(len(values),)``: the
        mean over folds and its spread (NaN where no cell worked); the label
        names the other settings ("" when there are none).
    best
        ``(label, value)``: the line of the best setting's other settings and
        its value of ``key``, marked with a star; or None.
    """
    x = np.arange(len(values))
    for i, (label, (mean, spread)) in enumerate(lines.items()):
        colour = COLOURS[i % len(COLOURS)]
        ax.errorbar(x, mean, yerr=spread, color=colour, marker="o", ms=4, capsize=3, lw=1.2, label=label or None)
    if best is not None and best[0] in lines and best[1] in values:
        j = list(values).index(best[1])
        y = lines[best[0]][0][j]
        if np.isfinite(y):
            ax.plot([j], [y], marker="*", ms=14, color="gold", mec="black", zorder=5,
                    label="best (chosen on the validation folds)")  # fmt: skip
    ax.set_xticks(x, list(values), rotation=30 if max((len(v) for v in values), default=0) > 6 else 0, fontsize=7)
    ax.set_xlabel(key)
    ax.set_ylabel(f"{metric} (degrees)")
    ax.grid(alpha=0.3)
    if any(lines) or best is not None:
        ax.legend(fontsize=6)

