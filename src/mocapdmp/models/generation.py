"""Generation: a movement rolled out, decoded and finished; other start states, goal poses solved in latent space, blends.

:func:`generate` rolls a movement's DMP out in the model's space
(:meth:`~.movements.Movement.rollout`), decodes it, completes the
channels the model does not model (:meth:`~.channelmap.ChannelMap.complete`)
and runs the post-processing steps (:mod:`.pipeline`: travel, contacts).
Everything here uses only the codec (``encode``, ``decode``,
``decode_vjp``), the channel map and the movements' DMPs.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

from ..core.errors import ConfigError, DataError, UnknownNameError
from ..core.motion import Motion
from ..core.skeleton import is_rotation
from ..dmp import DiscreteDMP, RhythmicDMP, canonical_phase, rollout_varying
from .data import model_values
from .evaluation import encode_state, reproduce
from .grounding import travel, travel_start
from .inference import at_tempo, phase_of
from .minimise import minimise
from .model import Model
from .movements import Movement, State
from .pipeline import Draft, Step, default_steps, finish


def generate_values(model: Model, label: str | None = None, **rollout: Any) -> np.ndarray:
    """A movement's rollout decoded to the modelled channels, shape (T, C) (no completion, no post-processing).

    ``rollout``: :meth:`~.movements.Movement.rollout`'s arguments.
    """
    return model.decode(model.movement(label).rollout(**rollout))


def generate(
    model: Model,
    label: str | None = None,
    *,
    frames: int | None = None,
    tau: float | None = None,
    cycles: float | None = None,
    start: State | None = None,
    goal: np.ndarray | None = None,
    dt: float | None = None,
    phase: float | None = None,
    travel_start: State | None = None,
    name: str | None = None,
    steps: Sequence[Step] | None = None,
    tempo: float | None = None,
) -> Draft:
    """A complete generated motion of movement ``label``, finished by ``steps`` (default :func:`~.pipeline.default_steps`).

    The rollout's arguments are :meth:`~.movements.Movement.rollout`'s
    (``start`` and ``goal`` in the model's space: :func:`start_state`,
    :func:`solve_goal`). Where the model learned the root's travel, its
    travel DMP is rolled out the same way (``travel_start``: its start
    state, :func:`mocapdmp.models.grounding.travel_start`); the draft's
    ``motion`` is what a command writes. ``tempo`` (a rhythmic movement's
    cadence relative to its own: 0.8 is slower) sets its period and picks the
    shape of a walk at that tempo (:func:`~.inference.at_tempo`), starting on
    that shape's limit cycle.
    """
    mv = model.movement(label)
    weights = None
    if tempo is not None:
        if tau is not None:
            raise ConfigError("give --tempo or --tau, not both")
        if not (np.isfinite(tempo) and tempo > 0):
            raise ConfigError(f"--tempo must be a positive factor of the movement's cadence, got {tempo}")
        dmp = mv.rhythmic_dmp("--tempo")
        period = dmp.period_ / float(tempo)
        weights, anchor = at_tempo(model, mv.label, period)
        goal = anchor if goal is None else goal
        tau = period / dmp.period_
        if start is None:
            pos, vel = dmp.limit_cycle(360, weights=weights, anchor=anchor, tau=tau)
            k = int(round((0.0 if phase is None else float(phase)) / (2 * np.pi) * 360)) % 360
            start = (pos[k], vel[k])
    z = mv.rollout(frames=frames, tau=tau, cycles=cycles, start=start, goal=goal, dt=dt, phase=phase, weights=weights)
    motion = model.map.complete(model.decode(z), mv.fill, name=name or f"{mv.label}-generated", fps=mv.fps, label=mv.label)
    travel, scale = None, 1.0
    grounding = model.grounding
    if grounding is not None and mv.label in grounding.root:
        travel, scale = grounding.travel_rollout(mv.label, frames=frames, tau=tau, cycles=cycles, start=travel_start,
                                                 dt=dt, phase=phase)  # fmt: skip
    phases = rollout_phases(mv, z.shape[0], tau=tau, frames=frames, cycles=cycles, dt=dt, phase=phase)
    draft = Draft(motion=motion, labels=(mv.label,), z=z, travel=travel, time_scale=scale,
                  contacts=contact_probabilities(model, [mv.label], phases))  # fmt: skip
    return finish(model, draft, default_steps() if steps is None else steps)


def rollout_phases(
    mv: Movement, n: int, *, tau: float | None = None, frames: int | None = None, cycles: float | None = None,
    dt: float | None = None, phase: float | None = None,
) -> np.ndarray:  # fmt: skip
    """The phase of each frame of a rollout of ``mv`` (:meth:`~.movements.Movement.rollout`'s arguments).

    A rhythmic movement's phase in radians (from the start phase, at the
    rollout's cadence); a discrete one's normalised time from 0 to 1.
    """
    dmp = mv.dmp
    if isinstance(dmp, RhythmicDMP):
        speed, _ = dmp.frames_for(tau, frames, cycles, dt)
        return dmp.phase(n, speed, dt, start=0.0 if phase is None else float(phase))
    return np.linspace(0.0, 1.0, n)


def contact_probabilities(
    model: Model, labels: Sequence[str], phases: np.ndarray, eta: np.ndarray | None = None
) -> np.ndarray | None:
    """The learned probability (T, P) that each foot point is in contact at each frame's phase.

    One movement's contact pattern at ``phases``; for a blend of two, their
    patterns mixed by ``eta`` (T,). None where the model holds no pattern.
    """
    grounding = model.grounding
    if grounding is None or grounding.baseline is None or any(lab not in grounding.patterns for lab in labels):
        return None
    p = [grounding.patterns[lab].probability(phases) for lab in labels]
    if len(p) == 1:
        return p[0]
    assert eta is not None
    return (1.0 - eta[:, None]) * p[0] + eta[:, None] * p[1]


def start_state(model: Model, source: str | Motion) -> State:
    """``(z0, zd0)`` to start a rollout from: another movement's stored start (a label) or a motion's first frames."""
    if isinstance(source, str):
        return model.movement(source).start
    motion = source.at_fps(model.fps)
    _, z0, zd0, _ = encode_state(model, model.values_of(motion), 1.0 / model.fps)
    return z0, zd0


def last_pose(model: Model, motion: Motion) -> dict[str, float]:
    """Every modelled angle of a motion's last frame (a goal pose for :func:`solve_goal`), as the skeleton's channels."""
    last = model_values(motion, model.source_channels)[-1]
    return {c: float(v) for c, v in zip(model.source_channels, last) if is_rotation(c)}


@dataclass(frozen=True)
class GoalSolution:
    """A latent goal whose decoding matches a requested joint-space pose.

    Attributes
    ----------
    goal : ndarray, shape (K,)
        The goal in the model's DMP space.
    channels : tuple of str
        The channels the pose specified.
    target : ndarray
        Their requested values (degrees).
    residual_deg : float
        RMS difference between the decoded goal and the request over those channels.
    unmodified_residual_deg : float
        The same for the movement's stored goal: how far the request was.
    """

    goal: np.ndarray
    channels: tuple[str, ...]
    target: np.ndarray
    residual_deg: float
    unmodified_residual_deg: float


def solve_goal(
    model: Model, label: str | None, pose: dict[str, float], *, ridge: float = 1e-4, iterations: int = 200
) -> GoalSolution:
    """The latent goal whose decoding best matches ``pose`` (channel -> value) on its channels.

    Moving a goal in joint space has no effect through an autoencoder unless
    it is carried into the latent space; this finds the latent goal by
    minimising the decoded pose's error on the requested channels (a little
    ridge towards the stored goal keeps the other channels sensible), with
    L-BFGS through the decoder. Channels are weighed in the model's
    normalised units (``normaliser``). ``pose`` names the skeleton's channels
    (:attr:`Model.source_channels`); a model that codes rotations matches
    the requested joints' coded rotations (:meth:`~.channelmap.ChannelMap.model_pose`), and
    the residuals are measured on the Euler angles asked for.
    """
    if not pose:
        raise ConfigError("no goal pose given")
    unknown = [c for c in pose if c not in model.source_channels]
    if unknown:
        raise UnknownNameError("modelled channel", unknown[0], model.source_channels)
    g0 = np.asarray(model.movement(label).goal, dtype=np.float64)
    _, std = model.normaliser
    targets = model.map.model_pose(pose, model.decode(g0[None])[0])
    idx = [model.channels.index(c) for c in targets]
    target = np.array([targets[c] for c in targets], dtype=np.float64)
    s_idx = std[idx]
    w = s_idx**2 / np.mean(s_idx**2)
    scale = float(np.var(g0)) + 1e-9

    def objective(g: np.ndarray) -> tuple[float, np.ndarray]:
        out, pullback = model.decode_vjp(g[None])
        diff = (out[0, idx] - target) / s_idx  # in normalised units
        loss = float(np.mean(diff**2 * w)) + ridge * float(np.mean((g - g0) ** 2)) / scale
        g_out = np.zeros_like(out)
        g_out[0, idx] = 2.0 * diff * w / (len(idx) * s_idx)
        return loss, pullback(g_out)[0] + (2.0 * ridge / (len(g) * scale)) * (g - g0)

    goal = minimise(objective, g0.copy(), iterations, ftol=1e-12)
    requested = np.array([pose[c] for c in pose], dtype=np.float64)
    return GoalSolution(
        goal=goal, channels=tuple(pose), target=requested,
        residual_deg=model.map.pose_error(model.decode(goal[None])[0], pose),
        unmodified_residual_deg=model.map.pose_error(model.decode(g0[None])[0], pose),
    )  # fmt: skip


def eta_schedule(n_frames: int, center: float, steepness: float) -> np.ndarray:
    """``eta(t) = 1 / (1 + exp(-M (t - center)))`` at frames ``t = 0..n_frames-1`` (eq. 3.37 of the thesis)."""
    if steepness <= 0:
        raise ConfigError(f"--steepness must be positive, got {steepness}")
    if not 0 <= center < n_frames:
        raise ConfigError(f"--center {center:g} is outside the {n_frames} frames (0 to {n_frames - 1})")
    t = np.arange(n_frames, dtype=np.float64)
    return 1.0 / (1.0 + np.exp(-steepness * (t - center)))


@dataclass(frozen=True)
class Blend:
    """A transition between two movements, in the model's DMP space.

    ``travel`` (T, 4) is the root's travel features blended with the same
    ``eta`` (None without learned travel), ``time_scale`` (T,) the blend's
    temporal scaling relative to the movements' own speeds (speeds are
    divided by it).
    """

    z: np.ndarray
    eta: np.ndarray
    fill: np.ndarray
    fps: float
    from_label: str
    to_label: str
    travel: np.ndarray | None = None
    time_scale: np.ndarray | None = None
    phase: np.ndarray | None = None


def _goal(dmp: DiscreteDMP | RhythmicDMP) -> np.ndarray:
    return dmp.anchor_ if isinstance(dmp, RhythmicDMP) else dmp.goal_


def blend_dmps(
    a: DiscreteDMP | RhythmicDMP, b: DiscreteDMP | RhythmicDMP, e: np.ndarray, *, dt: float
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Two DMPs of one kind rolled out as one, blended by ``e`` (T,): the rollout (T, C), its time scaling and phase (T,).

    See :func:`blend`. The time scaling is 1 for rhythmic DMPs (each
    movement at its own cadence, the frequencies blended) and the blended
    ``tau`` of the time-normalised discrete ones; the phase is the shared
    oscillator's (radians from 0) or the normalised time.
    """
    frames = e.shape[0]
    ec = e[:, None]
    goal = (1 - ec) * _goal(a) + ec * _goal(b)
    y0 = (1 - e[0]) * a.y0_ + e[0] * b.y0_
    if isinstance(a, RhythmicDMP):
        assert isinstance(b, RhythmicDMP)
        omega = (1 - e) * (2 * np.pi / a.period_) + e * (2 * np.pi / b.period_)
        phi = np.concatenate([[0.0], np.cumsum(0.5 * (omega[1:] + omega[:-1]) * dt)])
        basis = a._basis(phi)
        w = (1 - e)[:, None, None] * a.weights_ + e[:, None, None] * b.weights_
        force = np.einsum("tn,tnk->tk", basis, w)
        taus = 1.0 / omega
        yd0 = (1 - e[0]) * a.yd0_ + e[0] * b.yd0_
        scale = np.ones(frames)
    else:
        assert isinstance(b, DiscreteDMP)
        D_out = (frames - 1) * dt
        forces, tau_l, vel = [], [], []
        for dmp in (a, b):
            D = (dmp.n_frames_ - 1) * dmp.dt_
            tau = D_out / D
            s = canonical_phase(frames, dt, alpha_s=dmp.alpha_s, tau=tau)
            forces.append(dmp.forcing(s))
            tau_l.append(tau)
            vel.append(dmp.yd0_ / tau)
        force = (1 - ec) * forces[0] + ec * forces[1]
        taus = (1 - e) * tau_l[0] + e * tau_l[1]
        yd0 = (1 - e[0]) * vel[0] + e[0] * vel[1]
        scale = taus
        phi = np.linspace(0.0, 1.0, frames)
    z = rollout_varying(y0, yd0, goal, force, taus, dt=dt, alpha=a.alpha, beta=a.beta_)
    return z, scale, phi


def blend(
    model: Model,
    from_label: str,
    to_label: str,
    *,
    frames: int | None = None,
    center: float | None = None,
    steepness: float = 0.2,
    eta: float | None = None,
) -> Blend:
    """Roll out a transition from one movement to another (eqs. 3.37-3.42 of the thesis this project starts from).

    With ``eta(t)`` from :func:`eta_schedule` (or the constant ``eta``), the
    forcing weights ``w*(t) = (1 - eta) w_from + eta w_to`` and the goal
    ``g*(t)`` likewise vary over time, and so do the start state's blend and
    the temporal scaling (the two movements' speeds differ).

    Rhythmic movements blend their frequencies too and share one phase, so
    the result can walk on into a run for any number of frames. Discrete
    movements are time-normalised: each DMP is evaluated at the same
    fraction of its own duration, as in the research (which resampled both
    to 100 frames). Where the model learned the root's travel, its travel
    DMPs are blended with the same ``eta``: the speed changes through the
    transition.
    """
    if len(model.movements) < 2:
        raise ConfigError(f"interpolate needs a model with two movements; this one knows only {', '.join(model.labels)}")
    a, b = model.movement(from_label), model.movement(to_label)
    if a.label == b.label:
        raise ConfigError(f"--from and --to are both {a.label!r}: choose two different movements")
    if type(a.dmp) is not type(b.dmp):
        raise DataError("cannot blend a rhythmic movement with a discrete one")
    if eta is not None and not 0.0 <= eta <= 1.0:
        raise ConfigError(f"--eta must be between 0 and 1, got {eta}")
    dt = a.dt
    if isinstance(a.dmp, RhythmicDMP):
        assert isinstance(b.dmp, RhythmicDMP)
        if a.dmp.n_bases != b.dmp.n_bases or a.dmp.h_ != b.dmp.h_:
            raise DataError("the two movements' rhythmic DMPs have different bases")
        default = a.dmp.n_frames_
    else:
        default = max(a.dmp.n_frames_, b.dmp.n_frames_)
    if frames is None:
        frames = max(default, int(2 * center) + 1) if center is not None and eta is None else default
    if frames < 2:
        raise ConfigError(f"--frames must be at least 2, got {frames}")
    if eta is not None:
        e = np.full(frames, float(eta))
    else:
        e = eta_schedule(frames, float(frames / 2 if center is None else center), steepness)
    z, _, phase = blend_dmps(a.dmp, b.dmp, e, dt=dt)
    fill = (1 - e[:, None]) * a.fill + e[:, None] * b.fill
    travel = scale = None
    grounding = model.grounding
    if grounding is not None and a.label in grounding.root and b.label in grounding.root:
        travel, scale, _ = blend_dmps(grounding.root[a.label], grounding.root[b.label], e, dt=dt)
    return Blend(z=z, eta=e, fill=fill, fps=1.0 / dt, from_label=a.label, to_label=b.label, travel=travel,
                 time_scale=scale, phase=phase)  # fmt: skip


def finish_blend(model: Model, b: Blend, *, name: str | None = None, steps: Sequence[Step] | None = None) -> Draft:
    """A blend decoded, completed (the fill blended with the same ``eta``) and finished by ``steps``."""
    motion = model.map.complete(model.decode(b.z), b.fill, name=name or f"{b.from_label}-to-{b.to_label}", fps=b.fps,
                                label=b.from_label)  # fmt: skip
    draft = Draft(motion=motion, labels=(b.from_label, b.to_label), z=b.z, travel=b.travel,
                  time_scale=1.0 if b.time_scale is None else b.time_scale,
                  contacts=None if b.phase is None else contact_probabilities(model, [b.from_label, b.to_label], b.phase, b.eta))  # fmt: skip
    return finish(model, draft, default_steps() if steps is None else steps)


def finished_rollout(model: Model, motion: Motion, *, goal: str = "stored") -> tuple[str, Draft]:
    """The model's free rollout of ``motion`` (:func:`~.evaluation.reproduce`) with its travel, finished by the
    default steps: ``(label, draft)``. What ``evaluate --physics`` and ``--dynamics`` measure."""

    grounding = model.grounding
    rep = reproduce(model, motion, goal=goal)
    mv = model.movement(rep.label)
    at_rate = motion.at_fps(mv.fps)
    decoded = model.map.complete(rep.modelled, mv.fill, name=f"{motion.name}-rollout", fps=mv.fps, label=mv.label)
    feats, scale = None, 1.0
    phase = phase_of(model, model.values_of(at_rate)[0], rep.label) if mv.rhythmic else None
    if grounding is not None and rep.label in grounding.root:
        own = travel(at_rate)
        end = (own.mean(axis=0) if mv.rhythmic else own[-1]) if goal == "own" else None
        feats, scale = grounding.travel_rollout(rep.label, frames=at_rate.n_frames, start=travel_start(at_rate, mv.dt),
                                                goal=end, phase=phase)  # fmt: skip
    phases = rollout_phases(mv, at_rate.n_frames, frames=at_rate.n_frames, phase=phase)
    draft = Draft(motion=decoded, labels=(rep.label,), z=rep.latent, travel=feats, time_scale=scale,
                  contacts=contact_probabilities(model, [rep.label], phases))  # fmt: skip
    return rep.label, finish(model, draft, default_steps())
