"""Choosing channels: by bone or joint, by channel name, by named group; the joint channels.

Groups (``right-leg``, ``upper-body``, ...) resolve on the naming schemes
of :mod:`mocapdmp.core.naming`: CMU's ASF bones (:data:`GROUPS`; a member
the skeleton lacks is left out, so the groups also work on skeletons with
fewer bones), and the BVH joints of Mixamo, CMU-BVH, LAFAN1 and
Bandai-Namco. Bone and joint names are always accepted as they are.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from .errors import DataError, UnknownNameError
from .naming import CMU_ASF_GROUPS, group_joints, match_joint
from .skeleton import Skeleton, body_root, root_chain

GROUPS: dict[str, tuple[str, ...]] = CMU_ASF_GROUPS
"""Named groups as CMU ASF bones; :func:`mocapdmp.core.naming.group_joints` resolves them on any skeleton."""

NEAR_CONSTANT_STD = 1e-3
"""Default threshold (in the skeleton's angle unit) below which a channel counts as constant."""

STD_FLOOR = 1e-6
"""The smallest standard deviation a normaliser divides by (a constant channel stays finite)."""


def resolve_channels(
    names: str | Iterable[str],
    skeleton: Skeleton,
    *,
    among: Sequence[str] | None = None,
) -> tuple[str, ...]:
    """Channel names for bone names, channel names and group names.

    Parameters
    ----------
    names
        Each a bone or BVH joint (``rtibia``, ``RightUpLeg``: all its
        channels; a BVH joint also without its ``prefix:``), a channel
        (``rtibia.rx``), a group (``right-leg``) or ``root`` (ASF: the
        root; BVH: the joint so named, else the body root, see
        :func:`mocapdmp.core.skeleton.body_root`).
    skeleton
        The skeleton that defines bones and channels.
    among
        If given, keep only these channels (e.g. a model's channels); a name
        that selects none of them is an error.

    Returns
    -------
    tuple of str
        The selected channels without repeats, in skeleton order.

    Raises
    ------
    UnknownNameError
        For a name that is none of the above; the message lists valid names
        (:class:`~mocapdmp.core.naming.UnknownSchemeError` for a group on a
        skeleton of no known naming scheme: it lists the joints).
    """
    if isinstance(names, str):
        names = [names]
    allowed = set(skeleton.channels if among is None else among)
    chosen: set[str] = set()
    for name in names:
        found = _channels_of(name, skeleton)
        if found is None:
            valid = list(GROUPS) + ["root"] + [n for n in skeleton.joint_names if n != "root"] + [
                c for c in skeleton.channels if c in allowed
            ]
            raise UnknownNameError("bone, channel or group", name, valid)
        found = [c for c in found if c in allowed]
        if not found:
            raise UnknownNameError(
                "bone, channel or group (no modelled channel)",
                name,
                sorted({c.split(".")[0] for c in allowed}) + sorted(allowed),
            )
        chosen.update(found)
    return tuple(c for c in skeleton.channels if c in chosen)


def _channels_of(name: str, skeleton: Skeleton) -> list[str] | None:
    if name in skeleton.channel_index:
        return [name]
    if name in GROUPS:
        return [c for b in group_joints(name, skeleton) for c in _bone_channels(b, skeleton)]
    joint = match_joint(name, skeleton)
    if joint is None and name == "root" and skeleton.is_bvh:
        joint = body_root(skeleton)
    if joint is not None:
        return _bone_channels(joint, skeleton)
    return None


def _bone_channels(bone: str, skeleton: Skeleton) -> list[str]:
    return [f"{bone}.{d}" for d in skeleton.dof_of(bone)]


def joint_channels(
    values: np.ndarray | Sequence[np.ndarray],
    channels: Sequence[str],
    *,
    threshold: float = NEAR_CONSTANT_STD,
    skeleton: Skeleton | None = None,
) -> tuple[str, ...]:
    """The default modelling selection: all but the root and nearly constant channels.

    Parameters
    ----------
    values : array, shape (n_frames, n_channels), or a list of such arrays
        The data the selection is made on (several motions are pooled).
    channels : sequence of str, length n_channels
    threshold : float
        A channel whose standard deviation over all frames is below this
        (in the angle unit; default 1e-3 degrees) is left out.
    skeleton : Skeleton, optional
        On a BVH skeleton the "root" left out is every joint from the ROOT
        down to the body root (Bandai: ``joint_Root`` and ``Hips``); without
        it, the channels named ``root.*``.

    Returns
    -------
    tuple of str
        On CMU subject 35 these are 50 channels: the root's 6 and
        lclavicle/rclavicle ry, rz and lfingers/rfingers rx drop out.
    """
    blocks = [values] if isinstance(values, np.ndarray) else list(values)
    if not blocks:
        raise DataError("no data to choose channels from")
    pooled = np.concatenate([np.asarray(b, dtype=np.float64) for b in blocks], axis=0)
    if pooled.shape[1] != len(channels):
        raise DataError(f"{pooled.shape[1]} value columns but {len(channels)} channels")
    std = np.nanstd(pooled, axis=0)
    roots = set(root_chain(skeleton)) if skeleton is not None else {"root"}
    return tuple(
        c for c, s in zip(channels, std) if c.rsplit(".", 1)[0] not in roots and np.isfinite(s) and s >= threshold
    )
