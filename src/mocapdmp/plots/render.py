"""Stick-figure animations from forward kinematics: GIF, MP4 (with ffmpeg) or a PNG filmstrip.

Every format draws the view it is asked for (``side``, ``front`` or
``3d``); the camera follows the travelling root, the floor is at the
lowest foot, and 3D views have equal axes (a metre is as long up as
across). GIF frame delays are whole centiseconds, so a GIF gets
per-frame delays whose mean is exactly ``1000 / fps`` ms (30 fps: 30, 40,
30, 30, 40, ... ms), written with Pillow directly; above
:data:`GIF_MAX_FPS` it shows every second (third, ...) frame, as viewers
play shorter delays slower, not faster.
"""

from __future__ import annotations

import shutil
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import numpy as np

from ..core.errors import ConfigError, UnknownNameError
from ..core.kinematics import Pose

VIEWS = ("side", "front", "3d")
UP = 1  # CMU skeletons are Y-up
GIF_MAX_FPS = 50.0
"""Frames per second a GIF plays at most (browsers stretch delays under 20 ms to 100 ms)."""


def _project(p: np.ndarray, view: str) -> np.ndarray:
    # side: forward (Z) across, up (Y) vertical; front: X across
    if view == "side":
        return p[..., [2, 1]]
    return p[..., [0, 1]]


def _segments(pose: Pose) -> list[tuple[int, int]]:
    return [(p, i) for i, p in enumerate(pose.parents) if p >= 0]


def gif_durations(n_frames: int, fps: float) -> list[int]:
    """Per-frame GIF delays in ms, whole centiseconds, whose sum after frame k stays within 5 ms of ``k * 1000 / fps``."""
    ticks = np.round(np.arange(n_frames + 1) * 100.0 / fps).astype(int)
    return [int(10 * d) for d in np.maximum(np.diff(ticks), 1)]


class _Scene:
    """The figure, its axes and line artists for one view, redrawn frame by frame."""

    def __init__(self, fig: Any, poses: Sequence[Pose], view: str, highlight: set[int], titles: Sequence[str],
                 axes: Sequence[Any]) -> None:  # fmt: skip
        self.poses, self.view, self.axes = poses, view, list(axes)
        feet = [i for i, n in enumerate(poses[0].names) if "foot" in n.lower() or "toe" in n.lower()]
        feet = feet or list(range(len(poses[0].names)))
        self.ground = min(float(p.positions[:, feet, UP].min()) for p in poses)
        self.height = max(float(p.positions[..., UP].max()) for p in poses) - self.ground + 1e-9
        self.segs = _segments(poses[0])
        self.lines: list[list[Any]] = []
        for r, (pose, ax) in enumerate(zip(poses, self.axes)):
            colour = ["#1f3b73", "#2ca02c"][r % 2]
            lines = []
            for _a, b in self.segs:
                c = "#d62728" if b in highlight else colour
                (ln,) = ax.plot([], [], [], color=c, lw=1.5) if view == "3d" else ax.plot([], [], color=c, lw=1.5)
                lines.append(ln)
            self.lines.append(lines)
            if view == "3d":
                ax.set_xlabel("x")
                ax.set_ylabel("z")
                ax.set_zlabel("height")
                ax.set_box_aspect((1, 1, 1))  # with equal spans below: equal axes
            else:
                ax.set_aspect("equal")
                ax.axhline(self.ground, color="0.6", lw=0.8)
            if r < len(titles) and titles[r]:
                ax.set_title(titles[r])

    def limits(self, r: int, k: int) -> None:
        """The camera follows the root; the frame is a little larger than the body."""
        ax, P = self.axes[r], self.poses[r].positions
        h = self.height
        if self.view == "3d":
            cx, cz = float(P[k, 0, 0]), float(P[k, 0, 2])
            half = 0.6 * h
            ax.set_xlim(cx - half, cx + half)
            ax.set_ylim(cz - half, cz + half)
            ax.set_zlim(self.ground, self.ground + 2 * half)
            return
        centre = float(_project(P[k, 0], self.view)[0])
        ax.set_xlim(centre - 0.65 * h, centre + 0.65 * h)
        ax.set_ylim(self.ground - 0.05 * h, self.ground + 1.1 * h)

    def draw(self, k: int) -> list[Any]:
        for r, (pose, lines) in enumerate(zip(self.poses, self.lines)):
            P = pose.positions[k]
            self.limits(r, k)
            for ln, (a, b) in zip(lines, self.segs):
                if self.view == "3d":
                    ln.set_data([P[a, 0], P[b, 0]], [P[a, 2], P[b, 2]])
                    ln.set_3d_properties([P[a, 1], P[b, 1]])
                else:
                    q = _project(P[[a, b]], self.view)
                    ln.set_data(q[:, 0], q[:, 1])
        return [ln for lines in self.lines for ln in lines]


def _floor_3d(ax: Any, scene: _Scene, r: int, k: int) -> None:
    P = scene.poses[r].positions
    cx, cz, half = float(P[k, 0, 0]), float(P[k, 0, 2]), 0.6 * scene.height
    xs = np.array([cx - half, cx + half])
    zs = np.array([cz - half, cz + half])
    X, Z = np.meshgrid(xs, zs)
    ax.plot_surface(X, Z, np.full_like(X, scene.ground), color="0.85", alpha=0.5, linewidth=0)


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
    view
        ``side``, ``front`` or ``3d``, in every format.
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
    hl = {i for i, n in enumerate(poses[0].names) if n in set(highlight)}
    projection = {"projection": "3d"} if view == "3d" else {}

    if suffix == ".png":
        count = frames or 8
        picks = np.linspace(0, n_frames - 1, count).round().astype(int)
        fig = new_figure(1.6 * count * (1.3 if view == "3d" else 1.0), 2.4 * len(poses) * (1.3 if view == "3d" else 1.0))
        for r, pose in enumerate(poses):
            for c, k in enumerate(picks):
                ax = fig.add_subplot(len(poses), count, r * count + c + 1, **projection)
                scene = _Scene(fig, [pose], view, hl, [], [ax])
                scene.draw(int(k))
                if view == "3d":
                    _floor_3d(ax, scene, 0, int(k))
                    ax.set_xticklabels([])
                    ax.set_yticklabels([])
                    ax.set_zticklabels([])
                    ax.set_xlabel("")
                    ax.set_ylabel("")
                    ax.set_zlabel("")
                else:
                    ax.set_xticks([])
                    ax.set_yticks([])
                ax.set_title(f"{titles[r] + ' ' if r < len(titles) and c == 0 else ''}t={k / fps:.2f}s", fontsize=7)
        fig.savefig(out, dpi=100)
        return out

    fig = new_figure(4.0 * len(poses), 4.5)
    if view == "3d":
        ax = fig.add_subplot(projection="3d")
        axes = [ax] * len(poses)
    else:
        axes = list(fig.subplots(1, len(poses), squeeze=False)[0])
    scene = _Scene(fig, poses, view, hl, titles, axes)
    if suffix == ".gif":
        step = int(np.ceil(fps / GIF_MAX_FPS - 1e-9))
        _write_gif(fig, scene, range(0, n_frames, step), fps / step, out)
        return out
    from matplotlib.animation import FFMpegWriter, FuncAnimation

    anim = FuncAnimation(fig, scene.draw, frames=n_frames, interval=1000 / fps, blit=False)
    anim.save(str(out), writer=FFMpegWriter(fps=fps))
    return out


def _write_gif(fig: Any, scene: _Scene, frames: range, fps: float, out: Path) -> None:
    """Each frame drawn and grabbed, then saved by Pillow with per-frame delays (:func:`gif_durations`)."""
    from PIL import Image

    images = []
    for k in frames:
        scene.draw(k)
        fig.canvas.draw()
        rgba = np.asarray(fig.canvas.buffer_rgba())
        images.append(Image.fromarray(rgba[..., :3].copy()).quantize(colors=64, method=Image.Quantize.MEDIANCUT))
    first, rest = images[0], images[1:]
    first.save(out, format="GIF", save_all=True, append_images=rest, duration=gif_durations(len(images), fps), loop=0,
               disposal=1)  # fmt: skip
