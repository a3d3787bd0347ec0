"""mocapdmp: compact generative models of human movement from motion capture.

The package root stays light (importing it does not import torch); the
public names below are loaded on first use.
"""

from __future__ import annotations

import importlib
from typing import Any

__version__ = "0.1.0"

_LAZY = {
    # domain types
    "Motion": "mocapdmp.core",
    "Skeleton": "mocapdmp.core",
    "MocapDmpError": "mocapdmp.core",
    "resolve_channels": "mocapdmp.core",
    "joint_channels": "mocapdmp.core",
    # files
    "read_asf": "mocapdmp.io",
    "read_amc": "mocapdmp.io",
    "write_amc": "mocapdmp.io",
    "read_dataset": "mocapdmp.io",
    "write_dataset": "mocapdmp.io",
    "Dataset": "mocapdmp.core",
}


def __getattr__(name: str) -> Any:
    module = _LAZY.get(name)
    if module is None:
        raise AttributeError(f"module 'mocapdmp' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)


__all__ = ["__version__", *_LAZY]
