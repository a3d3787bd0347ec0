"""Naming schemes of skeletons: which joints make a leg, an arm, the torso, the head, the feet.

The named groups (``right-leg``, ``upper-body``, ...; the keys of
:data:`mocapdmp.core.channels.GROUPS`) resolve on the skeletons of
several studios. In every scheme a limb group lists the joints whose
rotations move that limb: on CMU's ASF the bones ``rfemur``, ``rtibia``,
``rfoot``, ``rtoes``; on a Mixamo BVH the joints ``RightUpLeg``,
``RightLeg``, ``RightFoot``, ``RightToeBase``.

Schemes (:data:`SCHEMES`):

``cmu-asf``
    CMU's ASF bone names (``lfemur``, ``rhumerus``, ``thorax``, ...), on an
    ASF skeleton or a BVH converted from one. The groups are the fixed
    bone lists of :data:`~mocapdmp.core.channels.GROUPS`; members a
    skeleton lacks are left out (ASF skeletons always use this scheme).
``mixamo``
    Mixamo, CMU's BVH conversions and LAFAN1: ``Hips``, ``Spine``,
    ``Spine1``, ``Neck``, ``Head``, ``RightShoulder``, ``RightArm``,
    ``RightForeArm``, ``RightHand``, ``RightUpLeg``, ``RightLeg``,
    ``RightFoot``, ``RightToeBase`` (LAFAN1: ``RightToe``); CMU's BVH has
    ``LowerBack`` below ``Spine``.
``bandai``
    Bandai-Namco: ``Hips``, ``Spine``, ``Chest``, ``Neck``, ``Head``,
    ``Shoulder_R``, ``UpperArm_R``, ``LowerArm_R``, ``Hand_R``,
    ``UpperLeg_R``, ``LowerLeg_R``, ``Foot_R``, ``Toes_R``.

Names are matched without case and without a namespace prefix
(``mixamorig:Hips``, ``mixamorig1:Hips``: everything up to the last ``:``)
or a prefix every joint shares that ends in ``_`` (``Character1_Hips``).

On BVH schemes a group is a set of sub-trees: ``right-leg`` is the upper
leg joint and every joint below it, ``right-foreleg`` the lower leg and
below, ``right-arm`` the upper arm and below (hand and fingers included),
``right-forearm`` the forearm and below, ``head`` the neck and below,
``upper-body`` the lowest spine joint and everything above it (shoulders
included), ``torso`` the spine joints below the neck and the shoulders.
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass, field
from os.path import commonprefix

from .errors import UnknownNameError
from .skeleton import Skeleton

_ASF_ARM = ("humerus", "radius", "wrist", "hand", "thumb")
_ASF_FOREARM = ("radius", "wrist", "hand", "thumb")
_ASF_LEG = ("femur", "tibia", "foot", "toes")
_ASF_FORELEG = ("tibia", "foot", "toes")
_ASF_TORSO = ("lowerback", "upperback", "thorax")
_ASF_HEAD = ("lowerneck", "upperneck", "head")

CMU_ASF_GROUPS: dict[str, tuple[str, ...]] = {
    "right-leg": tuple("r" + b for b in _ASF_LEG),
    "left-leg": tuple("l" + b for b in _ASF_LEG),
    "right-foreleg": tuple("r" + b for b in _ASF_FORELEG),
    "left-foreleg": tuple("l" + b for b in _ASF_FORELEG),
    "right-arm": tuple("r" + b for b in _ASF_ARM),
    "left-arm": tuple("l" + b for b in _ASF_ARM),
    "right-forearm": tuple("r" + b for b in _ASF_FOREARM),
    "left-forearm": tuple("l" + b for b in _ASF_FOREARM),
    "torso": _ASF_TORSO,
    "head": _ASF_HEAD,
    "upper-body": _ASF_TORSO + _ASF_HEAD + tuple("r" + b for b in _ASF_ARM) + tuple("l" + b for b in _ASF_ARM),
}
"""The groups as CMU ASF bone names (the CMU-35 protocol's definitions)."""

GROUP_NAMES: tuple[str, ...] = tuple(CMU_ASF_GROUPS)

_CMU_FEET = {"left": ("lfoot", "ltoes"), "right": ("rfoot", "rtoes")}

SIDES = ("left", "right")


@dataclass(frozen=True)
class Scheme:
    """A BVH naming scheme: the names of the joints that anchor each group.

    Each part maps to candidate names (the first one the skeleton has
    counts); ``{side}`` in a candidate is filled from ``sides``.
    """

    name: str
    description: str
    sides: dict[str, str]
    parts: dict[str, tuple[str, ...]] = field(repr=False)

    def candidates(self, part: str, side: str | None = None) -> tuple[str, ...]:
        fill = self.sides[side] if side else ""
        return tuple(c.format(side=fill) for c in self.parts[part])


_SIDED = ("shoulder", "upper_arm", "forearm", "upper_leg", "lower_leg", "foot", "toe")

SCHEMES: dict[str, Scheme] = {
    "mixamo": Scheme(
        name="mixamo",
        description="Mixamo, CMU BVH, LAFAN1 (Hips, RightUpLeg, RightLeg, RightFoot, RightToeBase, ...)",
        sides={"left": "Left", "right": "Right"},
        parts={
            "spine": ("LowerBack", "Spine"),
            "neck": ("Neck",),
            "shoulder": ("{side}Shoulder",),
            "upper_arm": ("{side}Arm",),
            "forearm": ("{side}ForeArm",),
            "upper_leg": ("{side}UpLeg",),
            "lower_leg": ("{side}Leg",),
            "foot": ("{side}Foot",),
            "toe": ("{side}ToeBase", "{side}Toe"),
        },
    ),
    "bandai": Scheme(
        name="bandai",
        description="Bandai-Namco (Hips, UpperLeg_R, LowerLeg_R, Foot_R, Toes_R, ...)",
        sides={"left": "L", "right": "R"},
        parts={
            "spine": ("Spine",),
            "neck": ("Neck",),
            "shoulder": ("Shoulder_{side}",),
            "upper_arm": ("UpperArm_{side}",),
            "forearm": ("LowerArm_{side}",),
            "upper_leg": ("UpperLeg_{side}",),
            "lower_leg": ("LowerLeg_{side}",),
            "foot": ("Foot_{side}",),
            "toe": ("Toes_{side}",),
        },
    ),
}
"""The BVH naming schemes by name (``cmu-asf`` is the fixed table :data:`CMU_ASF_GROUPS`)."""

SCHEME_NAMES: tuple[str, ...] = ("cmu-asf", *SCHEMES)


class UnknownSchemeError(UnknownNameError):
    """A group was asked of a skeleton whose joint names follow no known scheme."""

    def __init__(self, group: str, skeleton: Skeleton) -> None:
        joints = skeleton.joint_names
        super().__init__("group", group, joints)
        shown = ", ".join(joints[:80]) + (f", ... ({len(joints)} in all)" if len(joints) > 80 else "")
        self.message = (
            f"skeleton {skeleton.name!r} follows no known naming scheme ({', '.join(SCHEME_NAMES)}), so group "
            f"{group!r} cannot be resolved; name its joints instead: {shown}"
        )
        self.args = (self._format(),)

    def __str__(self) -> str:
        return self._format()


@dataclass(frozen=True)
class GroupResolution:
    """How the named groups resolved on one skeleton (what ``mocapdmp info`` shows).

    Attributes
    ----------
    scheme : str or None
        ``cmu-asf``, ``mixamo``, ``bandai``, or None if none fits.
    prefix : str
        The name prefix that was ignored (``mixamorig:``), or ``""``.
    groups : dict of str to tuple of str
        Each group's joints (the skeleton's names, in skeleton order); empty
        where the skeleton lacks them, and every group empty for no scheme.
    feet : dict of str to tuple of str
        ``left`` and ``right``: the foot and toe points, as named in
        :class:`~mocapdmp.core.kinematics.Pose` (see :func:`feet`).
    """

    scheme: str | None
    prefix: str
    groups: dict[str, tuple[str, ...]]
    feet: dict[str, tuple[str, ...]]

    @property
    def unresolved(self) -> tuple[str, ...]:
        """The groups with no joint on this skeleton."""
        return tuple(g for g, joints in self.groups.items() if not joints)


def plain_names(skeleton: Skeleton) -> tuple[dict[str, str], str]:
    """Map of lower-case name without prefix -> the skeleton's joint name, and the prefix taken off."""
    names = skeleton.joint_names
    stripped = [n.rsplit(":", 1)[-1] for n in names]
    prefix = ""
    if any(":" in n for n in names):
        prefixes = {n.rsplit(":", 1)[0] + ":" for n in names if ":" in n}
        prefix = prefixes.pop() if len(prefixes) == 1 else ""
    common = commonprefix(stripped) if len(stripped) > 1 else ""
    cut = common.rfind("_") + 1 if "_" in common else 0
    if cut:
        stripped = [n[cut:] for n in stripped]
        prefix += common[:cut]
    out: dict[str, str] = {}
    for plain, name in zip(stripped, names):
        out.setdefault(plain.lower(), name)
    return out, prefix


def naming_scheme(skeleton: Skeleton) -> str | None:
    """The scheme that fits ``skeleton``'s joint names best, or None (see the module docstring)."""
    return _detect(skeleton)[0]


def _detect(skeleton: Skeleton) -> tuple[str | None, str, dict[str, str]]:
    if not skeleton.is_bvh:
        return "cmu-asf", "", {n: n for n in skeleton.joint_names}
    plain, prefix = plain_names(skeleton)
    scores: dict[str, float] = {}
    asf_names = {b for group in CMU_ASF_GROUPS.values() for b in group}
    scores["cmu-asf"] = sum(n in plain for n in asf_names) / len(asf_names)
    for scheme in SCHEMES.values():
        wanted = [scheme.candidates(p, s) for p in _SIDED for s in SIDES] + [scheme.candidates("spine")]
        scores[scheme.name] = sum(any(c.lower() in plain for c in cands) for cands in wanted) / len(wanted)
    best = max(scores, key=lambda k: scores[k])
    return (best if scores[best] >= 0.5 else None), prefix, plain


def _subtree(skeleton: Skeleton, top: str, *, end_sites: bool = False) -> list[str]:
    """``top`` and every joint below it, in file order."""
    inside = {top}
    out = []
    for j in skeleton.joints:
        if j.name == top or j.parent in inside:
            inside.add(j.name)
            if end_sites or not j.end_site:
                out.append(j.name)
    return out


def _find(scheme: Scheme, plain: dict[str, str], part: str, side: str | None = None) -> str | None:
    for c in scheme.candidates(part, side):
        if c.lower() in plain:
            return plain[c.lower()]
    return None


def resolve_groups(skeleton: Skeleton) -> GroupResolution:
    """Every named group's joints on ``skeleton``, the scheme used and the feet."""
    scheme_name, prefix, plain = _detect(skeleton)
    groups: dict[str, tuple[str, ...]] = {g: () for g in GROUP_NAMES}
    feet_out: dict[str, tuple[str, ...]] = {s: () for s in SIDES}
    order = {n: i for i, n in enumerate(skeleton.joint_names)}
    if scheme_name == "cmu-asf":
        for g, bones in CMU_ASF_GROUPS.items():
            groups[g] = tuple(sorted((plain[b] for b in bones if b in plain), key=order.__getitem__))
        for side, pts in _CMU_FEET.items():
            found = [plain[p] for p in pts if p in plain]
            if skeleton.is_bvh and found:  # BVH joints sit at the bones' starts: add the toe tips
                found = _subtree(skeleton, found[0], end_sites=True)
            feet_out[side] = tuple(found)
    elif scheme_name is not None:
        scheme = SCHEMES[scheme_name]

        def below(*tops: str | None) -> set[str]:
            return {n for t in tops if t is not None for n in _subtree(skeleton, t)}

        spine, neck = _find(scheme, plain, "spine"), _find(scheme, plain, "neck")
        for side in SIDES:
            parts = {p: _find(scheme, plain, p, side) for p in _SIDED}
            groups[f"{side}-leg"] = _in_order(below(parts["upper_leg"]), order)
            groups[f"{side}-foreleg"] = _in_order(below(parts["lower_leg"]), order)
            groups[f"{side}-arm"] = _in_order(below(parts["upper_arm"]), order)
            groups[f"{side}-forearm"] = _in_order(below(parts["forearm"]), order)
            if parts["foot"] is not None:
                feet_out[side] = tuple(_subtree(skeleton, parts["foot"], end_sites=True))
        shoulders = [
            _find(scheme, plain, "shoulder", s) or _find(scheme, plain, "upper_arm", s) for s in SIDES
        ]
        groups["head"] = _in_order(below(neck), order)
        groups["upper-body"] = _in_order(below(spine), order)
        groups["torso"] = _in_order(below(spine) - below(neck, *shoulders), order)
    return GroupResolution(scheme=scheme_name, prefix=prefix, groups=groups, feet=feet_out)


def _in_order(names: set[str], order: dict[str, int]) -> tuple[str, ...]:
    return tuple(sorted(names, key=order.__getitem__))


def group_joints(group: str, skeleton: Skeleton) -> tuple[str, ...]:
    """The joints (ASF bones) of named group ``group`` on ``skeleton``, in skeleton order.

    Raises
    ------
    UnknownNameError
        For a name that is not a group (lists the groups).
    UnknownSchemeError
        If the skeleton follows no known scheme (lists its joints).
    """
    if group not in GROUP_NAMES:
        raise UnknownNameError("group", group, GROUP_NAMES)
    resolution = resolve_groups(skeleton)
    if resolution.scheme is None:
        raise UnknownSchemeError(group, skeleton)
    return resolution.groups[group]


def feet(skeleton: Skeleton) -> dict[str, tuple[str, ...]]:
    """The foot and toe points per side, as named in the skeleton's :class:`~mocapdmp.core.kinematics.Pose`.

    CMU ASF: ``{"left": ("lfoot", "ltoes"), "right": ("rfoot", "rtoes")}``
    (the ends of those bones: the ball of the foot and the toe tip). BVH:
    the foot joint (the ankle), every joint below it and their End Sites
    (Bandai: ``Foot_R``, ``Toes_R``, ``Toes_R/end``). For ground contacts.

    Raises
    ------
    UnknownSchemeError
        If the skeleton follows no known scheme.
    """
    resolution = resolve_groups(skeleton)
    if resolution.scheme is None:
        raise UnknownSchemeError("feet", skeleton)
    return resolution.feet


def match_joint(name: str, skeleton: Skeleton) -> str | None:
    """The joint ``name`` means: itself, or on BVH the joint it names without prefix and case.

    ``RightUpLeg`` finds ``mixamorig:RightUpLeg``; None if there is none.
    """
    if name in skeleton.joint_names:
        return name
    if not skeleton.is_bvh:
        return None
    plain, _ = plain_names(skeleton)
    return plain.get(name.rsplit(":", 1)[-1].lower())


def describe_groups(resolution: GroupResolution) -> Sequence[str]:
    """One line per group (``right-leg: UpperLeg_R LowerLeg_R Foot_R Toes_R``), for text output."""
    head = f"naming scheme: {resolution.scheme or 'none known'}" + (
        f" (prefix {resolution.prefix!r} ignored)" if resolution.prefix else ""
    )
    lines = [head]
    for g, joints in resolution.groups.items():
        lines.append(f"{g}: {' '.join(joints) if joints else '-'}")
    for side, pts in resolution.feet.items():
        lines.append(f"{side} foot: {' '.join(pts) if pts else '-'}")
    return lines
