"""Dataset services: import AMC and BVH files, describe a file, export a motion as AMC."""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from os import PathLike
from pathlib import Path

from ..core.dataset import Dataset, check_label
from ..core.errors import ConfigError, DataError, MocapDmpError, SkeletonMismatchError, UnknownNameError
from ..core.kinematics import merge_root_chain
from ..core.motion import Motion
from ..core.naming import describe_groups, resolve_groups
from ..core.skeleton import Skeleton, body_root
from .notes import input_notes
from ..io.sweep import is_sweep_file  # noqa: F401 - info tells a sweep file from a dataset or checkpoint
from ..io import CHECKPOINT_FORMAT, add_motions, read_amc, read_asf, read_bvh, read_checkpoint, read_dataset, read_file_info, write_amc
from ..io.amc import format_amc
from ..io.asf import asf_bytes
from ..io.atomic import atomic_path, check_writable


@dataclass(frozen=True)
class ImportResult:
    """What :func:`import_amc` added."""

    path: Path
    names: tuple[str, ...]
    frames: tuple[int, ...]
    fps: float | tuple[float, ...]
    """The frame rate (AMC), or each motion's (BVH)."""
    notes: tuple[str, ...] = ()
    """What looks wrong with the input (:mod:`.notes`): an implausible frame rate, no label."""


def import_amc(
    files: Sequence[str | PathLike[str]],
    *,
    asf: str | PathLike[str],
    fps: float,
    out: str | PathLike[str],
    label: str | None = None,
    names: Sequence[str] | None = None,
    force: bool = False,
) -> ImportResult:
    """Read AMC files on an ASF skeleton and add them to a dataset file.

    Parameters
    ----------
    files
        AMC files.
    asf
        Their skeleton.
    fps
        Their frame rate (AMC files do not record it).
    out
        The dataset file; created if missing, added to otherwise.
    label
        The movement they show (``walk``), stored with each motion.
    names
        Motion names, one per file; default each file's stem.
    force
        Replace motions of the same name already in ``out``.
    """
    if not files:
        raise ConfigError("no AMC files given")
    check_label(label)
    if names is not None and len(names) != len(files):
        raise ConfigError(f"{len(names)} names for {len(files)} files: give one --name per file")
    skeleton = read_asf(asf)
    motions = []
    for i, path in enumerate(files):
        name = names[i] if names is not None else None
        motions.append(read_amc(path, skeleton, fps=fps, name=name, label=label))
    add_motions(out, motions, force=force)
    return ImportResult(
        path=Path(out),
        names=tuple(m.name for m in motions),
        frames=tuple(m.n_frames for m in motions),
        fps=float(fps),
        notes=tuple(input_notes(motions, unlabelled=label is None)),
    )


def read_bvh_motion(
    path: str | PathLike[str],
    *,
    fps: float | None = None,
    name: str | None = None,
    label: str | None = None,
    length_unit: str | float = "cm",
    up_axis: str = "Y",
    merge: bool = True,
) -> Motion:
    """A BVH file as mocapdmp takes it in: :func:`mocapdmp.io.read_bvh`, then the root chain merged.

    The travel of joints above the body root (Bandai-Namco's ``joint_Root``)
    is moved into the body root (:func:`mocapdmp.core.kinematics.merge_root_chain`),
    so that every motion on a skeleton travels through the same channels:
    every joint from the body root down keeps its position, and the joints
    above it (carriers without bones of their own) stay at rest. ``merge``
    False keeps the file's root chain as it is.
    """
    motion = read_bvh(path, fps=fps, name=name, label=label, length_unit=length_unit, up_axis=up_axis)
    return merge_root_chain(motion) if merge else motion


def import_bvh(
    files: Sequence[str | PathLike[str]],
    *,
    out: str | PathLike[str],
    label: str | None = None,
    names: Sequence[str] | None = None,
    fps: float | None = None,
    length_unit: str | float = "cm",
    up_axis: str = "Y",
    merge: bool = True,
    force: bool = False,
) -> ImportResult:
    """Read BVH files and add them to a dataset file (see :func:`read_bvh_motion`).

    Parameters
    ----------
    files
        BVH files, all on one skeleton (same joints and channels; OFFSETs
        may differ: each motion keeps its own header).
    out
        The dataset file; created if missing, added to otherwise.
    label, names, force
        As for :func:`import_amc`.
    fps
        Overrides every file's ``Frame Time``.
    length_unit, up_axis
        What BVH files do not record: the unit of their lengths (``cm``,
        ``mm``, ``m``, ``in``, ``ft`` or metres per unit) and the up axis.
    merge
        Move the travel of joints above the body root into it (default);
        False keeps each file's root chain, so that even those carriers are
        written back as they were.
    """
    if not files:
        raise ConfigError("no BVH files given")
    check_label(label)
    if names is not None and len(names) != len(files):
        raise ConfigError(f"{len(names)} names for {len(files)} files: give one --name per file")
    motions = []
    for i, path in enumerate(files):
        name = names[i] if names is not None else None
        m = read_bvh_motion(path, fps=fps, name=name, label=label, length_unit=length_unit, up_axis=up_axis, merge=merge)
        if motions and not m.skeleton.same_structure(motions[0].skeleton):
            raise SkeletonMismatchError(
                f"has other joints or channels than {motions[0].source}: import it into another file", path=path
            )
        motions.append(m)
    add_motions(out, motions, force=force)
    return ImportResult(
        path=Path(out),
        names=tuple(m.name for m in motions),
        frames=tuple(m.n_frames for m in motions),
        fps=tuple(m.fps for m in motions),
        notes=tuple(input_notes(motions, unlabelled=label is None)),
    )


def skeleton_info(skeleton: Skeleton) -> dict[str, object]:
    """A JSON-ready description of a skeleton: kind, units, body root, naming scheme and groups."""
    resolution = resolve_groups(skeleton)
    return {
        "name": skeleton.name,
        "kind": skeleton.kind,
        "bones": len(skeleton.bones),
        "joints": len(skeleton.joint_names),
        "channels": len(skeleton.channels),
        "angle_unit": skeleton.units.angle,
        "length_unit": skeleton.units.length,
        "length_name": skeleton.units.length_name,
        "metres_per_unit": skeleton.metres_per_unit,
        "up_axis": skeleton.up_axis,
        "body_root": body_root(skeleton),
        "naming": {
            "scheme": resolution.scheme,
            "prefix": resolution.prefix,
            "groups": {g: list(j) for g, j in resolution.groups.items()},
            "feet": {s: list(j) for s, j in resolution.feet.items()},
            "text": list(describe_groups(resolution)),
        },
    }


def dataset_info(path: str | PathLike[str]) -> dict[str, object]:
    """A JSON-ready description of a mocapdmp HDF5 file and its motions."""
    header = read_file_info(path)
    dataset = read_dataset(path)
    model_info = None
    if header["format"] == CHECKPOINT_FORMAT:
        ckpt = read_checkpoint(path)
        model_info = {
            "kind": ckpt.kind,
            "channels": list(ckpt.channels),
            "movements": [
                {"label": m.label, "frames": int(m.attrs.get("n_frames", 0)), "dmp": m.attrs.get("dmp"),
                 "fps": 1.0 / float(m.attrs["dt"]) if m.attrs.get("dt") else None}
                for m in ckpt.movements
            ],  # fmt: skip
            "steps": int(len(ckpt.history.get("total", ()))),
            "config": ckpt.config,
            "rotation_coding": None if ckpt.coding is None else {
                "joints": list(ckpt.coding.joints), "coded": list(ckpt.coding.coded), "unit": "deg",
            },
        }
    return {
        "path": str(path),
        **header,
        "model": model_info,
        "skeleton": skeleton_info(dataset.skeleton),
        "motions": [
            {
                "name": m.name,
                "frames": m.n_frames,
                "fps": m.fps,
                "seconds": round(m.duration, 6),
                "label": m.label,
                "channels": m.n_channels,
                "complete": m.is_complete,
                "source": m.source,
            }
            for m in dataset.motions
        ],
        "labels": list(dataset.labels),
        "channels": list(dataset.skeleton.channels),
    }


@dataclass(frozen=True)
class ExportResult:
    """What :func:`export_amc` wrote."""

    amc: Path
    asf: Path | None
    frames: int
    fps: float


def export_amc(
    path: str | PathLike[str],
    *,
    motion: str | None,
    out: str | PathLike[str],
    asf_out: str | PathLike[str] | None = None,
    force: bool = False,
) -> ExportResult:
    """Write one motion of a mocapdmp HDF5 file as a viewer-ready AMC file.

    Parameters
    ----------
    path
        Any mocapdmp HDF5 file that holds motions.
    motion
        The motion's name; may be left out when the file holds one.
    out
        The AMC file to write.
    asf_out
        Also write the skeleton's ASF (byte for byte the imported one) here.
    force
        Overwrite existing output files.
    """
    dataset = read_dataset(path)
    m = pick_motion(dataset, motion, path)
    if m.skeleton.is_bvh:
        raise ConfigError(
            f"motion {m.name!r} is on a BVH skeleton, which AMC cannot hold (AMC needs an ASF skeleton); "
            "write it with export-bvh"
        )
    amc_path = Path(out)
    asf_path = None if asf_out is None else Path(asf_out)
    # check every output before writing any, so an error leaves nothing half done
    check_writable(amc_path, force=force)
    if asf_path is not None:
        check_writable(asf_path, force=force)
        if asf_path.resolve() == amc_path.resolve():
            raise ConfigError("--asf-out and --out name the same file")
    text = format_amc(m).encode("ascii")
    with atomic_path(amc_path, force=force) as tmp_amc:
        tmp_amc.write_bytes(text)
        if asf_path is not None:
            with atomic_path(asf_path, force=force) as tmp_asf:
                tmp_asf.write_bytes(asf_bytes(dataset.skeleton))
    return ExportResult(amc=amc_path, asf=asf_path, frames=m.n_frames, fps=m.fps)


def pick_motion(dataset: Dataset, name: str | None, path: str | PathLike[str]) -> Motion:
    """The named motion, or the only one; a clear error otherwise."""
    if not dataset.motions:
        raise DataError(no_motions_message(path), path=path)
    if name is not None:
        try:
            return dataset.motion(name)
        except UnknownNameError as exc:
            raise UnknownNameError("motion", name, exc.valid, path=path) from None
    if len(dataset) == 1:
        return dataset.motions[0]
    raise ConfigError(f"{path} holds {len(dataset)} motions; choose one with --motion ({', '.join(dataset.names)})")


def dataset_motion(path: str | PathLike[str], name: str | None) -> Motion:
    """The motion ``name`` of a dataset file (or its only motion)."""
    return pick_motion(read_dataset(path), name, path)


def no_motions_message(path: str | PathLike[str]) -> str:
    """Why a file offers no motion: empty, or a checkpoint (a model, not motions)."""
    try:
        is_model = read_file_info(path)["format"] == CHECKPOINT_FORMAT
    except MocapDmpError:
        is_model = False
    if is_model:
        return "is a model checkpoint and holds no motions; give a dataset file, or make motions with generate"
    return "holds no motions"


__all__ = [
    "ExportResult", "ImportResult", "dataset_info", "export_amc", "import_amc", "import_bvh", "no_motions_message",
    "pick_motion", "read_bvh_motion", "skeleton_info", "write_amc",
]  # fmt: skip
