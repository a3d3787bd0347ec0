"""What a sweep runs: the grid of settings, the folds, the metrics and the seeds, parsed from text and checked.

A *cell* is one setting of the grid (a value for each swept key), one fold
and one seed: a model trained on the fold's training trials and scored on
its held-out ones. Nothing here trains or imports torch.

Folds (``--folds``):

- ``K`` (a whole number >= 2): stratified by label; the i-th trial of each
  label, in the order of the dataset file, is held out in fold ``i mod K``.
- ``loo``: leave one trial out; fold i holds out the i-th trial.
- ``by-style``: one fold per style, the part of a ``LABEL_STYLE_NNN`` name
  between the label and the number (Bandai-Namco's ``walk_happy_001``:
  ``happy``); every trial of a style is held out together.

Every fold must hold out a trial and leave each label a trial to train on.
"""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ...core.errors import ConfigError, UnknownNameError
from ...core.motion import Motion
from ...core.options import split_pairs

METRIC_KINDS = ("rollout", "observe", "reconstruct")
"""``rollout`` (free rollout from each trial's first state), ``observe:K`` (the first K frames given),
``reconstruct:GROUP`` or ``reconstruct:GROUP:METHOD`` (GROUP missing in every frame)."""
FOLD_KINDS = ("K", "loo", "by-style")
RUNTIME_KEYS = ("runtime.seed", "runtime.device", "runtime.threads")
"""Settings that say how a cell runs, not what it trains: never swept (``--seeds`` gives the seed)."""


@dataclass(frozen=True)
class Metric:
    """One score of a cell, lower is better: mean over the held-out trials of their mean per-channel RMSE (degrees).

    Attributes
    ----------
    name : str
        As given and stored (``rollout``, ``observe:10``, ``reconstruct:right-leg``).
    kind : str
        One of :data:`METRIC_KINDS`.
    observe : int
        ``observe:K``: the frames given to the model.
    missing : str
        ``reconstruct``: the bone, channel or group taken away.
    method : str or None
        ``reconstruct``: the method (None: ``reconstruct``'s default).
    """

    name: str
    kind: str
    observe: int = 0
    missing: str = ""
    method: str | None = None


def parse_metric(text: str) -> Metric:
    """``rollout``, ``observe:K`` or ``reconstruct:GROUP[:METHOD]`` to a :class:`Metric`."""
    parts = [p.strip() for p in text.strip().split(":")]
    kind = parts[0]
    if kind not in METRIC_KINDS:
        raise UnknownNameError("metric (--metric)", kind, ["rollout", "observe:K", "reconstruct:GROUP"])
    if kind == "rollout":
        if len(parts) != 1:
            raise ConfigError(f"--metric {text!r}: rollout takes no argument")
        return Metric(name="rollout", kind=kind)
    if kind == "observe":
        if len(parts) != 2 or not parts[1].isdigit() or int(parts[1]) < 1:
            raise ConfigError(f"--metric {text!r}: expected observe:K with K frames given, a whole number >= 1")
        return Metric(name=f"observe:{int(parts[1])}", kind=kind, observe=int(parts[1]))
    if len(parts) not in (2, 3) or not parts[1] or (len(parts) == 3 and not parts[2]):
        raise ConfigError(f"--metric {text!r}: expected reconstruct:GROUP or reconstruct:GROUP:METHOD (reconstruct:right-leg)")
    method = parts[2] if len(parts) == 3 else None
    return Metric(name=":".join(parts), kind=kind, missing=parts[1], method=method)


def parse_metrics(texts: Sequence[str]) -> tuple[Metric, ...]:
    """Every ``--metric`` (default ``rollout``), each once."""
    metrics = [parse_metric(t) for t in texts] or [parse_metric("rollout")]
    names = [m.name for m in metrics]
    if len(set(names)) != len(names):
        raise ConfigError(f"--metric {next(n for n in names if names.count(n) > 1)!r} is given twice")
    return tuple(metrics)


def parse_seeds(text: str | Sequence[int] | None) -> tuple[int, ...]:
    """``0,1,2`` (or ``0-4``) to seeds; default ``(0,)``."""
    if text is None:
        return (0,)
    if not isinstance(text, str):
        seeds = [int(s) for s in text]
    else:
        seeds = []
        for part in (p.strip() for p in text.split(",")):
            m = re.fullmatch(r"(\d+)(?:-(\d+))?", part)
            if not m:
                raise ConfigError(f"--seeds {text!r}: expected whole numbers such as 0,1,2 or 0-4")
            lo, hi = int(m.group(1)), int(m.group(2) or m.group(1))
            if hi < lo:
                raise ConfigError(f"--seeds {text!r}: {part} counts down")
            seeds.extend(range(lo, hi + 1))
    if not seeds or len(set(seeds)) != len(seeds):
        raise ConfigError(f"--seeds {text!r}: expected distinct seeds")
    return tuple(seeds)


def _config_class():  # type: ignore[no-untyped-def]
    from ...models import TrainConfig  # the configuration type every command shares; imports no torch

    return TrainConfig


def _json_value(value: Any) -> Any:
    return list(value) if isinstance(value, tuple) else value


def parse_grid(items: Sequence[str]) -> dict[str, tuple[Any, ...]]:
    """``["dmp.basis=10,20", "network.latent=3,5"]`` to ``{"dmp.basis": (10, 20), ...}``, typed.

    The keys are those of ``train --set``; each value is checked as ``--set``
    checks it. A value that holds commas itself (``network.layers``) is
    given with ``;`` between the values: ``network.layers=60,42,25,5;36,20,5``.
    """
    TrainConfig = _config_class()
    grid: dict[str, tuple[Any, ...]] = {}
    for key, text in split_pairs(items, option="--grid").items():
        if key in RUNTIME_KEYS:
            raise ConfigError(f"--grid {key}: {'give the seeds with --seeds' if key == 'runtime.seed' else 'how a cell runs is not swept'}")
        sep = ";" if ";" in text else ","
        raw = [v.strip() for v in text.split(sep) if v.strip()]
        if not raw:
            raise ConfigError(f"--grid {key}={text!r}: expected values, e.g. --grid dmp.basis=10,20")
        values = []
        for v in raw:
            config = TrainConfig().with_values({key: v}, what="--grid")
            name = TrainConfig.by_dotted().get(key)
            values.append(_json_value(getattr(config, name.name)) if name is not None else v)
        if len({json.dumps(v) for v in values}) != len(values):
            raise ConfigError(f"--grid {key}={text!r}: a value is given twice")
        if key in grid:
            raise ConfigError(f"--grid {key} is given twice")
        grid[key] = tuple(values)
    return grid


def settings(grid: Mapping[str, Sequence[Any]]) -> list[dict[str, Any]]:
    """Every combination of the grid's values, the first key slowest (one empty setting for an empty grid)."""
    keys = list(grid)
    return [dict(zip(keys, combo)) for combo in itertools.product(*(grid[k] for k in keys))]


def base_config(overrides: Sequence[str] = ()) -> Any:
    """The fixed settings of every cell: the defaults with ``--set`` overrides (a TrainConfig)."""
    TrainConfig = _config_class()
    config = TrainConfig().with_values(split_pairs(overrides, option="--set"), what="--set")
    return config


def identity(config: Any) -> dict[str, Any]:
    """What a configuration trains, as JSON: every setting but those of how it runs (seed, device, threads)."""
    data = dict(config.to_json())
    for key in ("seed", "device", "threads"):
        data.pop(key, None)
    return data


# --- folds ---------------------------------------------------------------------


def style_of(motion: Motion) -> str | None:
    """The style of a ``LABEL_STYLE_NNN`` motion name (``walk_happy_001``: ``happy``), or None."""
    if not motion.label or not motion.name.startswith(motion.label + "_"):
        return None
    style = re.sub(r"_\d+$", "", motion.name[len(motion.label) + 1 :])
    return style or None


def make_folds(motions: Sequence[Motion], spec: str | int) -> tuple[tuple[str, ...], ...]:
    """The held-out trials (motion names) of each fold (see the module docstring)."""
    text = str(spec).strip()
    names = [m.name for m in motions]
    if len(set(names)) != len(names):
        raise ConfigError("the sweep's motions need distinct names")
    if text == "loo":
        folds = [[m.name] for m in motions]
    elif text == "by-style":
        styles: dict[str, list[str]] = {}
        for m in motions:
            style = style_of(m)
            if style is None:
                raise ConfigError(f"--folds by-style: motion {m.name!r} has no style in its name (expected LABEL_STYLE_NNN, "
                                  "such as walk_happy_001)")  # fmt: skip
            styles.setdefault(style, []).append(m.name)
        folds = list(styles.values())
    elif text.isdigit():
        k = int(text)
        if k < 2:
            raise ConfigError(f"--folds {text}: expected at least 2 folds")
        folds = [[] for _ in range(k)]
        seen: dict[str | None, int] = {}
        for m in motions:
            i = seen.get(m.label, 0)
            seen[m.label] = i + 1
            folds[i % k].append(m.name)
    else:
        raise UnknownNameError("fold scheme (--folds)", text, ["K (a whole number)", "loo", "by-style"])
    by_name = {m.name: m for m in motions}
    labels = {m.label for m in motions}
    for i, held in enumerate(folds):
        if not held:
            raise ConfigError(f"--folds {text}: fold {i} holds out no trial (there are {len(motions)} trials: use fewer folds)")
        left = {by_name[n].label for n in names if n not in held}
        lost = sorted(str(lab) for lab in labels - left)
        if lost:
            raise ConfigError(f"--folds {text}: fold {i} holds out every {lost[0]!r} trial, leaving none to train on "
                              f"(each label needs two trials or more)")  # fmt: skip
    return tuple(tuple(f) for f in folds)


def default_validation(n_folds: int) -> tuple[int, ...]:
    """The folds the best setting is chosen on by default: the first half (rounded up), so that the rest report it."""
    return tuple(range((n_folds + 1) // 2)) if n_folds > 1 else (0,)


def parse_validation(text: str | None, n_folds: int) -> tuple[int, ...]:
    """``--validate 0,1`` to fold numbers (default :func:`default_validation`)."""
    if text is None:
        return default_validation(n_folds)
    try:
        folds = tuple(sorted({int(p) for p in text.split(",") if p.strip()}))
    except ValueError:
        raise ConfigError(f"--validate {text!r}: expected fold numbers such as 0,1") from None
    bad = [f for f in folds if not 0 <= f < n_folds]
    if not folds or bad:
        raise ConfigError(f"--validate {text!r}: folds are numbered 0 to {n_folds - 1}")
    return folds


def data_digest(motions: Sequence[Motion]) -> str:
    """SHA-256 of the motions a sweep trains and scores on: names, labels, frame rates, channels and values."""
    h = hashlib.sha256()
    for m in motions:
        h.update(json.dumps([m.name, m.label, float(m.fps), list(m.channels)]).encode("utf-8"))
        h.update(np.ascontiguousarray(m.values, dtype="<f8").tobytes())
    return h.hexdigest()


__all__ = ["FOLD_KINDS", "METRIC_KINDS", "Metric", "base_config", "data_digest", "default_validation", "identity",
           "make_folds", "parse_grid", "parse_metric", "parse_metrics", "parse_seeds", "parse_validation", "settings",
           "style_of"]  # fmt: skip
