"""Stick-figure animations from forward kinematics: GIF, MP4 (with ffmpeg) or a PNG filmstrip."""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from ..core.errors import ConfigError, UnknownNameError
from ..core.kinematics import Pose

VIEWS = ("side", "front", "3d")
UP = 1  # CMU skeletons are Y-up


def _project(p: np.ndarray, view: str) -> np.ndarray:
    # side: forward (Z) across, up (Y) vertical; front: X across
    if view == "side":
        return p[..., [2, 1]]
    return p[..., [0, 1]]


def _segments(pose: Pose) -> list[tuple[int, int]]:
    return [(p, i) for i, p in enumerate(pose.parents) if p >= 0]


def render_motion(
    poses: Sequence[Pose],
    out: Path,
    *,
    fps: float,
    titles: Sequence[str] = (),
    highlight: Sequence[str] = (),
    view: str = "side",
    frames: int | None = None,
) -> Path:
    """Draw one or two poses side by side (or over each other in 3D) and write the animation.

    Parameters
    ----------
    poses
        One pose, or two to compare (demonstration and generated, original and reconstructed).
    out
        ``.gif`` (Pillow), ``.mp4`` (needs ffmpeg) or ``.png`` (a filmstrip of frames).
    highlight
        Bone names drawn in red (e.g. the reconstructed right leg).
    frames
        For a PNG, how many frames the strip shows (default 8).
    """
    if view not in VIEWS:
        raise UnknownNameError("view", view, VIEWS)
    suffix = out.suffix.lower()
    if suffix not in (".gif", ".mp4", ".png"):
        raise ConfigError(f"--out {out}: expected .gif, .mp4 or .png")
    if suffix == ".mp4" and shutil.which("ffmpeg") is None:
        raise ConfigError("MP4 needs ffmpeg, which is not installed here; write a .gif instead (or install ffmpeg)")
    from .charts import new_figure

    n_frames = min(p.positions.shape[0] for p in poses)
    # feet on the floor: the ground plane at the lowest foot height of all poses
    feet = [i for i, n in enumerate(poses[0].names) if "foot" in n or "toes" in n] or list(range(len(poses[0].names)))
    ground = min(float(p.positions[:, feet, UP].min()) for p in poses)
    hl = {i for i, n in enumerate(poses[0].names) if n in set(highlight)}
    segs = _segments(poses[0])

    height = max(float(p.positions[..., UP].max()) for p in poses) - ground + 1e-9

    def limits(points: np.ndarray, k: int) -> tuple[tuple[float, float], tuple[float, float]]:
        # the camera follows the root across the floor; the frame is a little larger than the body
        centre = float(points[k, 0, 0])
        return (centre - 0.65 * height, centre + 0.65 * height), (ground - 0.05 * height, ground + 1.1 * height)

    if suffix == ".png":
        count = frames or 8
        picks = np.linspace(0, n_frames - 1, count).round().astype(int)
        fig = new_figure(1.6 * count, 2.4 * len(poses))
        axes = fig.subplots(len(poses), count, squeeze=False)
        for r, pose in enumerate(poses):
            pts = _project(pose.positions, "front" if view == "front" else "side")
            for c, k in enumerate(picks):
                ax = axes[r][c]
                xl, yl = limits(pts, k)
                for a, b in segs:
                    ax.plot(pts[k, [a, b], 0], pts[k, [a, b], 1], color="#d62728" if b in hl else "#1f3b73", lw=1.5)
                ax.axhline(ground, color="0.6", lw=0.8)
                ax.set_xlim(xl)
                ax.set_ylim(yl)
                ax.set_aspect("equal")
                ax.set_xticks([])
                ax.set_yticks([])
                ax.set_title(f"{titles[r] + ' ' if r < len(titles) and c == 0 else ''}t={k / fps:.2f}s", fontsize=7)
        fig.savefig(out, dpi=100)
        return out

    from matplotlib.animation import FFMpegWriter, FuncAnimation, PillowWriter

    fig = new_figure(4.0 * len(poses), 4.5)
    artists = []
    if view == "3d":
        ax = fig.add_subplot(projection="3d")
        axes = [ax] * len(poses)
    else:
        axes = fig.subplots(1, len(poses), squeeze=False)[0]
    for r, (pose, ax) in enumerate(zip(poses, axes)):
        colour = ["#1f3b73", "#2ca02c"][r % 2]
        lines = []
        for a, b in segs:
            c = "#d62728" if b in hl else colour
            if view == "3d":
                (ln,) = ax.plot([], [], [], color=c, lw=1.5)
            else:
                (ln,) = ax.plot([], [], color=c, lw=1.5)
            lines.append(ln)
        artists.append(lines)
        if view == "3d":
            P = poses[0].positions
            lo, hi = P.reshape(-1, 3).min(0), P.reshape(-1, 3).max(0)
            ax.set_xlim(lo[0], hi[0])
            ax.set_ylim(lo[2], hi[2])
            ax.set_zlim(ground, hi[1])
            ax.set_xlabel("x")
            ax.set_ylabel("z")
            ax.set_zlabel("height")
        else:
            pts = _project(pose.positions, view)
            xl, yl = limits(pts, 0)
            ax.set_xlim(xl)
            ax.set_ylim(yl)
            ax.set_aspect("equal")
            ax.axhline(ground, color="0.6", lw=0.8)
            ax.set_xlabel("forward" if view == "side" else "sideways")
            ax.set_ylabel("height")
        if r < len(titles):
            ax.set_title(titles[r])

    def update(k: int):  # type: ignore[no-untyped-def]
        for r, (pose, lines) in enumerate(zip(poses, artists)):
            P = pose.positions[k]
            if view != "3d":
                axes[r].set_xlim(limits(_project(pose.positions, view), k)[0])
            for ln, (a, b) in zip(lines, segs):
                if view == "3d":
                    ln.set_data([P[a, 0], P[b, 0]], [P[a, 2], P[b, 2]])
                    ln.set_3d_properties([P[a, 1], P[b, 1]])
                else:
                    q = _project(P[[a, b]], view)
                    ln.set_data(q[:, 0], q[:, 1])
        return [ln for lines in artists for ln in lines]

    anim = FuncAnimation(fig, update, frames=n_frames, interval=1000 / fps, blit=False)
    writer = PillowWriter(fps=fps) if suffix == ".gif" else FFMpegWriter(fps=fps)
    anim.save(str(out), writer=writer)
    return out
