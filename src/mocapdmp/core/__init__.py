"""Domain types and their operations: skeletons, motions, channel selection, errors.

This package imports numpy and scipy only, so reading a file starts fast.
"""

from .channels import GROUPS, NEAR_CONSTANT_STD, STD_FLOOR, joint_channels, resolve_channels
from .errors import (
    ConfigError,
    DataError,
    DownloadError,
    FileFormatError,
    Interrupted,
    MocapDmpError,
    OutputExistsError,
    ParseError,
    SchemaVersionError,
    SkeletonMismatchError,
    UnknownNameError,
)
from .checkpoint import Checkpoint, MovementState
from .dataset import Dataset, check_label, check_motion_name
from .motion import Motion, resample_values, same_rate, unwrap_angles
from .progress import Progress, TrainStep, no_progress
from .skeleton import Bone, Root, Skeleton, Units, is_rotation

__all__ = [
    "GROUPS",
    "NEAR_CONSTANT_STD",
    "STD_FLOOR",
    "Bone",
    "Checkpoint",
    "MovementState",
    "ConfigError",
    "DataError",
    "Dataset",
    "check_label",
    "check_motion_name",
    "DownloadError",
    "FileFormatError",
    "Interrupted",
    "MocapDmpError",
    "Motion",
    "OutputExistsError",
    "ParseError",
    "Progress",
    "Root",
    "TrainStep",
    "no_progress",
    "SchemaVersionError",
    "Skeleton",
    "SkeletonMismatchError",
    "UnknownNameError",
    "Units",
    "is_rotation",
    "joint_channels",
    "resample_values",
    "resolve_channels",
    "same_rate",
    "unwrap_angles",
]
