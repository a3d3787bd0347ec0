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
from ..core.contacts import Physics, measure
from ..core.errors import ConfigError, DataError
from ..core.motion import Motion
from ..core.progress import Progress
from ..io import read_checkpoint, write_checkpoint
from ..io.atomic import check_writable, deferred_interrupts
from ..core.skeleton import is_rotation
from ..models import Model, TrainConfig, prepare
from ..dmp import RhythmicDMP
from ..models.data import resample_note
from ..models.evaluation import reproduce
from ..models.generation import (
    Blend, GoalSolution, State, blend, finish_blend, finished_rollout, generate, last_pose, solve_goal, start_state,
)  # fmt: skip
from ..models.pipeline import Draft, PhysicsReport, default_steps, finish, physics_report
from ..models.storage import from_checkpoint, to_checkpoint


@dataclass(frozen=True)
class TrainResult:
    model: Model
    path: Path | None
    seconds: float

    @property
    def interrupted(self) -> bool:
        return self.model.training.interrupted


def max_steps() -> int | None:
    """The bound ``MOCAPDMP_MAX_STEPS`` puts on training steps, if set (see :func:`train`)."""
    import os

    value = os.environ.get("MOCAPDMP_MAX_STEPS", "").strip()
    if not value:
        return None
    try:
        return max(int(value), 0)
    except ValueError:
        raise ConfigError(f"MOCAPDMP_MAX_STEPS must be a whole number of steps, got {value!r}") from None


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

    The environment variable ``MOCAPDMP_MAX_STEPS`` (unset in normal use)
    bounds ``config.steps`` of every training: the test suite runs every
    command of the documentation as written with it, to check that the
    commands work, not how well they train (that is benchmarks/).

    Returns
    -------
    Model
        With ``notes`` on how the data was prepared (resampling).
    """
    from ..models.grounding import learn_grounding
    from ..models.rootmotion import DERIVED
    from ..models.training import train_model
    from ..models.data import DEFAULT_LABEL
    from .dynamics import training_dynamics

    motions = data.motions if isinstance(data, Dataset) else tuple(data)
    config = config.replace(steps=min(config.steps, max_steps())) if max_steps() is not None else config
    if resume is not None:
        config = config.replace(channels=resume.map.selection) if not config.channels else config
    # the root's travel gets DMPs of its own (models.grounding), not channels of the model, unless a model
    # trained with them as channels is resumed
    legacy = resume is not None and DERIVED[0] in resume.channels
    prepared = prepare(motions, config, coding=None if resume is None else resume.coding, root_channels=legacy)
    model = train_model(prepared, config, progress, resume)
    grounding, notes = learn_grounding(motions, prepared, model.movements,
                                       config if not legacy else config.replace(root="in-place"))  # fmt: skip
    model.grounding = grounding
    model.dynamics, dynamics_notes = training_dynamics(
        motions, [m.label or DEFAULT_LABEL for m in motions], grounding.ground, prepared.fps
    )  # the training trials' dynamics, kept in the checkpoint (services.dynamics)
    notes = (*notes, *dynamics_notes)
    # a rhythmic movement is fitted to its demonstrations at their own lengths: no resampling to note
    rhythmic = {
        resample_note(lab.label, len(lab.names), lab.demos.shape[1])
        for lab in prepared.labels
        if lab.label in model.movements and isinstance(model.movements[lab.label].dmp, RhythmicDMP)
    }
    model.notes = tuple(n for n in prepared.notes if n not in rhythmic) + tuple(notes)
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
        write_checkpoint(path, to_checkpoint(model), force=force)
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
    return from_checkpoint(read_checkpoint(path))


def save_model(model: Model, path: str | PathLike[str], *, force: bool = False) -> Path:
    return write_checkpoint(path, to_checkpoint(model), force=force)


@dataclass(frozen=True)
class MotionScore:
    """Rollout error of one motion: angle channels in degrees, others (root height, speeds) in their units.

    ``observed``: how many first frames the model was given (``--observe``); the
    errors are over the other frames, ``observed`` to ``frames - 1``.
    """

    name: str
    label: str
    frames: int
    rmse_deg: dict[str, float]
    mean_rmse_deg: float
    max_rmse_deg: float
    rmse_other: dict[str, float] = field(default_factory=dict)
    observed: int = 0


@dataclass(frozen=True)
class MotionPhysics:
    """A motion's physics beside the model's free rollout of it, raw and with the contact correction."""

    name: str
    label: str
    source: Physics
    raw: Physics
    corrected: Physics
    measured: dict[str, Any] | None = None
    """The same from outside the constraints (:mod:`mocapdmp.core.measures`): ``source``, ``raw``, ``corrected``."""

    def to_json(self) -> dict[str, Any]:
        return {"label": self.label, "source": self.source.to_json(), "raw": self.raw.to_json(),
                "corrected": self.corrected.to_json(), "measured": self.measured}  # fmt: skip


@dataclass(frozen=True)
class Evaluation:
    motions: tuple[MotionScore, ...]
    mean_rmse_deg: float
    notes: tuple[str, ...] = ()
    physics: tuple[MotionPhysics, ...] = ()
    dynamics: tuple[Any, ...] = ()
    """With ``dynamics``: :class:`mocapdmp.services.dynamics.MotionDynamics` per motion."""

    def to_json(self) -> dict[str, Any]:
        out = self._scores_json()
        if self.physics:
            out["physics"] = {p.name: p.to_json() for p in self.physics}
        if self.dynamics:
            out["dynamics"] = {d.name: d.to_json() for d in self.dynamics}
        return out

    def _scores_json(self) -> dict[str, Any]:
        return {
            "motions": {
                s.name: {
                    "label": s.label,
                    "rmse_deg": s.rmse_deg,
                    "mean_rmse_deg": s.mean_rmse_deg,
                    "max_rmse_deg": s.max_rmse_deg,
                    "frames": s.frames,
                    "observed": s.observed,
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


def evaluate(
    model: Model, motions: Sequence[Motion], *, goal: str = "stored", observe: int = 0, physics: bool = False,
    dynamics: bool = False, tempo_from: str = "movement",
) -> Evaluation:
    """Rollout RMSE per channel (degrees) for each motion, the mean over channels and the max.

    Each motion is rolled out from its first state (:func:`mocapdmp.models.evaluation.reproduce`):
    ``goal="stored"`` uses only what the model knows, ``"own"`` takes the goal from the
    motion itself (its last frame; a rhythmic movement's mean). With ``observe=K`` the
    model is given the first K frames (:func:`mocapdmp.models.inference.predict`) and the
    error is over frames K to T-1. The overall ``mean_rmse_deg`` is the mean of the
    motions' means. With ``physics``, each motion's penetration, float, foot skating
    and root speed beside those of the model's free rollout of it, raw and corrected
    (:func:`rollout_physics`; needs a model that knows its floor). With ``dynamics``, the
    same for the inverse dynamics (:func:`mocapdmp.services.dynamics.rollout_dynamics`).
    ``tempo_from="length"`` gives each rollout its motion's length, the tempo it
    implies (:func:`mocapdmp.models.evaluation.reproduce`).
    """
    if not motions:
        raise ConfigError("no motions to evaluate")
    if observe < 0:
        raise ConfigError(f"--observe must be >= 0, got {observe}")
    scores = []
    notes: list[str] = []
    for m in motions:
        rep = reproduce(model, m, goal=goal, observe=observe, tempo_from=tempo_from)
        notes.extend(rep.notes)
        k = rep.observed
        rmse = per_channel_rmse(to_degrees(rep.truth[k:], model), to_degrees(rep.generated[k:], model))
        angles = {c: float(v) for c, v in zip(rep.channels, rmse) if is_rotation(c)}
        others = {c: float(v) for c, v in zip(rep.channels, rmse) if not is_rotation(c)}
        values = np.array(list(angles.values()))
        scores.append(
            MotionScore(
                name=m.name, label=rep.label, frames=int(rep.truth.shape[0]), rmse_deg=angles,
                mean_rmse_deg=float(values.mean()), max_rmse_deg=float(values.max()), rmse_other=others, observed=k,
            )  # fmt: skip
        )
    from .dynamics import rollout_dynamics

    measured = tuple(rollout_physics(model, m, goal=goal) for m in motions) if physics else ()
    return Evaluation(
        motions=tuple(scores), mean_rmse_deg=float(np.mean([s.mean_rmse_deg for s in scores])), notes=tuple(notes),
        physics=measured, dynamics=rollout_dynamics(model, motions, goal=goal) if dynamics else (),
    )  # fmt: skip


def rollout_physics(model: Model, motion: Motion, *, goal: str = "stored") -> MotionPhysics:
    """The physics of ``motion`` and of the model's free rollout of it (from its first state, to its goal).

    The rollout gets the motion's travel too (its travel DMP from the
    motion's first travel state), then the contact correction.
    """
    from ..models.grounding import contacts_off

    grounding = model.grounding
    if grounding is None or grounding.ground is None:
        raise DataError(f"--physics needs the floor: {contacts_off(model.grounding)}")
    label, draft = finished_rollout(model, motion, goal=goal)
    g = grounding.ground
    measured = None
    if grounding.baseline is not None:
        from ..core.measures import measure as outside

        base = grounding.baseline
        measured = {"source": outside(motion.at_fps(model.fps), base, ground=g).to_json(),
                    "raw": outside(draft.before, base, ground=g).to_json(),
                    "corrected": outside(draft.motion, base, ground=g).to_json()}  # fmt: skip
    return MotionPhysics(name=motion.name, label=label, source=measure(motion, g), raw=measure(draft.before, g),
                         corrected=measure(draft.motion, g), measured=measured)  # fmt: skip


@dataclass(frozen=True)
class GenerateResult:
    """A generated motion, where it was written, the goal solver's report (if a goal was requested) and its physics."""

    motion: Motion
    path: Path
    goal: GoalSolution | None = None
    start: str | None = None
    physics: PhysicsReport | None = None
    dynamics: Any = None
    """:class:`mocapdmp.services.dynamics.DynamicsReport`, where asked for."""

    @property
    def notes(self) -> tuple[str, ...]:
        return () if self.physics is None else self.physics.notes

    def to_json(self) -> dict[str, Any]:
        out: dict[str, Any] = {"motion": self.motion.name, "label": self.motion.label, "frames": self.motion.n_frames,
                               "fps": self.motion.fps, "out": str(self.path), "start": self.start}  # fmt: skip
        if self.goal is not None:
            out["goal"] = {"channels": list(self.goal.channels), "residual_deg": self.goal.residual_deg,
                           "unmodified_residual_deg": self.goal.unmodified_residual_deg}  # fmt: skip
        if self.physics is not None:
            out["physics"] = self.physics.to_json()
        if self.dynamics is not None:
            out["dynamics"] = self.dynamics.to_json()
        return out


def _start(model: Model, start_from: str | None, *, asf: Any, fps: float | None) -> tuple[State | None, State | None]:
    """The start states ``--start-from`` names (a movement label, or a motion: file or FILE.h5:MOTION): latent, travel."""
    if start_from is None:
        return None, None
    grounding = model.grounding
    if start_from in model.movements:
        root = grounding.root.get(start_from) if grounding is not None else None
        return start_state(model, start_from), None if root is None else (root.y0_, root.yd0_)
    from ..models.grounding import travel_start
    from .inputs import load_motion

    motion = load_motion(start_from, asf=asf, fps=fps)
    has_travel = grounding is not None and bool(grounding.root)
    return start_state(model, motion), travel_start(motion.at_fps(model.fps), 1.0 / model.fps) if has_travel else None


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
    tempo: float | None = None,
    start_from: str | None = None,
    goal_from: str | None = None,
    goal: dict[str, float] | None = None,
    name: str | None = None,
    asf: Any = None,
    fps: float | None = None,
    contacts: bool = True,
    dynamics: bool = False,
    force: bool = False,
) -> GenerateResult:
    """Generate a complete motion and write it (AMC or dataset file).

    Parameters
    ----------
    tempo
        A rhythmic movement's cadence relative to its own, with the shape of that tempo
        (:func:`mocapdmp.models.generation.generate`).
    start_from
        Start from another movement's stored state (a label) or a motion's first frames.
    goal_from, goal
        A goal pose in joint space (a motion's last frame, and/or channel values in degrees);
        solved for the latent goal whose decoding matches it best.
    contacts
        Keep the feet on the floor (:func:`mocapdmp.models.pipeline.default_steps`); off: the decoder's output as it is.
    dynamics
        Also report the output's inverse dynamics (:func:`mocapdmp.services.dynamics.dynamics_report`).
    """
    from .dynamics import dynamics_report
    from .outputs import check_motion_output, write_motion_output

    check_motion_output(out)
    mv = model.movement(label)
    start, travel = _start(model, start_from, asf=asf, fps=fps)
    solution = None
    pose = _goal_pose(model, goal_from=goal_from, goal=goal, asf=asf, fps=fps)
    if pose:
        solution = solve_goal(model, mv.label, pose)
    draft = generate(
        model, mv.label, frames=frames, tau=tau, cycles=cycles, tempo=tempo, start=start,
        goal=None if solution is None else solution.goal, name=name, travel_start=travel, steps=default_steps(contacts),
    )  # fmt: skip
    report = physics_report(model, draft)
    dyn = dynamics_report(model, draft.motion, [mv.label], raw=draft.before) if dynamics else None
    return GenerateResult(motion=draft.motion, path=write_motion_output(draft.motion, out, force=force), goal=solution,
                          start=start_from, physics=report, dynamics=dyn)  # fmt: skip


@dataclass(frozen=True)
class InterpolateResult:
    """A written transition: the motion, where it went, and the blend it was decoded from."""

    motion: Motion
    path: Path
    blend: Blend
    physics: PhysicsReport | None = None
    dynamics: Any = None

    @property
    def notes(self) -> tuple[str, ...]:
        return () if self.physics is None else self.physics.notes

    def to_json(self) -> dict[str, Any]:
        above = np.flatnonzero(self.eta >= 0.5)
        out: dict[str, Any] = {
            "motion": self.motion.name, "from": self.from_label, "to": self.to_label, "frames": self.motion.n_frames,
            "fps": self.motion.fps, "out": str(self.path), "eta_half_frame": int(above[0]) if above.size else None,
        }  # fmt: skip
        if self.physics is not None:
            out["physics"] = self.physics.to_json()
        if self.dynamics is not None:
            out["dynamics"] = self.dynamics.to_json()
        return out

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
    contacts: bool = True,
    dynamics: bool = False,
    force: bool = False,
) -> InterpolateResult:
    """A transition from one movement to another (or a fixed blend), decoded, given its travel, corrected and written.

    The travel's speed is blended with the same ``eta`` as the joints; ``contacts`` as in :func:`generate_to_file`.
    """
    from .dynamics import dynamics_report
    from .outputs import check_motion_output, write_motion_output

    check_motion_output(out)
    if reverse:
        from_label, to_label = to_label, from_label
    b = blend(model, from_label, to_label, frames=frames, center=center, steepness=steepness, eta=eta)
    draft = finish_blend(model, b, name=name, steps=default_steps(contacts))
    dyn = dynamics_report(model, draft.motion, [b.from_label, b.to_label], raw=draft.before) if dynamics else None
    return InterpolateResult(motion=draft.motion, path=write_motion_output(draft.motion, out, force=force), blend=b,
                             physics=physics_report(model, draft), dynamics=dyn)  # fmt: skip
