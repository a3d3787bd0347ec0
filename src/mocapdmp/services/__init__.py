"""Library services: what each CLI command does, callable from Python.

Domain objects in and out; services never print and never exit. Long
operations report progress through a callback.
"""

from .dataset import ExportResult, ImportResult, dataset_info, export_amc, import_amc
from .inputs import load_motion, load_motions
from .models import (
    Evaluation,
    GenerateResult,
    MotionScore,
    TrainResult,
    export_bvh,
    evaluate,
    generate_to_file,
    interpolate_to_file,
    load_model,
    resume_config,
    save_model,
    train,
    train_to_file,
)
from .outputs import write_motion_output

__all__ = [
    "Evaluation",
    "ExportResult",
    "GenerateResult",
    "ImportResult",
    "MotionScore",
    "TrainResult",
    "dataset_info",
    "evaluate",
    "export_amc",
    "export_bvh",
    "generate_to_file",
    "interpolate_to_file",
    "import_amc",
    "load_model",
    "load_motion",
    "load_motions",
    "resume_config",
    "save_model",
    "train",
    "train_to_file",
    "write_motion_output",
]
