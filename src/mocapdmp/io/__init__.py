"""File formats: ASF, AMC and BVH text, and mocapdmp's HDF5 files.

Pure functions over numpy; no torch, typer, rich or matplotlib, so reading a
file starts fast.
"""

from .amc import CMU_BONE_ORDER, format_amc, parse_amc, read_amc, write_amc
from .asf import format_asf, make_skeleton, parse_asf, read_asf, write_asf
from .atomic import atomic_path, atomic_write_bytes, atomic_write_text, check_writable
from .bvh import (
    format_bvh,
    format_bvh_hierarchy,
    make_bvh_skeleton,
    parse_bvh,
    parse_bvh_hierarchy,
    read_bvh,
    read_bvh_raw,
    write_bvh,
)

__all__ = [
    "CMU_BONE_ORDER",
    "atomic_path",
    "atomic_write_bytes",
    "atomic_write_text",
    "check_writable",
    "format_amc",
    "format_asf",
    "format_bvh",
    "format_bvh_hierarchy",
    "make_bvh_skeleton",
    "parse_bvh",
    "parse_bvh_hierarchy",
    "read_bvh",
    "read_bvh_raw",
    "write_bvh",
    "make_skeleton",
    "parse_amc",
    "parse_asf",
    "read_amc",
    "read_asf",
    "write_amc",
    "write_asf",
]

from .checkpoint import CHECKPOINT_FORMAT, CHECKPOINT_SCHEMA, read_checkpoint, write_checkpoint
from .hdf5 import DATASET_FORMAT, DATASET_SCHEMA, add_motions, read_dataset, read_file_info, write_dataset

__all__ += ["CHECKPOINT_FORMAT", "CHECKPOINT_SCHEMA", "read_checkpoint", "write_checkpoint", "DATASET_FORMAT", "DATASET_SCHEMA", "add_motions", "read_dataset", "read_file_info", "write_dataset"]
