"""Figures and renders of models and motions (``mocapdmp plot``, ``mocapdmp render``)."""

from __future__ import annotations

from collections.abc import Callable, Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from ..core.channels import resolve_channels
from ..core.errors import ConfigError, DataError, UnknownNameError
from ..core.kinematics import forward_kinematics
from ..core.motion import Motion
from ..core.naming import GROUP_NAMES, group_joints
from ..core.skeleton import Skeleton, body_root, is_rotation
from ..io.atomic import atomic_path
from ..plots import (
    new_figure,
    plot_forcing,
    plot_interpolation,
    plot_joints,
    plot_latent,
    plot_loss,
    plot_reconstruction,
    plot_rmse,
    render_motion,
)

if TYPE_CHECKING:  # a render needs no model: `mocapdmp render` does not import torch
    from ..models import Model
    from ..models.generation import Blend

FIGURE_SUFFIXES = (".png", ".pdf", ".svg")


@dataclass(frozen=True)
class PlotRequest:
    """What a figure shows: the model, optionally motions, one of them, a channel, and kind-specific settings."""

    model: Model
    model_name: str
    motions: tuple[Motion, ...] = ()
    motion: str | None = None
    channel: str | None = None
    from_label: str | None = None
    to_label: str | None = None
    center: float | None = None
    frames: int | None = None
    missing: tuple[str, ...] = ()
    blend: Blend | None = None
    """A transition already made (the interpolation figure then draws it instead of blending anew)."""
    contacts: bool = True
    """The reconstruction figure: keep a filled leg's foot on the floor, as ``reconstruct`` does."""

    def pick(self) -> Motion:
        if not self.motions:
            raise ConfigError("this figure needs motions: give DATA.h5 (or an AMC file) after the model")
        if self.motion is None:
            return self.motions[0]
        for m in self.motions:
            if m.name == self.motion:
                return m
        raise UnknownNameError("motion", self.motion, [m.name for m in self.motions])

    def pick_channel(self, default: str | None = None, motion: Motion | None = None) -> str:
        """The channel asked for, or ``default`` (a knee: ``rtibia.rx`` on CMU, see :func:`_knee`), among the model's skeleton channels."""
        channels = self.model.source_channels
        channel = self.channel or default or _knee(self.model, motion)
        if channel not in channels:
            raise UnknownNameError("modelled channel", channel, channels)
        return channel


def _knee(model: Model, motion: Motion | None = None) -> str:
    """The default channel of the joints and reconstruction figures: the right knee's angle, else the first channel.

    ``rtibia.rx`` on CMU; on other skeletons the knee joint's (the top of
    ``right-foreleg``) angle that moves most in ``motion`` (or its first).
    """
    channels = model.source_channels
    if "rtibia.rx" in channels:
        return "rtibia.rx"
    try:
        knee = group_joints("right-foreleg", model.skeleton)
    except UnknownNameError:
        knee = ()
    angles = [c for c in channels if knee and c.rsplit(".", 1)[0] == knee[0] and is_rotation(c)]
    if not angles:
        return channels[0]
    if motion is not None and all(c in motion.channels for c in angles):
        return max(angles, key=lambda c: float(np.nanstd(motion.column(c))))
    return angles[0]


def _loss(req: PlotRequest):  # type: ignore[no-untyped-def]
    if not req.model.history:
        raise DataError(f"{req.model_name}: a {req.model.kind} model has no training history to plot")
    fig = new_figure()
    plot_loss(fig.subplots(), req.model.history, f"training loss: {req.model_name} ({req.model.kind})")
    return fig


def _rmse(req: PlotRequest):  # type: ignore[no-untyped-def]
    from .models import evaluate

    m = req.pick()
    score = evaluate(req.model, [m]).motions[0]
    fig = new_figure(10, 4.5)
    plot_rmse(fig.subplots(), score.rmse_deg, f"rollout RMSE per channel: {req.model_name} on {m.name}")
    return fig


def _joints(req: PlotRequest):  # type: ignore[no-untyped-def]
    from ..models.evaluation import reproduce

    m = req.pick()
    rep = reproduce(req.model, m)
    channel = req.pick_channel(motion=m)
    j = rep.channels.index(channel)
    fig = new_figure()
    plot_joints(fig.subplots(), rep.fps, rep.truth[:, j], rep.generated[:, j], channel,
                f"{channel}: {m.name} and the {req.model.kind} model's rollout ({req.model_name})")  # fmt: skip
    return fig


def forcing_terms(model: Model, motion: Motion) -> tuple[np.ndarray, np.ndarray, str]:
    """The forcing term a motion's free rollout uses, and the one that would make the DMP follow the motion.

    Both at the motion's first state's phase (:meth:`Model.phase_of`), the
    movement's period and its stored goal (a rhythmic movement's anchor), as
    :meth:`Model.reproduce` rolls it out; ``learned`` integrated from the
    motion's first latent state is that rollout. Returns ``(target, learned,
    what)``, arrays (T, K), ``what`` a short description for the figure.
    """
    from ..dmp import RhythmicDMP, target_force

    label = model.label_for(motion)
    mv = model.movement(label)
    dmp = mv.dmp
    m = motion.at_fps(mv.fps)
    values = model.values_of(m)
    z = model.encode(values)
    T = z.shape[0]
    if isinstance(dmp, RhythmicDMP):
        from ..models.inference import phase_of

        phase = phase_of(model, values[0], label)
        f_target = target_force(z, mv.dt, alpha=dmp.alpha, beta=dmp.beta_, tau=dmp.tau_, goal=dmp.anchor_)
        learned = dmp.forcing(dmp.phase(T, start=phase))
        what = f"from the phase of its first pose ({np.degrees(phase) % 360:.0f} deg), as its rollout"
    else:
        from ..dmp import canonical_phase

        tau = (T - 1) / (dmp.n_frames_ - 1)
        f_target = target_force(z, mv.dt, alpha=dmp.alpha, beta=dmp.beta_, tau=tau)
        learned = dmp.forcing(canonical_phase(T, mv.dt, alpha_s=dmp.alpha_s, tau=tau))
        what = "stretched to its length, as its rollout"
    return f_target, learned, what


def _forcing(req: PlotRequest):  # type: ignore[no-untyped-def]
    m = req.pick()
    f_target, learned, what = forcing_terms(req.model, m)
    label = req.model.label_for(m)
    K = min(f_target.shape[1], 5)
    fig = new_figure(8, 1.6 * K + 1)
    axes = fig.subplots(K, 1, sharex=True, squeeze=False)[:, 0]
    plot_forcing(list(axes), req.model.movement(label).fps, f_target[:, :K], learned[:, :K],
                 f"forcing term, {label} ({req.model_name}): what {m.name} needs against the learned one,\n{what}")  # fmt: skip
    return fig


def _latent(req: PlotRequest):  # type: ignore[no-untyped-def]
    if not req.motions:
        raise ConfigError("the latent figure needs motions: give DATA.h5 after the model")
    by_label: dict[str, list[np.ndarray]] = {}
    for m in req.motions:
        by_label.setdefault(m.label or m.name, []).append(req.model.encode(req.model.values_of(m)))
    latents = {k: np.concatenate(v) for k, v in by_label.items()}
    K = next(iter(latents.values())).shape[1]
    if K > 8:
        latents = {k: v[:, :8] for k, v in latents.items()}
        K = 8
    fig = new_figure(1.6 * K + 1, 1.6 * K + 1, layout=None)
    plot_latent(fig, latents, f"latent space of {req.model_name} ({req.model.kind}), by movement")
    return fig


def _interpolation(req: PlotRequest):  # type: ignore[no-untyped-def]
    from ..models.generation import blend

    labels = req.model.labels
    if len(labels) < 2:
        raise ConfigError(f"the interpolation figure needs a model with two movements; {req.model_name} knows {', '.join(labels)}")
    bl = req.blend
    if bl is None:
        bl = blend(req.model, req.from_label or labels[0], req.to_label or labels[1], center=req.center, frames=req.frames)
    a, b = bl.from_label, bl.to_label
    fig = new_figure(8, 5)
    axes = fig.subplots(2, 1, sharex=True)
    plot_interpolation(list(axes), bl.fps, bl.eta, bl.z, f"{a} to {b}: eta and the latent path ({req.model_name})")
    return fig


def _reconstruction(req: PlotRequest):  # type: ignore[no-untyped-def]
    from .reconstruct import reconstruct

    m = req.pick()
    channel = req.pick_channel(motion=m)
    missing = req.missing or (channel.split(".")[0],)
    chans = resolve_channels(list(missing), m.skeleton, among=m.channels)
    if channel not in chans:
        chans = (*chans, channel)
    n = m.n_frames
    r = reconstruct(req.model, m, missing=chans, frames=(n // 2, n), contacts=req.contacts)
    j = m.channels.index(channel)
    miss = np.zeros(n, dtype=bool)
    miss[n // 2 :] = True
    fig = new_figure(8, 5)
    axes = fig.subplots(2, 1, sharex=True)
    plot_reconstruction(list(axes), m.fps, m.values[:, j], r.motion.values[:, j], miss, channel,
                        f"{channel} of {m.name} missing in the second half, {r.method} ({req.model_name}): "
                        f"RMS {r.rmse_deg[channel]:.2f} deg")  # fmt: skip
    return fig


def _dynamics(req: PlotRequest):  # type: ignore[no-untyped-def]
    """``plot dynamics``: the residuals over time beside frames of the motion, and the torques of the main joints."""
    from ..core.kinematics import forward_kinematics
    from .dynamics import motion_dynamics
    from ..core.skeleton import body_root
    from ..plots import new_figure
    from ..plots.dynamics import plot_dynamics

    m = req.pick()
    ground = req.model.grounding.ground if req.model.grounding is not None else None
    d = motion_dynamics(m, ground)
    labels = req.model.labels
    label = m.label if m.label in labels else (labels[0] if len(labels) == 1 else None)
    reference = (getattr(req.model, "dynamics", None) or {}).get(label) if label is not None else None
    fig = new_figure(10, 8.5)
    pose = forward_kinematics(m)
    plot_dynamics(fig, d, pose, up="XYZ".index(m.skeleton.up_axis), body=pose.names.index(body_root(m.skeleton)),
                  reference=None if reference is None else reference.residual_mean_bw,
                  title=f"dynamics of {m.name} on a {d.mass:g} kg body ({req.model_name})")  # fmt: skip
    return fig


PLOTS: dict[str, Callable[[PlotRequest], Any]] = {
    "loss": _loss,
    "rmse": _rmse,
    "joints": _joints,
    "forcing": _forcing,
    "latent": _latent,
    "interpolation": _interpolation,
    "reconstruction": _reconstruction,
    "dynamics": _dynamics,
}
"""Figure kinds (``mocapdmp plot KIND``)."""


def plot_to_file(kind: str, request: PlotRequest, out: str | PathLike[str], *, force: bool = False) -> Path:
    """Draw figure ``kind`` and save it (PNG, PDF or SVG by the suffix), atomically."""
    if kind not in PLOTS:
        raise UnknownNameError("figure kind", kind, PLOTS)
    path = Path(out)
    if path.suffix.lower() not in FIGURE_SUFFIXES:
        raise ConfigError(f"--out {path}: expected a file ending in {', '.join(FIGURE_SUFFIXES)}")
    fig = PLOTS[kind](request)
    with atomic_path(path, force=force, keep_suffix=True) as tmp:
        fig.savefig(tmp, dpi=120, format=path.suffix[1:].lower())
    return path


def render_to_file(
    motion: Motion,
    out: str | PathLike[str],
    *,
    compare: Motion | None = None,
    highlight: Sequence[str] = (),
    fps: float | None = None,
    view: str = "side",
    force: bool = False,
) -> Path:
    """A stick-figure animation (GIF, MP4) or filmstrip (PNG) of a motion, optionally beside another."""
    from ..plots.render import check_render

    path = Path(out)
    check_render(path, view)  # before the temporary file: an error names the user's file
    for m in (motion, compare):
        if m is not None and not np.isfinite(m.values).all():  # a stick figure needs every joint in every frame
            raise DataError(f"motion {m.name!r} has missing values (NaN); fill them first (mocapdmp reconstruct)")
    poses = [forward_kinematics(motion)]
    titles = [motion.name]
    if compare is not None:
        if not compare.skeleton.same_structure(motion.skeleton):
            raise DataError("--compare: the two motions are on different skeletons")
        poses.append(forward_kinematics(compare))
        titles.append(compare.name)
    bones = highlighted(highlight, motion.skeleton)
    with atomic_path(path, force=force, keep_suffix=True) as tmp:
        render_motion(poses, tmp, fps=fps or motion.fps, titles=titles, highlight=bones, view=view,
                      body=body_root(motion.skeleton))  # fmt: skip
    return path


def highlighted(names: Sequence[str], skeleton: Skeleton) -> list[str]:
    """The points of the forward kinematics' pose that ``--highlight`` names (bones, joints, channels, groups).

    A group resolves on the skeleton's naming scheme (an unknown scheme is an
    error listing the joints; joint names still work); on BVH a highlighted
    joint's End Sites are highlighted with it, so its last segment is drawn red too.
    """
    if not names:
        return []
    out = {c.rsplit(".", 1)[0] for c in resolve_channels(list(names), skeleton)}
    for name in names:
        if name in GROUP_NAMES:
            out.update(group_joints(name, skeleton))
        elif name in skeleton.joint_names:
            out.add(name)
    if skeleton.is_bvh:
        out.update(j.name for j in skeleton.joints if j.end_site and j.parent in out)
    return sorted(out)
