"""The stick-figure renderer: the camera on the body root, GIF frames that are the full drawing of their frame."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core.kinematics import forward_kinematics
from mocapdmp.core.skeleton import body_root
from mocapdmp.plots.charts import new_figure
from mocapdmp.plots.render import _frame_drawer, _Palette, _Scene, render_motion
from mocapdmp.services.dataset import read_bvh_motion


@pytest.fixture(scope="module")
def bandai_walk(bandai1):  # type: ignore[no-untyped-def]
    """A Bandai-Namco walk: a static ``joint_Root`` carries ``Hips``, which travels about 5 m."""
    return read_bvh_motion(bandai1 / "walk_happy_001.bvh", label="walk")


def scene(poses, view, body, highlight=frozenset(), titles=()):  # type: ignore[no-untyped-def]
    fig = new_figure(4.0 * len(poses), 4.5)
    if view == "3d":
        axes = [fig.add_subplot(projection="3d")] * len(poses)
    else:
        axes = list(fig.subplots(1, len(poses), squeeze=False)[0])
    return fig, _Scene(fig, poses, view, set(highlight), titles, axes, body)


@pytest.mark.parametrize("view", ["side", "front", "3d"])
def test_the_camera_follows_the_body_root_and_carriers_are_not_drawn(bandai_walk, view):
    pose = forward_kinematics(bandai_walk)
    body = pose.names.index(body_root(bandai_walk.skeleton))
    carrier = pose.names.index("joint_Root")
    assert pose.parents[body] == carrier
    travel = np.ptp(pose.positions[:, body, [0, 2]], axis=0).max()
    assert travel > 3 * np.ptp(pose.positions[0, :, 1])  # it walks several body heights away from joint_Root
    fig, sc = scene([pose], view, body)
    assert all(carrier not in seg for seg in sc.segs)
    assert len(sc.segs) == len(pose.names) - 2  # a bone per joint but the two at the top
    ax = sc.axes[0]
    for k in np.linspace(0, pose.positions.shape[0] - 1, 7).round().astype(int):
        sc.draw(int(k))
        ends = sc.lines[0].get_segments() if view != "3d" else sc.segments(0, int(k))
        ends = np.asarray(ends).reshape(-1, 3 if view == "3d" else 2)
        limits = [ax.get_xlim(), ax.get_ylim()] + ([ax.get_zlim()] if view == "3d" else [])
        for d, (lo, hi) in enumerate(limits):
            assert lo <= ends[:, d].min() and ends[:, d].max() <= hi, (k, d)  # the whole body is in the picture


def test_render_motion_defaults_to_the_first_joint(cmu35_30fps, tmp_path):
    """An ASF pose's first joint is its root: the default and the named body root draw the same GIF."""
    pose = forward_kinematics(cmu35_30fps[2].frames(0, 8))
    a = render_motion([pose], tmp_path / "a.gif", fps=30)
    b = render_motion([pose], tmp_path / "b.gif", fps=30, body="root")
    assert a.read_bytes() == b.read_bytes()


@pytest.mark.parametrize("view", ["side", "3d"])
def test_gif_frames_are_the_full_drawing_of_their_frame(bandai_walk, bandai1, view):
    """Blitting draws only what moves, over a background: each frame is the same picture as a whole redraw."""
    other = read_bvh_motion(bandai1 / "walk_normal_001.bvh", label="walk")
    poses = [forward_kinematics(bandai_walk), forward_kinematics(other)]
    body = poses[0].names.index("Hips")
    leg = {poses[0].names.index(n) for n in ("UpperLeg_R", "LowerLeg_R", "Foot_R")}
    fig, sc = scene(poses, view, body, leg, ("happy", "normal"))
    draw = _frame_drawer(fig, sc, 0)
    whole, sc_whole = scene(poses, view, body, leg, ("happy", "normal"))
    sc_whole.draw(0)
    whole.canvas.draw()
    whole.set_layout_engine("none")  # the layout held after the first frame, as the drawer holds it
    for k in (0, 40, 150):
        blitted = draw(k).copy()
        sc_whole.draw(k)
        whole.canvas.draw()
        np.testing.assert_array_equal(blitted, np.asarray(whole.canvas.buffer_rgba()), err_msg=f"frame {k}")


def test_gif_palette_keeps_drawn_colours_and_maps_near_ones_to_the_nearest():
    white, blue, red = (255, 255, 255), (31, 59, 115), (214, 39, 40)
    rgba = np.zeros((40, 60, 4), dtype=np.uint8)
    rgba[..., :3], rgba[..., 3] = white, 255
    rgba[5:15, 5:15, :3] = blue
    rgba[20:22, :, :3] = red
    rgba[30, :, :3] = [(255 - i, 255 - i, 255 - i) for i in range(60)]  # a grey ramp: more shades than entries
    palette = _Palette([rgba], colours=8)
    assert len(palette.colours) <= 8
    im = palette.image(rgba)
    assert im.mode == "P"
    back = np.asarray(im.convert("RGB")).astype(int)
    for y, x, colour in ((0, 0, white), (10, 10, blue), (21, 30, red)):
        assert tuple(back[y, x]) == colour  # the frequent colours come back exactly
    error = np.sqrt(((back - rgba[..., :3].astype(int)) ** 2).sum(axis=2))
    nearest = np.sqrt(((rgba[..., None, :3].astype(int) - palette.colours[None, None]) ** 2).sum(axis=3)).min(axis=2)
    np.testing.assert_allclose(error, nearest)  # every pixel on its nearest entry
    assert im.size == (60, 40)
