"""Model services: train, load, evaluate, generate."""

from __future__ import annotations

from collections.abc import Sequence
import time
from dataclasses import dataclass, field
from os import PathLike
from pathlib import Path
from typing import Any

import numpy as np

from ..core.dataset import Dataset
from ..core.errors import ConfigError
from ..core.motion import Motion
from ..core.progress import Progress
from ..io import read_checkpoint, write_checkpoint
from ..io.atomic import check_writable, deferred_interrupts
from ..core.skeleton import is_rotation
from ..models import Model, TrainConfig, model_class, model_from_checkpoint, prepare
from ..models.generation import Blend, GoalSolution, State, blend, last_pose, solve_goal, start_state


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
        config = config.replace(channels=resume.selection) if not config.channels else config
    prepared = prepare(motions, config, coding=None if resume is None else resume.coding)
    model = model_class(config.model).train(prepared, config, progress, resume)
    model.notes = prepared.notes
    model.training_frames = prepared.frames  # for the reconstruction baselines (nearest, pca, mean)
    model.coding = prepared.coding  # BVH: how the channels code the joints' rotations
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
    with deferred_interrupts():  # a second Ctrl-C while the checkpoint is built and written must not lose it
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


def training_config(path: str | PathLike[str]) -> TrainConfig:
    """The resolved training configuration a checkpoint was trained with (no weights are loaded)."""
    return TrainConfig.from_json(read_checkpoint(path).config)


def load_model(path: str | PathLike[str]) -> Model:
    """Read a checkpoint file into its model."""
    return model_from_checkpoint(read_checkpoint(path))


def save_model(model: Model, path: str | PathLike[str], *, force: bool = False) -> Path:
    return write_checkpoint(path, model.to_checkpoint(), force=force)


@dataclass(frozen=True)
class MotionScore:
    """Free-rollout error of one motion: angle channels in degrees, others (root height, speeds) in their units."""

    name: str
    label: str
    frames: int
    rmse_deg: dict[str, float]
    mean_rmse_deg: float
    max_rmse_deg: float
    rmse_other: dict[str, float] = field(default_factory=dict)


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
                    **({"rmse_other": s.rmse_other} if s.rmse_other else {}),
                }
                for s in self.motions
            },
            "mean_rmse_deg": self.mean_rmse_deg,
        }


def to_degrees(values: np.ndarray, model: Model) -> np.ndarray:
    """Values of the model's channels with angles in degrees (a radian skeleton's converted)."""
    if model.skeleton.units.angle == "rad":
        rot = np.array([is_rotation(c) for c in model.channels])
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
        angles = {c: float(v) for c, v in zip(rep.channels, rmse) if is_rotation(c)}
        others = {c: float(v) for c, v in zip(rep.channels, rmse) if not is_rotation(c)}
        values = np.array(list(angles.values()))
        scores.append(
            MotionScore(
                name=m.name, label=rep.label, frames=int(rep.truth.shape[0]), rmse_deg=angles,
                mean_rmse_deg=float(values.mean()), max_rmse_deg=float(values.max()), rmse_other=others,
            )  # fmt: skip
        )
    return Evaluation(
        motions=tuple(scores), mean_rmse_deg=float(np.mean([s.mean_rmse_deg for s in scores])), notes=tuple(notes)
    )


@dataclass(frozen=True)
class GenerateResult:
    """A generated motion, where it was written, and the goal solver's report (if a goal was requested)."""

    motion: Motion
    path: Path
    goal: GoalSolution | None = None
    start: str | None = None


def _start(model: Model, start_from: str | None, *, asf: Any, fps: float | None) -> State | None:
    """The start state ``--start-from`` names: a movement label, or a motion (file or FILE.h5:MOTION)."""
    if start_from is None:
        return None
    if start_from in model.movements:
        return start_state(model, start_from)
    from .inputs import load_motion

    return start_state(model, load_motion(start_from, asf=asf, fps=fps))


def _goal_pose(
    model: Model, *, goal_from: str | None, goal: dict[str, float] | None, asf: Any, fps: float | None
) -> dict[str, float]:
    """The requested goal pose: every modelled angle of a motion's last frame, and/or single channels."""
    pose: dict[str, float] = {}
    if goal_from is not None:
        from .inputs import load_motion

        pose.update(last_pose(model, load_motion(goal_from, asf=asf, fps=fps)))
    if goal:
        pose.update(goal)
    return pose


def generate_to_file(
    model: Model,
    out: str | PathLike[str],
    *,
    label: str | None = None,
    frames: int | None = None,
    tau: float | None = None,
    cycles: float | None = None,
    start_from: str | None = None,
    goal_from: str | None = None,
    goal: dict[str, float] | None = None,
    name: str | None = None,
    asf: Any = None,
    fps: float | None = None,
    force: bool = False,
) -> GenerateResult:
    """Generate a complete motion and write it (AMC or dataset file).

    Parameters
    ----------
    start_from
        Start from another movement's stored state (a label) or a motion's first frames.
    goal_from, goal
        A goal pose in joint space (a motion's last frame, and/or channel values in degrees);
        solved for the latent goal whose decoding matches it best.
    """
    from .outputs import check_motion_output, write_motion_output

    check_motion_output(out)
    mv = model.movement(label)
    start = _start(model, start_from, asf=asf, fps=fps)
    solution = None
    pose = _goal_pose(model, goal_from=goal_from, goal=goal, asf=asf, fps=fps)
    if pose:
        solution = solve_goal(model, mv.label, pose)
    motion = model.generate(
        mv.label, frames=frames, tau=tau, cycles=cycles, start=start,
        goal=None if solution is None else solution.goal, name=name,
    )  # fmt: skip
    return GenerateResult(motion=motion, path=write_motion_output(motion, out, force=force), goal=solution, start=start_from)


@dataclass(frozen=True)
class InterpolateResult:
    """A written transition: the motion, where it went, and the blend it was decoded from."""

    motion: Motion
    path: Path
    blend: Blend

    @property
    def eta(self) -> np.ndarray:
        return self.blend.eta

    @property
    def from_label(self) -> str:
        return self.blend.from_label

    @property
    def to_label(self) -> str:
        return self.blend.to_label


def interpolate_to_file(
    model: Model,
    out: str | PathLike[str],
    *,
    from_label: str,
    to_label: str,
    center: float | None = None,
    steepness: float = 0.2,
    frames: int | None = None,
    eta: float | None = None,
    reverse: bool = False,
    name: str | None = None,
    force: bool = False,
) -> InterpolateResult:
    """A transition from one movement to another (or a fixed blend), decoded and written."""
    from .outputs import check_motion_output, write_motion_output

    check_motion_output(out)
    if reverse:
        from_label, to_label = to_label, from_label
    b = blend(model, from_label, to_label, frames=frames, center=center, steepness=steepness, eta=eta)
    values = model.decode(b.z)
    motion = model.complete(values, b.from_label, name=name or f"{b.from_label}-to-{b.to_label}", fps=b.fps, fill=b.fill)
    return InterpolateResult(motion=motion, path=write_motion_output(motion, out, force=force), blend=b)
