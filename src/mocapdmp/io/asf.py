"""Read and write Acclaim skeleton (ASF) files.

The parser keeps the file's text in :attr:`Skeleton.asf_text`, so writing a
skeleton that was read gives back the same bytes. A skeleton built in code
gets its text from :func:`format_asf`.
"""

from __future__ import annotations

import re
from collections.abc import Sequence
from os import PathLike
from pathlib import Path

from ..core.errors import ParseError
from ..core.skeleton import Bone, Root, Skeleton, Units
from ._text import encode_text, read_text

_LIMIT_RE = re.compile(r"\(\s*([^\s()]+)\s+([^\s()]+)\s*\)")
_VALID_DOF = {"rx", "ry", "rz", "tx", "ty", "tz", "l"}
_VALID_ROOT_ORDER = {"TX", "TY", "TZ", "RX", "RY", "RZ"}


def read_asf(path: str | PathLike[str]) -> Skeleton:
    """Read an ASF file.

    Raises
    ------
    ParseError
        With the file and line of the first thing that is not valid ASF.
    """
    text = read_text(path, kind="ASF")
    return parse_asf(text, path=str(path))


def parse_asf(text: str, *, path: str = "<string>") -> Skeleton:
    """Parse ASF text (see :func:`read_asf`)."""
    lines = text.splitlines()
    sections: dict[str, list[tuple[int, str]]] = {}
    heads: dict[str, tuple[int, str]] = {}
    current: str | None = None
    for number, raw in enumerate(lines, start=1):
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        if line.startswith(":"):
            key, _, rest = line[1:].partition(" ")
            key = key.lower()
            current = key
            heads[key] = (number, rest.strip())
            sections.setdefault(key, [])
            continue
        if current is None:
            raise ParseError(f"expected a ':keyword' line, got {line[:40]!r}", path=path, line=number)
        sections[current].append((number, line))

    for required in ("root", "bonedata", "hierarchy"):
        if required not in heads:
            raise ParseError(f"not an ASF file: no ':{required}' section", path=path, line=len(lines) or None)

    units = _parse_units(sections.get("units", []), path)
    root = _parse_root(sections["root"], path)
    bones = _parse_bones(sections["bonedata"], path, units)
    hierarchy = _parse_hierarchy(sections["hierarchy"], path, {b.name for b in bones})
    documentation = "\n".join(line for _, line in sections.get("documentation", []))
    return Skeleton(
        name=heads.get("name", (0, ""))[1],
        units=units,
        root=root,
        bones=tuple(bones),
        hierarchy=hierarchy,
        asf_text=text,
        version=heads.get("version", (0, "1.10"))[1],
        documentation=documentation,
    )


def _floats(tokens: Sequence[str], n: int, what: str, path: str, line: int) -> tuple[float, ...]:
    if len(tokens) < n:
        raise ParseError(f"{what}: expected {n} numbers, got {len(tokens)}", path=path, line=line)
    try:
        return tuple(float(t) for t in tokens[:n])
    except ValueError:
        bad = next(t for t in tokens[:n] if not _is_float(t))
        raise ParseError(f"{what}: expected a number, got {bad!r}", path=path, line=line) from None


def _is_float(token: str) -> bool:
    try:
        float(token)
    except ValueError:
        return False
    return True


def _parse_units(items: list[tuple[int, str]], path: str) -> Units:
    mass, length, angle = 1.0, 1.0, "deg"
    for number, line in items:
        key, *rest = line.split()
        if key == "mass":
            mass = _floats(rest, 1, "mass", path, number)[0]
        elif key == "length":
            length = _floats(rest, 1, "length", path, number)[0]
        elif key == "angle":
            if not rest or rest[0].lower() not in ("deg", "rad"):
                raise ParseError("angle unit: expected 'deg' or 'rad'", path=path, line=number)
            angle = rest[0].lower()
    return Units(mass=mass, length=length, angle=angle)


def _parse_root(items: list[tuple[int, str]], path: str) -> Root:
    order: tuple[str, ...] = ("TX", "TY", "TZ", "RX", "RY", "RZ")
    axis, position, orientation = "XYZ", (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
    for number, line in items:
        key, *rest = line.split()
        key = key.lower()
        if key == "order":
            order = tuple(t.upper() for t in rest)
            bad = [t for t in order if t not in _VALID_ROOT_ORDER]
            if bad or len(set(order)) != len(order):
                raise ParseError(f"root order: expected distinct TX TY TZ RX RY RZ, got {' '.join(rest)!r}", path=path, line=number)
        elif key == "axis":
            axis = _axis_order(rest[0] if rest else "", path, number)
        elif key == "position":
            position = _floats(rest, 3, "root position", path, number)  # type: ignore[assignment]
        elif key == "orientation":
            orientation = _floats(rest, 3, "root orientation", path, number)  # type: ignore[assignment]
    return Root(order=order, axis=axis, position=position, orientation=orientation)


def _axis_order(token: str, path: str, line: int) -> str:
    order = token.upper()
    if sorted(order) != ["X", "Y", "Z"]:
        raise ParseError(f"axis order: expected a permutation of XYZ, got {token!r}", path=path, line=line)
    return order


def _parse_bones(items: list[tuple[int, str]], path: str, units: Units) -> list[Bone]:
    bones: list[Bone] = []
    fields: dict[str, object] | None = None
    start = 0
    expecting_limits = 0
    for number, line in items:
        tokens = line.split()
        key = tokens[0].lower()
        if key == "begin":
            if fields is not None:
                raise ParseError("expected 'end' before the next 'begin'", path=path, line=number)
            fields, start, expecting_limits = {}, number, 0
            continue
        if fields is None:
            raise ParseError(f"expected 'begin', got {line[:40]!r}", path=path, line=number)
        if key == "end":
            bones.append(_make_bone(fields, path, start))
            fields = None
            continue
        if expecting_limits and line.startswith("("):
            fields.setdefault("limits", []).extend(_limits(line, path, number))  # type: ignore[union-attr]
            expecting_limits -= len(_LIMIT_RE.findall(line))
            continue
        rest = tokens[1:]
        if key == "id":
            fields["id"] = int(_floats(rest, 1, "id", path, number)[0])
        elif key == "name":
            if not rest:
                raise ParseError("name: expected a bone name", path=path, line=number)
            fields["name"] = rest[0]
        elif key == "direction":
            fields["direction"] = _floats(rest, 3, "direction", path, number)
        elif key == "length":
            fields["length"] = _floats(rest, 1, "length", path, number)[0]
        elif key == "axis":
            fields["axis"] = _floats(rest, 3, "axis", path, number)
            fields["axis_order"] = _axis_order(rest[3] if len(rest) > 3 else "XYZ", path, number)
        elif key == "dof":
            dof = tuple(t.lower() for t in rest)
            bad = [t for t in dof if t not in _VALID_DOF]
            if bad or len(set(dof)) != len(dof):
                raise ParseError(f"dof: expected distinct names from rx ry rz tx ty tz l, got {' '.join(rest)!r}", path=path, line=number)
            fields["dof"] = dof
        elif key == "limits":
            found = _limits(line, path, number)
            fields["limits"] = list(found)
            expecting_limits = len(fields.get("dof", ())) - len(found)  # type: ignore[arg-type]
        elif key in ("bodymass", "cofmass"):
            continue
        else:
            raise ParseError(f"unknown bone field {tokens[0]!r}", path=path, line=number)
    if fields is not None:
        raise ParseError("bone without 'end'", path=path, line=start)
    names = [b.name for b in bones]
    dupes = sorted({n for n in names if names.count(n) > 1})
    if dupes:
        raise ParseError(f"bone {dupes[0]!r} is defined twice", path=path)
    return bones


def _limits(line: str, path: str, number: int) -> list[tuple[float, float]]:
    pairs = _LIMIT_RE.findall(line)
    if not pairs:
        raise ParseError(f"limits: expected '(min max)', got {line[:40]!r}", path=path, line=number)
    out = []
    for lo, hi in pairs:
        out.append(_floats([lo, hi], 2, "limits", path, number))
    return out  # type: ignore[return-value]


def _make_bone(fields: dict[str, object], path: str, line: int) -> Bone:
    for key in ("name", "direction", "length"):
        if key not in fields:
            raise ParseError(f"bone without '{key}'", path=path, line=line)
    dof = tuple(fields.get("dof", ()))  # type: ignore[arg-type]
    limits = tuple(fields.get("limits", ()))  # type: ignore[arg-type]
    if limits and len(limits) != len(dof):
        raise ParseError(
            f"bone {fields['name']!r}: {len(dof)} dof but {len(limits)} limits", path=path, line=line
        )
    return Bone(
        id=int(fields.get("id", 0)),  # type: ignore[arg-type]
        name=str(fields["name"]),
        direction=tuple(fields["direction"]),  # type: ignore[arg-type]
        length=float(fields["length"]),  # type: ignore[arg-type]
        axis=tuple(fields.get("axis", (0.0, 0.0, 0.0))),  # type: ignore[arg-type]
        axis_order=str(fields.get("axis_order", "XYZ")),
        dof=dof,
        limits=limits,
    )


def _parse_hierarchy(
    items: list[tuple[int, str]], path: str, bone_names: set[str]
) -> tuple[tuple[str, tuple[str, ...]], ...]:
    out: list[tuple[str, tuple[str, ...]]] = []
    seen_child: set[str] = set()
    for number, line in items:
        tokens = line.split()
        if tokens[0].lower() in ("begin", "end"):
            continue
        parent, children = tokens[0], tokens[1:]
        for name in [parent, *children]:
            if name != "root" and name not in bone_names:
                raise ParseError(f"hierarchy names bone {name!r}, which ':bonedata' does not define", path=path, line=number)
        for child in children:
            if child in seen_child:
                raise ParseError(f"bone {child!r} has two parents", path=path, line=number)
            seen_child.add(child)
        out.append((parent, tuple(children)))
    orphans = sorted(bone_names - seen_child)
    if orphans:
        raise ParseError(f"bone {orphans[0]!r} is not in ':hierarchy'", path=path, line=items[-1][0] if items else None)
    return tuple(out)


def _num(x: float) -> str:
    return f"{x:.6g}"


def format_asf(
    *,
    name: str,
    units: Units,
    root: Root,
    bones: Sequence[Bone],
    hierarchy: Sequence[tuple[str, Sequence[str]]],
    documentation: str = "",
    version: str = "1.10",
) -> str:
    """ASF text for a skeleton built in code (the inverse of :func:`parse_asf`)."""
    out = [
        "# ASF written by mocapdmp",
        f":version {version}",
        f":name {name}",
        ":units",
        f"  mass {_num(units.mass)}",
        f"  length {_num(units.length)}",
        f"  angle {units.angle}",
        ":documentation",
    ]
    out += [f"  {line}" for line in (documentation.splitlines() or [""])]
    out += [
        ":root",
        f"  order {' '.join(root.order)}",
        f"  axis {root.axis}",
        f"  position {' '.join(_num(v) for v in root.position)}",
        f"  orientation {' '.join(_num(v) for v in root.orientation)}",
        ":bonedata",
    ]
    for b in bones:
        out += [
            "  begin",
            f"    id {b.id}",
            f"    name {b.name}",
            f"    direction {' '.join(_num(v) for v in b.direction)}",
            f"    length {_num(b.length)}",
            f"    axis {' '.join(_num(v) for v in b.axis)} {b.axis_order}",
        ]
        if b.dof:
            out.append(f"    dof {' '.join(b.dof)}")
            if b.limits:
                lims = [f"({_num(lo)} {_num(hi)})" for lo, hi in b.limits]
                out.append(f"    limits {lims[0]}")
                out += [f"           {lim}" for lim in lims[1:]]
        out.append("  end")
    out += [":hierarchy", "  begin"]
    out += [f"    {parent} {' '.join(children)}" for parent, children in hierarchy if children]
    out += ["  end", ""]
    return "\n".join(out)


def make_skeleton(**parts: object) -> Skeleton:
    """A :class:`Skeleton` built in code, with ASF text from :func:`format_asf`.

    Takes the keyword arguments of :func:`format_asf`.
    """
    text = format_asf(**parts)  # type: ignore[arg-type]
    return parse_asf(text, path=f"<skeleton {parts.get('name', '')}>")


def asf_bytes(skeleton: Skeleton) -> bytes:
    """The bytes to write for ``skeleton``: its original text, unchanged."""
    return encode_text(skeleton.asf_text)


def write_asf(skeleton: Skeleton, path: str | PathLike[str], *, force: bool = False) -> Path:
    """Write the skeleton's ASF text atomically; refuse to overwrite without ``force``."""
    from .atomic import atomic_write_bytes

    return atomic_write_bytes(Path(path), asf_bytes(skeleton), force=force)
