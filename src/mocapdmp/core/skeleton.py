"""The skeleton of an ASF or a BVH file as a frozen value.

One type serves both formats, so every layer above handles one kind of
skeleton; :attr:`Skeleton.kind` says which file it came from.

ASF (``kind="asf"``). A *bone* has a ``direction`` (unit vector in the
global frame at the reference pose), a ``length`` (in the ASF length unit),
an ``axis`` (Euler angles, in the ASF angle unit, giving the bone's local
frame) with its rotation ``axis_order``, and a ``dof`` list (``rx``,
``ry``, ``rz``, ``tx``, ``ty``, ``tz``, ``l``). A *channel* is one dof of
one bone, named ``bone.dof`` (``rtibia.rx``); the root's channels keep the
ASF's upper case (``root.TX``).

BVH (``kind="bvh"``). A *joint* (:class:`Joint`) has an ``OFFSET`` from its
parent joint, in the parent's frame, and the channels of the file in file
order. Its channels are named ``joint.dof`` with the dof in lower case:
``Xposition`` is ``tx``, ``Zrotation`` is ``rz`` (``Hips.tx``,
``UpperLeg_R.rz``), the ROOT's too: a BVH ROOT is named like any other joint
(Bandai's ``joint_Root.tx``), never ``root``. The rotation channels of a
joint, in file order, are its intrinsic Euler order: ``Zrotation Xrotation
Yrotation`` is ``R = Rz Rx Ry`` (``Joint.rotation_order == "ZXY"``). End
Sites are joints without channels named ``<parent>/end``. The joint that
carries the body's travel is :func:`body_root` (``root`` on ASF).
"""

from __future__ import annotations

from dataclasses import dataclass, field
from functools import cached_property

from .errors import DataError, UnknownNameError

ROTATION_DOFS = frozenset({"rx", "ry", "rz", "RX", "RY", "RZ"})

BVH_CHANNELS: dict[str, str] = {
    "Xposition": "tx", "Yposition": "ty", "Zposition": "tz",
    "Xrotation": "rx", "Yrotation": "ry", "Zrotation": "rz",
}  # fmt: skip
"""BVH channel keywords and the dof names of their channels."""

END_SITE_SUFFIX = "/end"
"""An End Site under joint ``J`` is the joint ``J/end`` (a second one ``J/end2``, ...)."""


DERIVED_CHANNELS: tuple[str, ...] = ("root.forward", "root.sideways", "root.yaw_rate")
"""Channels a model derives from the body root's travel and turn (see :mod:`mocapdmp.models.rootmotion`):
they are model channels on every skeleton, but no skeleton's."""


def is_rotation(channel: str) -> bool:
    """Whether channel ``bone.dof`` is an angle (``rx``, ``ry``, ``rz``; the root's ``RX``, ``RY``, ``RZ``).

    The one test of "is this channel an angle" (degree conversion, unwrapping,
    error reports in degrees); channels the model derives (root speeds) are not.
    """
    return channel.rpartition(".")[2] in ROTATION_DOFS


@dataclass(frozen=True)
class Units:
    """Units of a skeleton's numbers.

    Attributes
    ----------
    mass, length
        ASF ``:units`` scale factors (ASF lengths divided by ``length`` are
        inches). BVH skeletons have ``length = 1``: lengths as in the file.
    angle
        ``deg`` or ``rad`` (BVH: always ``deg``).
    metres_per_unit
        Metres per length unit of the file. ``None`` on ASF skeletons, where
        it follows from ``length`` (:attr:`Skeleton.metres_per_unit`); a BVH
        file does not say its unit, so its reader takes it as a parameter.
    length_name
        The length unit's name where known (``cm`` for a BVH read as
        centimetres), else ``""``.
    """

    mass: float = 1.0
    length: float = 1.0
    angle: str = "deg"
    metres_per_unit: float | None = None
    length_name: str = ""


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
class Joint:
    """One BVH joint (ROOT or JOINT) or End Site.

    Attributes
    ----------
    name
        Its name in channel names: the file's, with any ``.`` replaced by
        ``_`` (so that ``joint.dof`` splits at its last dot); End Sites are
        ``<parent>/end``.
    parent
        The parent joint's name; ``None`` for the ROOT.
    offset
        The ``OFFSET``: its position in the parent's frame at rest, in the
        file's length unit.
    channels
        Its BVH channel keywords in file order (``Xposition``, ...,
        ``Zrotation``); empty for End Sites and joints without channels.
    end_site
        Whether it is an End Site.
    source_name
        Its name in the file where that differs from ``name``, else ``""``.
    """

    name: str
    parent: str | None
    offset: tuple[float, float, float]
    channels: tuple[str, ...] = ()
    end_site: bool = False
    source_name: str = ""

    def __post_init__(self) -> None:
        bad = [c for c in self.channels if c not in BVH_CHANNELS]
        if bad:
            raise UnknownNameError("BVH channel", bad[0], BVH_CHANNELS)
        if len(set(self.channels)) != len(self.channels):
            raise DataError(f"joint {self.name!r}: a channel appears twice in {' '.join(self.channels)}")
        if self.end_site and self.channels:
            raise DataError(f"End Site {self.name!r} cannot have channels")

    @property
    def dof(self) -> tuple[str, ...]:
        """Its channels' dof names in file order (``tx``, ..., ``rz``)."""
        return tuple(BVH_CHANNELS[c] for c in self.channels)

    @property
    def rotation_order(self) -> str:
        """The axes of its rotation channels in file order (``ZXY``): ``R = Rz Rx Ry``; ``""`` if none."""
        return "".join(c[0] for c in self.channels if c.endswith("rotation"))

    @property
    def position_axes(self) -> str:
        """The axes of its position channels in file order (``XYZ``); ``""`` if none."""
        return "".join(c[0] for c in self.channels if c.endswith("position"))

    @property
    def file_name(self) -> str:
        """Its name as written in the file."""
        return self.source_name or self.name


@dataclass(frozen=True)
class Skeleton:
    """A parsed ASF or BVH skeleton.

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
    kind
        ``asf`` or ``bvh``: the format the skeleton came from.
    joints
        BVH: every joint and End Site in file order (parents first). ASF:
        empty (its bones are in ``bones``).
    bvh_text
        BVH: the file's header, from ``HIERARCHY`` up to ``MOTION``, kept as
        read so that an export writes the same hierarchy (as ``asf_text``
        does for ASF). ASF: empty.
    up_axis
        The axis that points up (``Y`` for CMU and most BVH).

    For a BVH skeleton ``bones`` is empty and ``root`` is unused; ``hierarchy``
    lists its joints' children (End Sites left out) with the ROOT as a
    parent like any other joint, and ``bone_names`` its joints.
    """

    name: str
    units: Units
    root: Root
    bones: tuple[Bone, ...]
    hierarchy: tuple[tuple[str, tuple[str, ...]], ...]
    asf_text: str = field(repr=False, compare=False)
    version: str = "1.10"
    documentation: str = field(default="", repr=False)
    kind: str = "asf"
    joints: tuple[Joint, ...] = field(default=(), repr=False)
    bvh_text: str = field(default="", repr=False, compare=False)
    up_axis: str = "Y"

    def __post_init__(self) -> None:
        if self.kind not in ("asf", "bvh"):
            raise DataError(f"skeleton kind must be 'asf' or 'bvh', got {self.kind!r}")
        if self.up_axis not in ("X", "Y", "Z"):
            raise DataError(f"up axis must be X, Y or Z, got {self.up_axis!r}")

    @property
    def is_bvh(self) -> bool:
        return self.kind == "bvh"

    @cached_property
    def _joint_by_name(self) -> dict[str, Joint]:
        return {j.name: j for j in self.joints}

    def joint(self, name: str) -> Joint:
        """The BVH joint (or End Site) called ``name``; :class:`UnknownNameError` lists the joints."""
        try:
            return self._joint_by_name[name]
        except KeyError:
            raise UnknownNameError("joint", name, self.joint_names) from None

    @property
    def joint_names(self) -> tuple[str, ...]:
        """Every name that has channels to select: ASF ``root`` and the bones; BVH the joints (no End Sites)."""
        if self.is_bvh:
            return self.bone_names
        return ("root", *self.bone_names)

    @property
    def root_joint(self) -> str:
        """The top of the hierarchy: ``root`` on ASF, the ROOT joint's name on BVH."""
        return self.joints[0].name if self.is_bvh and self.joints else "root"

    @property
    def metres_per_unit(self) -> float:
        """Metres per length unit (ASF: ``0.0254 / units.length``, its lengths being inches times ``length``)."""
        if self.units.metres_per_unit is not None:
            return float(self.units.metres_per_unit)
        return 0.0254 / self.units.length

    @cached_property
    def _by_name(self) -> dict[str, Bone]:
        return {b.name: b for b in self.bones}

    @cached_property
    def parents(self) -> dict[str, str]:
        """Map of bone name to its parent's name (ASF: ``root`` for the root's children; BVH: not the ROOT)."""
        out: dict[str, str] = {}
        for parent, children in self.hierarchy:
            for child in children:
                out[child] = parent
        return out

    @cached_property
    def children(self) -> dict[str, tuple[str, ...]]:
        """Map of bone name (and ASF ``root``) to its children's names (BVH: joints, no End Sites)."""
        out: dict[str, list[str]] = {} if self.is_bvh else {"root": []}
        for name in self.bone_names:
            out[name] = []
        for parent, kids in self.hierarchy:
            out.setdefault(parent, []).extend(kids)
        return {k: tuple(v) for k, v in out.items()}

    @cached_property
    def bone_names(self) -> tuple[str, ...]:
        """ASF: bone names in ASF order, without ``root``. BVH: joint names in file order (ROOT first, no End Sites)."""
        if self.is_bvh:
            return tuple(j.name for j in self.joints if not j.end_site)
        return tuple(b.name for b in self.bones)

    def bone(self, name: str) -> Bone:
        """The bone called ``name``; :class:`UnknownNameError` lists the valid names."""
        try:
            return self._by_name[name]
        except KeyError:
            raise UnknownNameError("bone", name, self.bone_names) from None

    def dof_of(self, name: str) -> tuple[str, ...]:
        """The channels' dof names of bone ``name`` (ASF ``root`` included) or BVH joint ``name``."""
        if self.is_bvh:
            return self.joint(name).dof
        if name == "root":
            return self.root.order
        return self.bone(name).dof

    @cached_property
    def channels(self) -> tuple[str, ...]:
        """All channel names: ASF the root's, then each bone's dof; BVH the file's columns in order."""
        if self.is_bvh:
            return tuple(f"{j.name}.{d}" for j in self.joints for d in j.dof)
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
        """Bone names with every parent before its children (``root`` first; BVH: the ROOT joint, no End Sites)."""
        order = [self.root_joint]
        i = 0
        while i < len(order):
            order.extend(self.children.get(order[i], ()))
            i += 1
        return tuple(order)

    def same_structure(self, other: Skeleton) -> bool:
        """Whether ``other`` has the same bones, dof and hierarchy (lengths and BVH offsets may differ)."""
        return (
            self.kind == other.kind
            and self.channels == other.channels
            and self.hierarchy == other.hierarchy
            and self.units.angle == other.units.angle
        )


def body_root(skeleton: Skeleton) -> str:
    """The joint that carries the body's travel: ``root`` on ASF; on BVH see below.

    From the BVH ROOT down, as long as a joint has exactly one child joint
    and that child has position channels, the child carries the body and
    the joint above it is only a carrier: Bandai's static ``joint_Root``
    above ``Hips`` gives ``Hips``; a ROOT ``Hips`` with its legs and spine
    below (CMU-BVH, Mixamo, LAFAN1) is itself the body root. A skeleton that
    is one unbranched chain has its ROOT as body root. The rule looks at the
    hierarchy only, so every motion on a skeleton has the same body root;
    :func:`mocapdmp.core.kinematics.merge_root_chain` moves the motion of
    the carriers into it where a file moves them (2 of the 18 Bandai files
    move ``joint_Root``).
    """
    if not skeleton.is_bvh:
        return "root"
    name = skeleton.root_joint
    while True:
        kids = skeleton.children.get(name, ())
        if len(kids) != 1 or not skeleton.joint(kids[0]).position_axes:
            break
        name = kids[0]
    return name if skeleton.children.get(name) else skeleton.root_joint


def root_chain(skeleton: Skeleton) -> tuple[str, ...]:
    """The joints from the top of the hierarchy down to :func:`body_root`, both included (ASF: ``root``)."""
    if not skeleton.is_bvh:
        return ("root",)
    chain = [body_root(skeleton)]
    while chain[-1] in skeleton.parents:
        chain.append(skeleton.parents[chain[-1]])
    return tuple(reversed(chain))


def travel_channels(skeleton: Skeleton, joint: str | None = None) -> dict[str, str]:
    """The channels of the body root (or ``joint``) by lower-case dof: ``{"tx": "Hips.tx", ..., "rz": "Hips.rz"}``.

    On ASF the root's: ``{"tx": "root.TX", ...}``. Only the dof the joint has
    are keys.
    """
    name = body_root(skeleton) if joint is None else joint
    return {d.lower(): f"{name}.{d}" for d in skeleton.dof_of(name)}

