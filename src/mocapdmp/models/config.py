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
    root : in-place (root height and rotation from the training data, no travel) or
        learned (root height, body-frame speeds and yaw rate modelled, integrated on output)

    DMP
    ---
    n_bases, fit (rollout|ridge|lwr), width (spacing|research), rhythmic, period,
    alpha, scaled, regularization

    Networks (``ae``, ``aedmp-observer``, ``aedmp``)
    --------
    latent, layers (encoder sizes ending in ``latent``; default 60,42,25,latent),
    activation (tanh|softsign|sin), tied, steps (an upper bound: L-BFGS, and Adam at
    a constant learning rate, stop earlier on a plateau of the loss, see plateau
    and patience), lr, lr_schedule
    (cosine|constant; Adam and Adadelta), optimizer (auto|lbfgs|adam|adadelta;
    auto is L-BFGS for an aedmp with one demonstration per movement on a fixed
    loss, else Adam),
    plateau, plateau_fraction, patience, lbfgs_memory, threads (CPU threads;
    default chosen from the problem size and the free cores), batch_size
    (demonstrations per movement and step;
    default all), seed, device (cpu|cuda|auto), loss_space (degrees: channels
    weighted by their variance, as evaluation measures them; or normalised),
    ae_weight (weight of the plain reconstruction beside the DMP's in ``aedmp``),
    force_weight (lambda of ``aedmp-observer``), sparsity (mu, L1 of the latent),
    dmp_layer (rollout|one-step), dmp_weights (closed-form|learned), noise
    (masking|gaussian|salt-pepper|limbs), noise_level, noise_input (indicator:
    a mask input beside the values; inverted: survivors scaled by 1/(1-p);
    research: first-layer weights scaled by (1-p) at test time).
    """

    model: str = "aedmp"
    channels: tuple[str, ...] = ()
    constant_threshold: float = 1e-3
    resample: int | None = None
    root: str = "in-place"
    n_bases: int = 40
    fit: str = "rollout"
    width: str = "spacing"
    rhythmic: bool = False
    period: float | None = None
    alpha: float = 10.0
    scaled: bool = False
    regularization: float = 1e-6
    # networks
    latent: int = 5
    layers: tuple[int, ...] | None = None
    activation: str = "tanh"
    tied: bool = False
    steps: int = field(
        default=3000,
        metadata={"help": "Most training steps (loss-and-gradient evaluations); training stops earlier on a --plateau."},
    )
    lr: float = 1e-2
    lr_schedule: str = "cosine"
    optimizer: str = field(
        default="auto",
        metadata={
            "help": "auto (aedmp with one demonstration per movement and no noise: L-BFGS; else Adam), "
            "lbfgs, adam or adadelta."
        },
    )
    batch_size: int | None = None
    seed: int = 0
    device: str = "cpu"
    loss_space: str = "degrees"
    ae_weight: float = 0.1
    force_weight: float = 1.0
    sparsity: float = 0.0
    dmp_layer: str = "rollout"
    dmp_weights: str = "closed-form"
    dmp_share: str = "movement"
    noise: str | None = None
    noise_level: float = 0.05
    noise_input: str = "indicator"
    plateau: float = field(
        default=0.0125,
        metadata={
            "help": "Stop when the training loss, as an RMS error in degrees, fell by less than this "
            "and by less than --plateau-fraction of itself over the last --patience steps "
            "(L-BFGS, or a constant --lr-schedule; 0: run all --steps)."
        },
    )
    plateau_fraction: float = field(
        default=0.05, metadata={"help": "The relative part of the --plateau test (of the current error)."}
    )
    patience: int = field(default=100, metadata={"help": "Steps the --plateau test looks back over."})
    lbfgs_memory: int = field(default=50, metadata={"help": "Correction pairs L-BFGS keeps."})
    threads: int | None = field(
        default=None,
        metadata={"help": "CPU threads for training (default: chosen from the problem size and the free cores)."},
    )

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
        if self.layers is not None:
            object.__setattr__(self, "layers", tuple(int(n) for n in self.layers))

    def to_json(self) -> dict[str, Any]:
        out = dataclasses.asdict(self)
        out["channels"] = list(self.channels)
        out["layers"] = None if self.layers is None else list(self.layers)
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
