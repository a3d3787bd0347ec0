"""Choosing channels: by bone, by channel name, by named group; the joint channels.

Groups (``right-leg``, ``upper-body``, ...) name bones of the CMU skeleton;
a group member the skeleton lacks is left out, so the groups also work on
skeletons with fewer bones.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence

import numpy as np

from .errors import DataError, UnknownNameError
from .skeleton import Skeleton

_ARM = ("humerus", "radius", "wrist", "hand", "thumb")
_FOREARM = ("radius", "wrist", "hand", "thumb")
_LEG = ("femur", "tibia", "foot", "toes")
_FORELEG = ("tibia", "foot", "toes")
_TORSO = ("lowerback", "upperback", "thorax")
_HEAD = ("lowerneck", "upperneck", "head")

GROUPS: dict[str, tuple[str, ...]] = {
    "right-leg": tuple("r" + b for b in _LEG),
    "left-leg": tuple("l" + b for b in _LEG),
    "right-foreleg": tuple("r" + b for b in _FORELEG),
    "left-foreleg": tuple("l" + b for b in _FORELEG),
    "right-arm": tuple("r" + b for b in _ARM),
    "left-arm": tuple("l" + b for b in _ARM),
    "right-forearm": tuple("r" + b for b in _FOREARM),
    "left-forearm": tuple("l" + b for b in _FOREARM),
    "torso": _TORSO,
    "head": _HEAD,
    "upper-body": _TORSO + _HEAD + tuple("r" + b for b in _ARM) + tuple("l" + b for b in _ARM),
}
"""Named groups of bones."""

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
        Each a bone (``rtibia``: all its channels), a channel (``rtibia.rx``)
        or a group (``right-leg``).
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
        For a name that is none of the above; the message lists valid names.
    """
    if isinstance(names, str):
        names = [names]
    allowed = set(skeleton.channels if among is None else among)
    chosen: set[str] = set()
    for name in names:
        found = _channels_of(name, skeleton)
        if found is None:
            valid = list(GROUPS) + ["root"] + list(skeleton.bone_names) + [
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
        bones = [b for b in GROUPS[name] if b in skeleton.bone_names]
        return [c for b in bones for c in _bone_channels(b, skeleton)]
    if name == "root" or name in skeleton.bone_names:
        return _bone_channels(name, skeleton)
    return None


def _bone_channels(bone: str, skeleton: Skeleton) -> list[str]:
    return [f"{bone}.{d}" for d in skeleton.dof_of(bone)]


def joint_channels(
    values: np.ndarray | Sequence[np.ndarray],
    channels: Sequence[str],
    *,
    threshold: float = NEAR_CONSTANT_STD,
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
    return tuple(
        c for c, s in zip(channels, std) if not c.startswith("root.") and np.isfinite(s) and s >= threshold
    )
