"""A toy reconstruction method, written the way a newcomer adds one: this file plus one registration line.

``hold``: every missing entry takes the last observed value of its channel
before it (or, with ``backward=true``, the next one after it); a channel
missing in every frame takes the model's training mean.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from mocapdmp.models.reconstruction.method import Filled, Method


@dataclass(frozen=True)
class HoldOptions:
    backward: bool = False


class Hold(Method):
    name = "hold"
    summary = "the last observed value of each channel"
    Options = HoldOptions

    def fill(self, values: np.ndarray, observed: np.ndarray, dt: float, label: str | None = None) -> Filled:
        out = values.copy()
        order = range(values.shape[0] - 1, -1, -1) if self.options.backward else range(values.shape[0])
        mean = self.model.require_training_frames().mean(axis=0)
        for j in range(values.shape[1]):
            last = np.nan
            for t in order:
                if observed[t, j]:
                    last = values[t, j]
                else:
                    out[t, j] = last
            out[np.isnan(out[:, j]), j] = mean[j]
        return Filled(out)
