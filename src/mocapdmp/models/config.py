"""Training configuration: one frozen value, stored as JSON in every checkpoint."""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass, field
from typing import Any

from ..core.errors import ConfigError


@dataclass(frozen=True)
class TrainConfig:
    """How to train a model. Each model kind reads the fields it uses.

    Data
    ----
    channels : names of bones, channels or groups to model; empty = the joint channels
    constant_threshold : std (angle unit) below which a channel counts as constant
    resample : frames per demonstration; default the median length of each label's

    DMP
    ---
    n_bases, fit (rollout|ridge|lwr), width (spacing|research), rhythmic, period,
    alpha, scaled, regularization
    """

    model: str = "dmp"
    channels: tuple[str, ...] = ()
    constant_threshold: float = 1e-3
    resample: int | None = None
    n_bases: int = 40
    fit: str = "rollout"
    width: str = "spacing"
    rhythmic: bool = False
    period: float | None = None
    alpha: float = 10.0
    scaled: bool = False
    regularization: float = 1e-6
    extra: dict[str, Any] = field(default_factory=dict)

    def __post_init__(self) -> None:
        if self.n_bases < 1:
            raise ConfigError(f"--basis must be at least 1, got {self.n_bases}")
        if self.resample is not None and self.resample < 4:
            raise ConfigError(f"--resample must be at least 4 frames, got {self.resample}")
        if self.alpha <= 0:
            raise ConfigError(f"alpha must be positive, got {self.alpha}")
        if self.period is not None and self.period <= 0:
            raise ConfigError(f"--period must be positive, got {self.period}")
        object.__setattr__(self, "channels", tuple(self.channels))

    def to_json(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["channels"] = list(self.channels)
        return out

    @classmethod
    def from_json(cls, data: dict[str, Any]) -> TrainConfig:
        known = {f.name for f in dataclasses.fields(cls)}
        kwargs = {k: v for k, v in data.items() if k in known}
        if "channels" in kwargs:
            kwargs["channels"] = tuple(kwargs["channels"])
        if "layers" in kwargs and kwargs["layers"] is not None:
            kwargs["layers"] = tuple(kwargs["layers"])
        return cls(**kwargs)

    def replace(self, **changes: Any) -> TrainConfig:
        return dataclasses.replace(self, **changes)
