"""Model services: train, load, evaluate, generate."""

from __future__ import annotations

from collections.abc import Sequence
import time
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from ..core.dataset import Dataset
from ..core.errors import ConfigError
from ..core.motion import Motion
from ..core.progress import Progress
from ..io import read_checkpoint, write_checkpoint
from ..io.atomic import check_writable
from ..models import Model, TrainConfig, model_class, model_from_checkpoint, prepare


@dataclass(frozen=True)
class TrainResult:
    model: Model
    path: Path | None
    seconds: float

    @property
    def interrupted(self) -> bool:
        return bool(getattr(self.model, "interrupted", False))


def train(
    data: Dataset | Sequence[Motion],
    config: TrainConfig,
    progress: Progress | None = None,
    resume: Model | None = None,
) -> Model:
    """Train a model of kind ``config.model`` on motions.

    Parameters
    ----------
    data
        A dataset or motions; motions with the same label are one movement.
    config
        Model kind and settings.
    progress
        Called with a :class:`mocapdmp.core.TrainStep` after each training
        step; raising ``KeyboardInterrupt`` in it stops training as Ctrl-C
        does (the model trained so far is returned, ``interrupted`` set).
    resume
        A model of the same kind to continue training (``config.steps`` more steps).

    Returns
    -------
    Model
        With ``notes`` on how the data was prepared (resampling).
    """
    motions = data.motions if isinstance(data, Dataset) else tuple(data)
    if resume is not None:
        config = config.replace(channels=resume.channels) if not config.channels else config
    prepared = prepare(motions, config)
    model = model_class(config.model).train(prepared, config, progress, resume)
    model.notes = prepared.notes
    model.training_frames = prepared.frames  # for the reconstruction baselines (nearest, pca, mean)
    return model


def train_to_file(
    data: Dataset | Sequence[Motion],
    config: TrainConfig,
    out: str | PathLike[str],
    *,
    force: bool = False,
    progress: Progress | None = None,
    resume: Model | None = None,
) -> TrainResult:
    """Train and write the checkpoint atomically (checked writable before training starts).

    Interrupted training (Ctrl-C) still writes a valid checkpoint of what was
    trained, which ``resume`` continues.
    """
    path = Path(out)
    check_writable(path, force=force)
    t = time.perf_counter()
    model = train(data, config, progress, resume)
    seconds = time.perf_counter() - t
    write_checkpoint(path, model.to_checkpoint(), force=force)
    return TrainResult(model=model, path=path, seconds=seconds)


def resume_config(model: Model, *, steps: int | None = None, device: str | None = None) -> TrainConfig:
    """The configuration to continue training ``model``: its own, with new steps or device."""
    config = model.config
    changes: dict[str, Any] = {}
    if steps is not None:
        changes["steps"] = steps
    if device is not None:
        changes["device"] = device
    return config.replace(**changes)


def load_model(path: str | PathLike[str]) -> Model:
    """Read a checkpoint file into its model."""
    return model_from_checkpoint(read_checkpoint(path))


def save_model(model: Model, path: str | PathLike[str], *, force: bool = False) -> Path:
    return write_checkpoint(path, model.to_checkpoint(), force=force)


@dataclass(frozen=True)
class MotionScore:
    name: str
    label: str
    frames: int
    rmse_deg: dict[str, float]
    mean_rmse_deg: float
    max_rmse_deg: float


@dataclass(frozen=True)
class Evaluation:
    motions: tuple[MotionScore, ...]
    mean_rmse_deg: float
    notes: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {
            "motions": {
                s.name: {
                    "label": s.label,
                    "rmse_deg": s.rmse_deg,
                    "mean_rmse_deg": s.mean_rmse_deg,
                    "max_rmse_deg": s.max_rmse_deg,
                    "frames": s.frames,
                }
                for s in self.motions
            },
            "mean_rmse_deg": self.mean_rmse_deg,
        }


def to_degrees(values: np.ndarray, model: Model) -> np.ndarray:
    if model.skeleton.units.angle == "rad":
        rot = np.array([c.split(".", 1)[1].lower() in ("rx", "ry", "rz") for c in model.channels])
        values = values.copy()
        values[..., rot] = np.degrees(values[..., rot])
    return values


def per_channel_rmse(truth: np.ndarray, generated: np.ndarray) -> np.ndarray:
    """RMSE over frames for each channel, shape (C,)."""
    return np.sqrt(np.mean((np.asarray(truth) - np.asarray(generated)) ** 2, axis=0))


def evaluate(model: Model, motions: Sequence[Motion], *, goal: str = "own") -> Evaluation:
    """Free-rollout RMSE per channel (degrees) for each motion, the mean over channels and the max.

    The overall ``mean_rmse_deg`` is the mean of the motions' means.
    """
    if not motions:
        raise ConfigError("no motions to evaluate")
    scores = []
    notes: list[str] = []
    for m in motions:
        rep = model.reproduce(m, goal=goal)
        notes.extend(rep.notes)
        rmse = per_channel_rmse(to_degrees(rep.truth, model), to_degrees(rep.generated, model))
        scores.append(
            MotionScore(
                name=m.name, label=rep.label, frames=int(rep.truth.shape[0]),
                rmse_deg={c: float(v) for c, v in zip(rep.channels, rmse)},
                mean_rmse_deg=float(rmse.mean()), max_rmse_deg=float(rmse.max()),
            )  # fmt: skip
        )
    return Evaluation(
        motions=tuple(scores), mean_rmse_deg=float(np.mean([s.mean_rmse_deg for s in scores])), notes=tuple(notes)
    )


@dataclass(frozen=True)
class GenerateResult:
    motion: Motion
    path: Path


def generate_to_file(
    model: Model,
    out: str | PathLike[str],
    *,
    label: str | None = None,
    frames: int | None = None,
    tau: float | None = None,
    cycles: float | None = None,
    name: str | None = None,
    force: bool = False,
) -> GenerateResult:
    """Generate a complete motion and write it (AMC or dataset file)."""
    from .outputs import check_motion_output, write_motion_output

    check_motion_output(out)
    motion = model.generate(label, frames=frames, tau=tau, cycles=cycles, name=name)
    return GenerateResult(motion=motion, path=write_motion_output(motion, out, force=force))
