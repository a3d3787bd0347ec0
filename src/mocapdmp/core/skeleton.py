"""The skeleton of an ASF file as a frozen value.

Notation: a *bone* has a ``direction`` (unit vector in the global frame at
the reference pose), a ``length`` (in the ASF length unit), an ``axis``
(Euler angles, in the ASF angle unit, giving the bone's local frame) with
its rotation ``axis_order``, and a ``dof`` list (``rx``, ``ry``, ``rz``,
``tx``, ``ty``, ``tz``, ``l``). A *channel* is one dof of one bone, named
``bone.dof`` (``rtibia.rx``); the root's channels keep the ASF's upper case
(``root.TX``).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from .errors import UnknownNameError

ROTATION_DOFS = frozenset({"rx", "ry", "rz", "RX", "RY", "RZ"})


def is_rotation(channel: str) -> bool:
    """Whether channel ``bone.dof`` is an angle (``rx``, ``ry``, ``rz``; the root's ``RX``, ``RY``, ``RZ``).

    The one test of "is this channel an angle" (degree conversion, unwrapping,
    error reports in degrees); channels the model derives (root speeds) are not.
    """
    return channel.partition(".")[2] in ROTATION_DOFS


@dataclass(frozen=True)
class Units:
    """ASF ``:units``: mass and length scale factors and the angle unit (``deg`` or ``rad``)."""

    mass: float = 1.0
    length: float = 1.0
    angle: str = "deg"


@dataclass(frozen=True)
class Root:
    """ASF ``:root``: channel order, axis order, rest position and orientation."""

    order: tuple[str, ...] = ("TX", "TY", "TZ", "RX", "RY", "RZ")
    axis: str = "XYZ"
    position: tuple[float, float, float] = (0.0, 0.0, 0.0)
    orientation: tuple[float, float, float] = (0.0, 0.0, 0.0)


@dataclass(frozen=True)
class Bone:
    """One ASF ``:bonedata`` entry."""

    id: int
    name: str
    direction: tuple[float, float, float]
    length: float
    axis: tuple[float, float, float]
    axis_order: str = "XYZ"
    dof: tuple[str, ...] = ()
    limits: tuple[tuple[float, float], ...] = ()


@dataclass(frozen=True)
class Skeleton:
    """A parsed ASF skeleton.

    Attributes
    ----------
    name
        The ASF ``:name``.
    units
        Mass, length and angle units.
    root
        The root's channel order, axis and rest pose.
    bones
        The bones in ASF order (the root is not one of them).
    hierarchy
        ``(parent, children)`` pairs in ASF order; ``parent`` may be ``root``.
    asf_text
        The original ASF text, written back unchanged on export, so an
        exported pair carries byte-for-byte the same skeleton.
    version, documentation
        The ASF ``:version`` and ``:documentation`` text.
    """

    name: str
    units: Units
    root: Root
    bones: tuple[Bone, ...]
    hierarchy: tuple[tuple[str, tuple[str, ...]], ...]
    asf_text: str = field(repr=False, compare=False)
    version: str = "1.10"
    documentation: str = field(default="", repr=False)

    @cached_property
    def _by_name(self) -> dict[str, Bone]:
        return {b.name: b for b in self.bones}

    @cached_property
    def parents(self) -> dict[str, str]:
        """Map of bone name to its parent's name (``root`` for the root's children)."""
        out: dict[str, str] = {}
        for parent, children in self.hierarchy:
            for child in children:
                out[child] = parent
        return out

    @cached_property
    def children(self) -> dict[str, tuple[str, ...]]:
        """Map of bone name (and ``root``) to its children's names."""
        out: dict[str, list[str]] = {"root": []}
        for b in self.bones:
            out[b.name] = []
        for parent, kids in self.hierarchy:
            out.setdefault(parent, []).extend(kids)
        return {k: tuple(v) for k, v in out.items()}

    @property
    def bone_names(self) -> tuple[str, ...]:
        """Bone names in ASF order, without ``root``."""
        return tuple(b.name for b in self.bones)

    def bone(self, name: str) -> Bone:
        """The bone called ``name``; :class:`UnknownNameError` lists the valid names."""
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownNameError("bone", name, self.bone_names) from None

    def dof_of(self, name: str) -> tuple[str, ...]:
        """The channels' dof names of bone ``name`` (``root`` included)."""
        if name == "root":
            return self.root.order
        return self.bone(name).dof

    @cached_property
    def channels(self) -> tuple[str, ...]:
        """All channel names in ASF order: the root's, then each bone's dof."""
        out = [f"root.{d}" for d in self.root.order]
        for b in self.bones:
            out.extend(f"{b.name}.{d}" for d in b.dof)
        return tuple(out)

    @cached_property
    def channel_index(self) -> dict[str, int]:
        """Map of channel name to its column in :attr:`channels`."""
        return {c: i for i, c in enumerate(self.channels)}

    @cached_property
    def rotation_mask(self) -> tuple[bool, ...]:
        """For each channel, whether it is an angle (converted between deg and rad)."""
        return tuple(is_rotation(c) for c in self.channels)

    def topological_order(self) -> tuple[str, ...]:
        """Bone names with every parent before its children (``root`` first)."""
        order = ["root"]
        i = 0
        while i < len(order):
            order.extend(self.children.get(order[i], ()))
            i += 1
        return tuple(order)

    def same_structure(self, other: Skeleton) -> bool:
        """Whether ``other`` has the same bones, dof and hierarchy (lengths may differ)."""
        return (
            self.channels == other.channels
            and self.hierarchy == other.hierarchy
            and self.units.angle == other.units.angle
        )
