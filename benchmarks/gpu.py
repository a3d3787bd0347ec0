"""GPU training speed: the figures of ``benchmarks/train_speed.py`` with the networks on CUDA.

Prints the GPU's name with the figures and writes the ``train_speed_cuda``
section of docs/benchmarks.md; on a machine without CUDA it says so and
writes nothing.

    python benchmarks/gpu.py [--repeats 3] [--no-write]
"""

from __future__ import annotations

import sys

from train_speed import main

if __name__ == "__main__":
    sys.argv = [sys.argv[0], "--device", "cuda", *sys.argv[1:]]
    main()
