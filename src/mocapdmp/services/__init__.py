"""Library services: what each CLI command does, callable from Python.

Domain objects in and out; services never print and never exit. Long
operations report progress through a callback.

Names load on first use, so a command that only reads and writes files
(``import-amc``, ``import-bvh``, ``export-amc``, ``export-bvh``, ``info``) never
imports torch, matplotlib or scipy.signal (tests/test_layers.py checks it).
"""

from __future__ import annotations

import importlib
from typing import TYPE_CHECKING, Any

if TYPE_CHECKING:  # for type checkers and editors; at run time names load lazily
    from .dataset import ExportResult, ImportResult, dataset_info, export_amc, import_amc, import_bvh
    from .export import BVHResult, export_bvh
    from .inputs import load_motion, load_motions
    from .models import (
        Evaluation,
        GenerateResult,
        MotionScore,
        TrainResult,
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

_FILE_SERVICES = {
    "ExportResult": ".dataset",
    "ImportResult": ".dataset",
    "dataset_info": ".dataset",
    "export_amc": ".dataset",
    "import_amc": ".dataset",
    "import_bvh": ".dataset",
    "BVHResult": ".export",
    "export_bvh": ".export",
    "load_motion": ".inputs",
    "load_motions": ".inputs",
    "write_motion_output": ".outputs",
}
_MODEL_SERVICES = (
    "Evaluation",
    "GenerateResult",
    "MotionScore",
    "TrainResult",
    "evaluate",
    "generate_to_file",
    "interpolate_to_file",
    "load_model",
    "resume_config",
    "save_model",
    "train",
    "train_to_file",
)


def __getattr__(name: str) -> Any:
    # anything that is not a file service is a model service (torch): loaded only when asked for
    if name.startswith("__"):
        raise AttributeError(name)
    module = _FILE_SERVICES.get(name, ".models")
    value = getattr(importlib.import_module(module, __name__), name, None)
    if value is None:
        raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
    globals()[name] = value
    return value


def __dir__() -> list[str]:
    return sorted(__all__)


__all__ = sorted([*_FILE_SERVICES, *_MODEL_SERVICES])
