"""What a model knows beyond joint angles: the floor, the feet, and how each movement travels.

A model trained with ``--root learned`` (the default) holds, next to the
DMPs of its joint angles, a :class:`Grounding`:

- the :class:`~mocapdmp.core.contacts.Ground` of its training data (floor
  height, foot points and their rest heights);
- per movement, a small DMP of the root's *travel features*
  (:data:`ROOT_FEATURES`: height, forward and sideways speed in the body
  frame, yaw rate; :func:`mocapdmp.models.rootmotion.root_features`),
  the same kind as the movement's own DMP (same bases; a rhythmic one
  with the movement's period, so both share one phase). These are not
  channels of the autoencoder: the joint angles are learned exactly as
  with the root in place, and the travel follows the same rollouts
  (retiming, cycles, blends with the same ``eta``);
- per movement, the physics of its training trials (:class:`~mocapdmp.core.contacts.Physics`,
  averaged), to compare outputs with.

:func:`finish` turns a decoded motion into what a viewer sees: the
root's height and travel from the root DMP (speeds divided by the
rollout's time scaling, so a walk slowed down travels slower), then the
contact correction of :mod:`mocapdmp.models.ground`.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.checkpoint import Checkpoint, MovementState
from ..core.contacts import Ground, NoFeetError, Physics, foot_points, learn_ground, measure
from ..core.errors import DataError, MocapDmpError
from ..core.motion import Motion, resample_values
from ..core.skeleton import travel_channels
from ..dmp import DiscreteDMP, RhythmicDMP, dmp_from_state, dmp_state
from ..dmp.fit import derivatives
from .ground import Correction, correct
from .rootmotion import heading, integrate, root_features

if TYPE_CHECKING:
    from .base import Model
    from .config import TrainConfig
    from .data import TrainingData

DMP = DiscreteDMP | RhythmicDMP

ROOT_FEATURES = ("height", "forward", "sideways", "yaw_rate")
"""Columns of a travel trajectory: up-axis position (length unit), body-frame speeds (unit/s), yaw rate (deg/s)."""
_SPEEDS = [1, 2, 3]
ROOT_PREFIX = "root."
"""Movement arrays and attributes of the root DMP in a checkpoint (``root.weights``, ``root.n_bases``, ...)."""
PHYSICS_PREFIX = "physics."
"""Movement attributes with the training data's physics (``physics.root_speed``, ...)."""
GROUND_PARAMS = ("ground.floor", "ground.rest")
"""Model arrays (``/params``) of the :class:`Ground`."""
PHYSICS_FIELDS = ("lowest_mm", "frames_below", "float_mm", "skating", "contact_fraction", "root_speed")


def travel(motion: Motion) -> np.ndarray:
    """The root's travel features over time, shape (T, 4) (see :data:`ROOT_FEATURES`)."""
    sk = motion.skeleton
    channel = travel_channels(sk).get("t" + sk.up_axis.lower())
    if channel is None or channel not in motion.channels:
        raise DataError(f"motion {motion.name!r} has no {sk.up_axis} translation of its root: its travel cannot be learned")
    return np.concatenate([motion.column(channel)[:, None], root_features(motion)], axis=1)


def travel_start(motion: Motion, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """``(y0, yd0)`` of a root DMP to start from a motion's first frames."""
    f = travel(motion)
    if f.shape[0] >= 3:
        return f[0], derivatives(f, dt)[0][0]
    return f[0], np.zeros(f.shape[1])


@dataclass
class Grounding:
    """A model's floor, feet, travel DMPs and training physics (see the module docstring).

    Attributes
    ----------
    ground : Ground or None
        None where the skeleton's feet are not known (``reason`` says why).
    root : dict of str to DMP
        Per movement label, the DMP of its travel features; empty with the root in place.
    reference : dict of str to Physics
        Per movement label, the mean physics of its training trials.
    reason : str
        Why contacts are off, if they are.
    """

    ground: Ground | None = None
    root: dict[str, DMP] = field(default_factory=dict)
    reference: dict[str, Physics] = field(default_factory=dict)
    reason: str = ""

    # --- checkpoints --------------------------------------------------------------
    def into(self, checkpoint: Checkpoint) -> Checkpoint:
        """``checkpoint`` with this grounding's arrays and attributes added."""
        params = dict(checkpoint.params)
        if self.ground is not None:
            arrays = self.ground.to_arrays()
            params["ground.floor"], params["ground.rest"] = arrays["floor"], arrays["rest"]
        movements = []
        for m in checkpoint.movements:
            arrays, attrs = dict(m.arrays), dict(m.attrs)
            if m.label in self.root:
                a, s = dmp_state(self.root[m.label])
                arrays.update({ROOT_PREFIX + k: v for k, v in a.items()})
                attrs.update({ROOT_PREFIX + k: v for k, v in s.items()})
            if m.label in self.reference:
                p = self.reference[m.label]
                attrs.update({PHYSICS_PREFIX + k: float(getattr(p, k)) for k in PHYSICS_FIELDS})
            movements.append(MovementState(label=m.label, arrays=arrays, attrs=attrs))
        return dataclasses.replace(checkpoint, params=params, movements=tuple(movements))

    @classmethod
    def from_checkpoint(cls, checkpoint: Checkpoint) -> Grounding | None:
        """The grounding a checkpoint holds, or None (a model trained before it existed)."""
        ground, reason = None, ""
        if all(k in checkpoint.params for k in GROUND_PARAMS):
            try:
                ground = Ground.from_arrays(
                    checkpoint.skeleton, {"floor": checkpoint.params["ground.floor"], "rest": checkpoint.params["ground.rest"]}
                )
            except NoFeetError as exc:
                reason = f"contacts are off: {exc}"
        root, reference = {}, {}
        for m in checkpoint.movements:
            arrays = {k[len(ROOT_PREFIX) :]: v for k, v in m.arrays.items() if k.startswith(ROOT_PREFIX)}
            attrs = {k[len(ROOT_PREFIX) :]: v for k, v in m.attrs.items() if k.startswith(ROOT_PREFIX)}
            if arrays:
                root[m.label] = dmp_from_state(arrays, attrs)
                if root[m.label].weights_.shape[1] != len(ROOT_FEATURES):
                    raise DataError(f"movement {m.label!r}: its root DMP has {root[m.label].weights_.shape[1]} "
                                    f"dimensions, expected {len(ROOT_FEATURES)}")  # fmt: skip
            phys = {k[len(PHYSICS_PREFIX) :]: v for k, v in m.attrs.items() if k.startswith(PHYSICS_PREFIX)}
            if all(k in phys for k in PHYSICS_FIELDS):
                reference[m.label] = Physics(frames=0, **{k: float(phys[k]) for k in PHYSICS_FIELDS})  # type: ignore[arg-type]
        if ground is None and not root and not reference and not reason:
            return None
        if ground is None and not reason:
            try:
                foot_points(checkpoint.skeleton)
                reason = "contacts are off: the checkpoint holds no floor"
            except NoFeetError as exc:
                reason = f"contacts are off: {exc}"
        return cls(ground=ground, root=root, reference=reference, reason=reason)

    # --- rollouts ---------------------------------------------------------------------
    def travel_rollout(
        self,
        label: str,
        *,
        frames: int | None = None,
        tau: float | None = None,
        cycles: float | None = None,
        start: tuple[np.ndarray, np.ndarray] | None = None,
        goal: np.ndarray | None = None,
        dt: float | None = None,
        phase: float | None = None,
    ) -> tuple[np.ndarray, float]:
        """The movement's travel features rolled out as its latent DMP is (same arguments), and the time scaling.

        A rhythmic movement's travel DMP shares its demonstrations' phases, so ``phase``
        (the movement's start phase) means the same point of the gait for both.
        """
        dmp = self.root[label]
        y0, yd0 = (None, None) if start is None else start
        if isinstance(dmp, RhythmicDMP):
            speed, _ = dmp.frames_for(tau, frames, cycles, dt)
            return dmp.rollout(n_frames=frames, cycles=cycles, tau=tau, y0=y0, yd0=yd0, goal=goal, dt=dt,
                               phase=0.0 if phase is None else float(phase)), speed  # fmt: skip
        scale, _ = dmp.frames_for(tau, frames, dt)
        return dmp.rollout(n_frames=frames, tau=tau, y0=y0, yd0=yd0, goal=goal, dt=dt), scale


def mean_physics(values: Sequence[Physics]) -> Physics:
    """The mean of each measure over trials (skating over the trials that have contacts)."""
    out: dict[str, float] = {}
    for k in PHYSICS_FIELDS:
        x = np.array([getattr(p, k) for p in values], dtype=np.float64)
        x = x[np.isfinite(x)]
        out[k] = float(x.mean()) if x.size else float("nan")
    return Physics(frames=int(sum(p.frames for p in values)), **out)  # type: ignore[arg-type]


def learn_grounding(
    motions: Sequence[Motion], data: TrainingData, model: Model, config: TrainConfig
) -> tuple[Grounding, tuple[str, ...]]:
    """Fit the travel DMPs (with ``config.root == "learned"``) and find the floor of training motions.

    Returns the grounding and notes (why contacts or travel are off).
    """
    from .basic import make_dmp
    from .data import DEFAULT_LABEL

    notes: list[str] = []
    g = Grounding()
    by_label: dict[str, list[Motion]] = {}
    for m in motions:
        by_label.setdefault(m.label or DEFAULT_LABEL, []).append(m.at_fps(data.fps))
    try:
        g.ground = learn_ground([m for group in by_label.values() for m in group])
    except NoFeetError as exc:
        g.reason = f"contacts are off: {exc}"
        notes.append(g.reason)
    if g.ground is not None:
        g.reference = {label: mean_physics([measure(m, g.ground) for m in group]) for label, group in by_label.items()}
    if config.root == "learned":
        try:
            for lab in data.labels:
                mv = model.movement(lab.label)
                n = lab.demos.shape[1]
                cfg = config.replace(scaled=False, period=mv.dmp.period_ if isinstance(mv.dmp, RhythmicDMP) else None)
                group = by_label[lab.label]
                if isinstance(mv.dmp, RhythmicDMP) and mv.dmp.demo_phases_ is not None and len(group) == len(lab.names):
                    # phase-aligned like the movement: each demonstration at its own length, period and start phase
                    order = {m.name: m for m in group}
                    seqs = [travel(order[name]) for name in lab.names] if set(order) == set(lab.names) else [travel(m) for m in group]
                    g.root[lab.label] = make_dmp(cfg, True).fit_demos(
                        seqs, 1.0 / data.fps, phases=mv.dmp.demo_phases_, periods=mv.dmp.demo_periods_
                    )
                    continue
                demos = np.stack([resample_values(travel(m), n) for m in group])
                g.root[lab.label] = make_dmp(cfg, isinstance(mv.dmp, RhythmicDMP)).fit_demos(demos, lab.dt)
        except MocapDmpError as exc:  # e.g. a skeleton whose root has no translation channels
            g.root = {}
            notes.append(f"the root stays in place: {exc}")
    return g, tuple(notes)


def put_travel(motion: Motion, features: np.ndarray, *, time_scale: np.ndarray | float = 1.0) -> Motion:
    """``motion`` with its root's height and travel from travel features (T, 4) (speeds divided by ``time_scale``).

    The travel starts where the motion's first frame stands, facing its heading.
    """
    sk = motion.skeleton
    ch = travel_channels(sk)
    up = sk.up_axis.lower()
    needed = ["t" + up, "tx", "tz"]
    if any(ch.get(k) not in motion.channels for k in needed) or up != "y":
        raise DataError(f"skeleton {sk.name!r}: its root's travel can be written only with Y up and TX, TY, TZ channels")
    scale = np.broadcast_to(np.asarray(time_scale, dtype=np.float64), (features.shape[0],))
    feats = np.array(features, dtype=np.float64)
    feats[:, _SPEEDS] /= scale[:, None]
    values = np.array(motion.values)
    col = {c: i for i, c in enumerate(motion.channels)}
    values[:, col[ch["t" + up]]] = feats[:, 0]
    psi0 = float(heading(motion.frames(0, 1))[0])
    x, z, psi = integrate(feats[:, 1:], motion.fps, x0=values[0, col[ch["tx"]]], z0=values[0, col[ch["tz"]]], psi0=psi0)
    values[:, col[ch["tx"]]], values[:, col[ch["tz"]]] = x, z
    if "ry" in ch and ch["ry"] in col:
        turn = psi - psi0
        values[:, col[ch["ry"]]] += np.degrees(turn) if sk.units.angle == "deg" else turn
    return motion.replace(values=values)


@dataclass(frozen=True)
class Finished:
    """A motion as written, the decoder's motion before the contact correction, and what the correction did.

    Attributes
    ----------
    motion : Motion
        What is written: travelling (where learned), corrected (where on).
    raw : Motion
        The same before the contact correction.
    correction : Correction or None
        None where the correction did not run.
    notes : tuple of str
    """

    motion: Motion
    raw: Motion
    correction: Correction | None = None
    notes: tuple[str, ...] = ()


CONTACT_MODES = ("on", "off")


def finish(
    model: Model,
    motion: Motion,
    *,
    travel_features: np.ndarray | None = None,
    time_scale: np.ndarray | float = 1.0,
    contacts: bool = True,
) -> Finished:
    """Give a decoded motion its learned travel, then correct its contacts (see the module docstring)."""
    notes: list[str] = []
    grounding = model.grounding
    if travel_features is not None:
        motion = put_travel(motion, travel_features, time_scale=time_scale)
    raw = motion
    if not contacts:
        return Finished(motion=motion, raw=raw, notes=tuple(notes))
    if grounding is None or grounding.ground is None:
        notes.append(contacts_off(model))
        return Finished(motion=motion, raw=raw, notes=tuple(notes))
    travels = travel_features is not None or _travels(model)
    if not travels:
        notes.append("the root is in place (a walk on the spot): only frames below the floor are corrected, "
                     "planted feet slide by design")  # fmt: skip
    fixed = correct(motion, grounding.ground, lock=travels)
    notes.extend(fixed.notes)
    return Finished(motion=fixed.motion, raw=raw, correction=fixed, notes=tuple(notes))


def finish_generated(
    model: Model,
    label: str | None,
    *,
    name: str | None = None,
    contacts: bool = True,
    travel_start: tuple[np.ndarray, np.ndarray] | None = None,
    **kwargs: Any,
) -> Finished:
    """Roll a movement out (:meth:`Model.rollout_latent`'s arguments), decode, complete, travel and correct it."""
    mv = model.movement(label)
    values = model.generate_values(mv.label, **kwargs)
    motion = model.complete(values, mv.label, name=name or f"{mv.label}-generated", fps=mv.fps)
    grounding = model.grounding
    if grounding is None or mv.label not in grounding.root:
        return finish(model, motion, contacts=contacts)
    feats, scale = grounding.travel_rollout(
        mv.label, frames=kwargs.get("frames"), tau=kwargs.get("tau"), cycles=kwargs.get("cycles"),
        start=travel_start, dt=kwargs.get("dt"), phase=kwargs.get("phase"),
    )  # fmt: skip
    return finish(model, motion, travel_features=_fit_length(feats, motion.n_frames), time_scale=scale, contacts=contacts)


def _fit_length(features: np.ndarray, n: int) -> np.ndarray:
    return features if features.shape[0] == n else resample_values(features, n)


def contacts_off(model: Model) -> str:
    """Why a model cannot correct contacts (its skeleton has no feet mocapdmp knows, or it predates floors)."""
    grounding = model.grounding
    if grounding is not None and grounding.reason:
        return grounding.reason
    return "contacts are off: the model was trained before mocapdmp learned floors (train it again)"


def _travels(model: Model) -> bool:
    """Whether the model's own channels carry root travel (``root.forward``: a model trained before :class:`Grounding`)."""
    from .rootmotion import DERIVED

    return DERIVED[0] in model.channels




@dataclass(frozen=True)
class PhysicsReport:
    """The physics of a written motion beside its raw decoding and the training data's.

    Attributes
    ----------
    output : Physics or None
        Of what was written (None where the model knows no floor).
    raw : Physics or None
        Of the motion before the contact correction.
    training : dict of str to Physics
        The mean over each movement's training trials.
    correction : Correction or None
    notes : tuple of str
    """

    output: Physics | None
    raw: Physics | None
    training: dict[str, Physics]
    correction: Correction | None = None
    notes: tuple[str, ...] = ()

    def to_json(self) -> dict[str, Any]:
        return {
            "output": None if self.output is None else self.output.to_json(),
            "raw": None if self.raw is None else self.raw.to_json(),
            "training": {k: _reference_json(v) for k, v in self.training.items()},
            "correction": None if self.correction is None else self.correction.to_json(),
            "notes": list(self.notes),
        }


def _reference_json(p: Physics) -> dict[str, Any]:
    out = p.to_json()
    out.pop("frames", None)
    return out


def physics_report(model: Model, finished: Finished, labels: Sequence[str]) -> PhysicsReport:
    """Measure a finished motion (and its raw decoding) against the model's floor; the movements' training physics."""
    grounding = model.grounding
    if grounding is None or grounding.ground is None:
        return PhysicsReport(output=None, raw=None, training={}, notes=finished.notes)
    g = grounding.ground
    raw = measure(finished.raw, g)
    output = raw if finished.raw is finished.motion else measure(finished.motion, g)
    training = {label: grounding.reference[label] for label in labels if label in grounding.reference}
    return PhysicsReport(output=output, raw=raw, training=training, correction=finished.correction, notes=finished.notes)
