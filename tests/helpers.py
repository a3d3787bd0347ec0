"""Helpers the tests share (paths, trial lists, small builders)."""

from __future__ import annotations

from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DATA = Path(__file__).resolve().parent / "data"

WALK_TRIALS = [1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15, 16, 28, 30, 31, 32, 33, 34]
RUN_TRIALS = [17, 19, 20, 21, 22, 23, 24, 25, 26]

COLLECTED = pytest.StashKey[set]()
"""``config.stash[COLLECTED]``: the node ids this run collected, before ``-k``, ``-m`` or ``--deselect`` (conftest.py)."""


def as_from_a_terminal() -> None:
    """In a test's child process before exec (``preexec_fn``): SIGINT at its default, as a command started from a terminal has it.

    A suite started in the background by a shell without job control
    inherits an ignored SIGINT, which the program rightly keeps ignored;
    a test that sends Ctrl-C to a child would then wait for it in vain.
    """
    import signal

    signal.signal(signal.SIGINT, signal.SIG_DFL)


def all_cmu_amc(cmu35: Path) -> list[tuple[Path, float]]:
    """Every AMC file of the shared data with its frame rate."""
    files = [(cmu35 / "35_01.amc", 120.0)]
    files += [(p, 30.0) for p in sorted((cmu35 / "30fps").glob("*.amc"))]
    return files


# -- a Z-up copy of a Y-up motion ------------------------------------------------------------

Y_TO_Z = ((1.0, 0.0, 0.0), (0.0, 0.0, -1.0), (0.0, 1.0, 0.0))
"""The world rotation of :func:`to_z_up`: +90 degrees about X, so that Y (up) becomes Z and Z becomes -Y."""


def to_z_up(motion):  # type: ignore[no-untyped-def]
    """The same motion on a Z-up skeleton: every joint position is ``Y_TO_Z @ p``, every joint angle below the root unchanged.

    BVH: the ROOT's OFFSET and position channels are turned, and its
    rotation channels become those of ``Y_TO_Z @ R_root`` (its Euler order,
    continuous over time); the joints below it are untouched (their
    offsets live in the ROOT's frame). The ROOT needs its three position
    channels. ASF: the rest pose is turned (the root's position and
    orientation, every bone's direction and axis frame) and the root's
    translation channels with it; the dof values, and so the limits, are
    unchanged. The skeleton says ``up_axis="Z"`` and carries a header text
    written from its turned parts (for export).
    """
    import dataclasses

    import numpy as np

    from mocapdmp.core.kinematics import euler_matrix
    from mocapdmp.core.rotations import euler_to_matrix, matrix_to_euler, principal_euler
    from mocapdmp.io.asf import format_asf
    from mocapdmp.io.bvh import format_bvh_hierarchy

    R = np.array(Y_TO_Z)
    sk = motion.skeleton
    values = np.array(motion.values)
    col = {c: i for i, c in enumerate(motion.channels)}
    if sk.is_bvh:
        root = sk.joints[0]
        pos = [col.get(f"{root.name}.t{a}") for a in "xyz"]
        if any(c is None for c in pos):
            raise ValueError(f"the ROOT {root.name!r} needs its three position channels in the motion")
        values[:, pos] = values[:, pos] @ R.T
        order = root.rotation_order
        rot = [col.get(f"{root.name}.r{a.lower()}") for a in order]
        if order and all(c is not None for c in rot):
            turned = R @ euler_to_matrix(values[:, rot], order)
            values[:, rot] = matrix_to_euler(turned, order)
        elif order:
            raise ValueError(f"the ROOT {root.name!r} needs all its rotation channels in the motion")
        joints = (dataclasses.replace(root, offset=tuple(float(x) for x in R @ np.asarray(root.offset))), *sk.joints[1:])
        draft = dataclasses.replace(sk, joints=joints, up_axis="Z", bvh_text="")
        new = dataclasses.replace(draft, bvh_text=format_bvh_hierarchy(draft))
    else:
        unit = 1.0 if sk.units.angle == "deg" else np.pi / 180.0

        def frame(axis, order):  # type: ignore[no-untyped-def]
            """ASF axis angles (extrinsic ``order``, skeleton unit) of ``R @ C``."""
            C = euler_matrix(np.asarray(axis, dtype=np.float64) / unit, order)
            return tuple(float(x) * unit for x in principal_euler(R @ C, order.upper()[::-1])[::-1])

        trans = [col.get(f"root.T{a}") for a in "XYZ"]
        if any(c is None for c in trans):
            raise ValueError("the root needs its three translation channels in the motion")
        values[:, trans] = values[:, trans] @ R.T
        root = dataclasses.replace(sk.root, position=tuple(float(x) for x in R @ np.asarray(sk.root.position)),
                                   orientation=frame(sk.root.orientation, sk.root.axis))  # fmt: skip
        bones = tuple(
            dataclasses.replace(b, direction=tuple(float(x) for x in R @ np.asarray(b.direction)),
                                axis=frame(b.axis, b.axis_order))  # fmt: skip
            for b in sk.bones
        )
        text = format_asf(name=sk.name, units=sk.units, root=root, bones=bones, hierarchy=sk.hierarchy,
                          documentation="turned to Z up by the test suite", version=sk.version)  # fmt: skip
        new = dataclasses.replace(sk, root=root, bones=bones, up_axis="Z", asf_text=text)
    return motion.replace(values=values, skeleton=new)
