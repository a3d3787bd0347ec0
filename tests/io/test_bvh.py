"""BVH export: FK of the BVH equals FK of the AMC on every CMU file."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core.kinematics import forward_kinematics
from mocapdmp.io import read_amc
from mocapdmp.io.bvh import metres_per_unit, read_bvh, write_bvh

from ..helpers import all_cmu_amc


def bone_ends(bvh, skeleton):
    """ASF bone ends from BVH joints: a bone's end is its first child's joint, or its End Site."""
    pos = bvh.positions()
    index = {n: i for i, n in enumerate(bvh.joints)}
    out = {"root": pos[:, index["root"]]}
    for b in skeleton.bone_names:
        kids = skeleton.children.get(b, ())
        out[b] = pos[:, index[kids[0]]] if kids else pos[:, index[f"{b}/end"]]
    return out


@pytest.mark.parametrize("index", range(32))
def test_bvh_positions_equal_amc_positions(cmu35, cmu35_skeleton, tmp_path, index):
    path, fps = all_cmu_amc(cmu35)[index]
    m = read_amc(path, cmu35_skeleton, fps=fps)
    out = write_bvh(m, tmp_path / "m.bvh")
    bvh = read_bvh(out)
    assert bvh.frame_time == pytest.approx(1 / fps) and bvh.motion.shape[0] == m.n_frames
    fk = forward_kinematics(m)
    ends = bone_ends(bvh, cmu35_skeleton)
    for i, name in enumerate(fk.names):
        np.testing.assert_allclose(ends[name], fk.positions[:, i], atol=1e-6, rtol=0)


def test_metres(walk_120, tmp_path):
    m = walk_120.frames(0, 5)
    k = metres_per_unit(m.skeleton.units.length)
    assert k == pytest.approx(2.54 / 100 / 0.45)
    bvh = read_bvh(write_bvh(m, tmp_path / "m.bvh", scale=k))
    fk = forward_kinematics(m)
    ends = bone_ends(bvh, m.skeleton)
    np.testing.assert_allclose(ends["head"], fk.positions[:, fk.names.index("head")] * k, atol=1e-6)
    # a standing person is about 1.5 to 2 m from feet to head
    height = ends["head"][0, 1] - ends["ltoes"][0, 1]
    assert 1.2 < height < 2.0
