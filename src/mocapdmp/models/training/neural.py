"""Training the autoencoder kinds: ``ae``, ``aedmp-observer`` and ``aedmp`` (AE-DMP), the torch side.

All three share one frame-wise autoencoder over the normalised joint
channels and keep one DMP per movement in its latent space
(:class:`~mocapdmp.models.network.NetworkCodec`); they differ in what
training optimises (:class:`Variant`):

``ae``
    Reconstruction only; the latent DMPs are fitted afterwards.
``aedmp-observer`` (the research's "non-integrated")
    Reconstruction plus ``lambda`` times the forcing-term error of the
    latent DMP (relative to the target force), so the latent trajectories
    become easy for the DMP to represent.
``aedmp`` (the research's "integrated", the default model)
    The DMP is a layer between encoder and decoder: the decoder learns from
    what the DMP produces (a free rollout by default, or the research's
    one-step prediction), plus the plain reconstruction so that encoding a
    frame stays meaningful.

Every loss can add ``mu`` times the mean absolute latent value
(``--sparsity``), and the encoder can be trained on corrupted inputs
(``--noise``): the denoising variants.

:func:`train_network` runs one training (or its continuation) under the
thread policy (:mod:`.threads`); :class:`Trainer` holds the data on the
device, the loss and the loop, and builds the codec and movements at the
end. This module and what it imports (torch, :mod:`mocapdmp.nn`) load only
when a model is trained.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass
from typing import TYPE_CHECKING

import numpy as np
import torch

from ...core.channels import STD_FLOOR
from ...core.errors import ConfigError, DataError, UnknownNameError
from ...core.naming import resolve_groups
from ...core.progress import Progress, TrainStep, no_progress
from ...core.skeleton import Skeleton
from ...dmp import RhythmicDMP
from ...nn import Autoencoder, LatentDMP, corrupt, group_matrix
from ...nn.forward import FrozenAutoencoder
from ...nn.noise import check_noise
from ..config import TrainConfig
from ..data import TrainingData
from ..model import TrainingState
from ..movements import MovementSet
from ..network import NetworkCodec, network_layers, network_options
from ..periodic import label_rhythms, make_dmp
from . import Trained
from .movements import fit_movement
from .optim import LBFGS, FlatParams, TorchStep
from .threads import choose_threads, step_work, thread_limits

if TYPE_CHECKING:
    from ..model import Model


@dataclass(frozen=True)
class Variant:
    """What an autoencoder kind trains: its name, whether the DMP is a layer, whether the forcing error is a loss."""

    kind: str
    uses_layer: bool = False
    uses_force: bool = False


AE, OBSERVER, AEDMP = Variant("ae"), Variant("aedmp-observer", uses_force=True), Variant("aedmp", uses_layer=True)


def limb_groups(channels: tuple[str, ...], skeleton: Skeleton) -> list[list[str]]:
    """What ``--noise limbs`` drops: every bone (BVH joint) with modelled channels, and every named group.

    The groups resolve on the skeleton's naming scheme (:func:`mocapdmp.core.naming.resolve_groups`);
    on a skeleton of no known scheme only single joints are dropped.
    """
    out: list[list[str]] = []
    for bone in skeleton.bone_names:
        chans = [c for c in channels if c.split(".", 1)[0] == bone]
        if chans:
            out.append(chans)
    for joints in resolve_groups(skeleton).groups.values():
        chans = [c for c in channels if c.split(".", 1)[0] in joints]
        if chans:
            out.append(chans)
    return out


OPTIMIZERS = ("auto", "lbfgs", "adam", "adadelta")
LR_SCHEDULES = ("cosine", "constant")
NOISE_INPUTS = ("indicator", "inverted", "research")
DEVICES = ("cpu", "cuda", "auto")


def train_network(
    variant: Variant, data: TrainingData, config: TrainConfig, progress: Progress | None = None,
    resume: Model | None = None,
) -> Trained:
    """Train an autoencoder kind on ``data`` (continuing ``resume``'s network and optimizer where given)."""
    with thread_limits(training_threads(data, config)):
        return Trainer(variant, data, config, progress or no_progress, resume).run()


def train_ae(data: TrainingData, config: TrainConfig, progress: Progress | None = None, resume: Model | None = None) -> Trained:
    """The ``ae`` kind's trainer (:data:`AE`)."""
    return train_network(AE, data, config, progress, resume)


def train_observer(
    data: TrainingData, config: TrainConfig, progress: Progress | None = None, resume: Model | None = None
) -> Trained:
    """The ``aedmp-observer`` kind's trainer (:data:`OBSERVER`)."""
    return train_network(OBSERVER, data, config, progress, resume)


def train_aedmp(
    data: TrainingData, config: TrainConfig, progress: Progress | None = None, resume: Model | None = None
) -> Trained:
    """The ``aedmp`` kind's trainer (:data:`AEDMP`): the DMP as a layer between encoder and decoder."""
    return train_network(AEDMP, data, config, progress, resume)


def resolve_device(name: str) -> torch.device:
    """``cpu``, ``cuda`` (an error if there is none) or ``auto``."""
    if name not in DEVICES:
        raise UnknownNameError("device", name, DEVICES)
    if name == "auto":
        return torch.device("cuda" if torch.cuda.is_available() else "cpu")
    if name == "cuda" and not torch.cuda.is_available():
        raise ConfigError("--device cuda: no CUDA device is available to torch on this machine")
    return torch.device(name)


def check_config(config: TrainConfig, n_channels: int) -> None:
    """Errors for neural settings that cannot work, before any training."""
    layers = network_layers(config)
    if layers[-1] != config.latent:
        raise ConfigError(
            f"--layers {','.join(map(str, layers))} must end in the latent size {config.latent} (--latent)"
        )
    if config.latent < 1:
        raise ConfigError(f"--latent must be at least 1, got {config.latent}")
    if config.optimizer not in OPTIMIZERS:
        raise UnknownNameError("optimizer", config.optimizer, OPTIMIZERS)
    if config.noise_input not in NOISE_INPUTS:
        raise UnknownNameError("noise input", config.noise_input, NOISE_INPUTS)
    check_noise(config.noise, config.noise_level)
    from ...nn.autoencoder import get_activation

    get_activation(config.activation)
    if config.steps < 0:
        raise ConfigError(f"--steps must be >= 0, got {config.steps}")
    if config.plateau < 0 or config.plateau_fraction < 0 or config.patience < 1:
        raise ConfigError(
            f"--plateau and --plateau-fraction must be >= 0 and --patience >= 1, got {config.plateau}, "
            f"{config.plateau_fraction} and {config.patience}"
        )
    if config.lbfgs_memory < 1:
        raise ConfigError(f"--lbfgs-memory must be at least 1, got {config.lbfgs_memory}")
    if config.threads is not None and config.threads < 1:
        raise ConfigError(f"--threads must be at least 1, got {config.threads}")
    if config.lr <= 0:
        raise ConfigError(f"--lr must be positive, got {config.lr}")
    if config.sparsity < 0:
        raise ConfigError(f"--sparsity must be >= 0, got {config.sparsity}")
    if config.dmp_layer not in ("rollout", "one-step"):
        raise UnknownNameError("DMP layer", config.dmp_layer, ("rollout", "one-step"))
    if config.dmp_share not in ("movement", "demo"):
        raise UnknownNameError("weight sharing", config.dmp_share, ("movement", "demo"))
    if config.dmp_weights not in ("closed-form", "learned"):
        raise UnknownNameError("DMP weights", config.dmp_weights, ("closed-form", "learned"))
    if config.latent > n_channels:
        raise ConfigError(f"--latent {config.latent} is larger than the {n_channels} modelled channels")


def training_threads(data: TrainingData, config: TrainConfig) -> int:
    """CPU threads for this training run: ``config.threads``, or chosen from its size and the free cores."""
    n_in = len(data.channels) * (2 if config.noise is not None and config.noise_input == "indicator" else 1)
    frames = sum(lab.demos.shape[0] * lab.demos.shape[1] for lab in data.labels)
    if config.batch_size:
        frames = sum(min(config.batch_size, lab.demos.shape[0]) * lab.demos.shape[1] for lab in data.labels)
    return choose_threads(step_work(frames, (n_in, *network_layers(config))), config.threads)


def resolve_optimizer(config: TrainConfig, data: TrainingData, dmp_layer: bool = True) -> str:
    """``auto``: L-BFGS for an ``aedmp`` with one demonstration per movement on a fixed loss, else Adam.

    L-BFGS is used where it was measured to train better and faster than
    Adam (docs/benchmarks.md: the AE-DMP comparison and training speed);
    everything else keeps Adam: input noise and minibatches (a different
    loss at every step); ``aedmp-observer``, whose forcing-term error is
    relative to the target force with the gradient of that scale cut off,
    so that backward does not return the loss's gradient and a line search
    fails; ``ae`` (mixed: better at 358 frames, worse at 100); and
    movements with several demonstrations, where the walk generated from
    their mean start and goal came out further from held-out walks after
    L-BFGS than after Adam (AE-DMP part 2, three seeds each); and
    ``decoder_norm``, whose projection after each step a line search does
    not expect.
    """
    if config.optimizer != "auto":
        return config.optimizer
    noisy = config.noise is not None and config.noise_level > 0
    batched = bool(config.batch_size) and any(config.batch_size < lab.demos.shape[0] for lab in data.labels)
    several = any(lab.demos.shape[0] > 1 for lab in data.labels)
    projected = config.decoder_norm  # a projection after each step does not suit a line search
    return "lbfgs" if dmp_layer and not (noisy or batched or several or projected) else "adam"


def plateaued(losses: list[float], patience: int, tolerance: float, scale: float, fraction: float = 1.0) -> bool:
    """Whether the loss, as an RMS error ``e = sqrt(loss * scale)``, fell by less than ``tolerance``
    and by less than ``fraction`` of ``e``.

    Compares the mean loss of the last ``patience`` steps with that of the
    ``patience`` before (means, so that a noisy loss does not stop it early).
    The relative test keeps small errors improving (0.01 degrees is a large
    step for a model at 0.1), the absolute one large errors.
    """
    if tolerance <= 0 or len(losses) < 2 * patience:
        return False
    before = math.sqrt(max(sum(losses[-2 * patience : -patience]) / patience, 0.0) * scale)
    last = math.sqrt(max(sum(losses[-patience:]) / patience, 0.0) * scale)
    return before - last < min(tolerance, fraction * last)


def build_network(config: TrainConfig, n_channels: int) -> Autoencoder:
    """A freshly initialised torch autoencoder of the network ``config`` describes."""
    opts = network_options(config, n_channels)
    scale = opts.pop("input_scale")
    net = Autoencoder(n_channels, **opts)
    net.input_scale = scale
    return net


def torch_network(config: TrainConfig, n_channels: int, state: dict[str, np.ndarray]) -> Autoencoder:
    """The torch autoencoder of ``config`` with the weights ``state`` (a state dict as arrays), in eval mode."""
    net = build_network(config, n_channels)
    try:
        net.load_state_dict({k: torch.as_tensor(np.asarray(v)) for k, v in state.items()})
    except RuntimeError as exc:
        raise DataError(f"checkpoint weights do not fit the network its config describes ({exc})") from None
    return net.eval()


class Trainer:
    """One training run (or its continuation): data on the device, the loop, the result."""

    def __init__(
        self, variant: Variant, data: TrainingData, config: TrainConfig, progress: Progress, resume: Model | None
    ) -> None:
        self.variant, self.data, self.config, self.progress = variant, data, config, progress
        C = len(data.channels)
        check_config(config, C)
        if resume is not None:
            if resume.kind != variant.kind or not isinstance(resume.codec, NetworkCodec):
                raise ConfigError(f"--resume: the checkpoint holds a {resume.kind} model, not {variant.kind}")
            if resume.channels != data.channels:
                raise DataError("--resume: the data's channels differ from the checkpoint's")
        self.resume = resume
        done = resume.training.steps_done if resume is not None else 0
        self.device = resolve_device(config.device)
        torch.manual_seed(config.seed)
        self.generator = torch.Generator(device=self.device).manual_seed(config.seed + done)
        pooled = np.concatenate([lab.demos.reshape(-1, C) for lab in data.labels])
        if resume is not None:
            assert isinstance(resume.codec, NetworkCodec)
            self.mean, self.std = resume.codec.mean, resume.codec.std
            # the resumed model keeps its own network: a new torch module from its weights
            self.net = torch_network(config, C, resume.codec.net.state)
        else:
            # one normaliser for every movement: per-movement statistics break decoding a blend
            self.mean = pooled.mean(axis=0)
            self.std = np.maximum(pooled.std(axis=0), STD_FLOOR)
            self.net = build_network(config, C)
        self.net.to(self.device).train()
        f32 = torch.float32
        self.x = {
            lab.label: torch.as_tensor((lab.demos - self.mean) / self.std, dtype=f32, device=self.device)
            for lab in data.labels
        }
        if config.loss_space == "degrees":
            w = self.std**2 / np.mean(self.std**2)
        elif config.loss_space == "normalised":
            w = np.ones(C)
        else:
            raise UnknownNameError("loss space", config.loss_space, ("degrees", "normalised"))
        self.channel_weight = torch.as_tensor(w, dtype=f32, device=self.device)
        self.low_t = torch.as_tensor((pooled.min(axis=0) - self.mean) / self.std, dtype=f32, device=self.device)
        self.high_t = torch.as_tensor((pooled.max(axis=0) - self.mean) / self.std, dtype=f32, device=self.device)
        self.groups = None
        if config.noise == "limbs":
            self.groups = group_matrix(data.channels, limb_groups(data.channels, data.skeleton)).to(self.device)
        # each movement's final DMP: phase-aligned rhythmic for a periodic one (--dmp auto), fitted in finish()
        self.rhythms = label_rhythms(data, config)
        # one (numpy) DMP per movement fixes the layer's basis: discrete on the resampled demonstrations,
        # rhythmic (every demonstration at phase 0) only when --dmp rhythmic asks for it
        self.dmps = {}
        self.layers: dict[str, LatentDMP] = {}
        for lab in data.labels:
            dmp = make_dmp(config, rhythmic=config.dmp_type == "rhythmic")
            if isinstance(dmp, RhythmicDMP):
                basis = dmp.setup(lab.demos.shape[1], lab.dt, lab.demos)  # period from the joint channels
            else:
                basis = dmp.setup(lab.demos.shape[1], lab.dt)
            self.dmps[lab.label] = dmp
            if variant.uses_layer or variant.uses_force:
                sysd = dmp.system
                layer = LatentDMP(
                    basis, dt=float(sysd["dt"]), alpha=float(sysd["alpha"]), beta=float(sysd["beta"]),
                    tau=float(sysd["tau"]), n_dims=config.latent, n_demos=lab.demos.shape[0], goal=str(sysd["goal"]),
                    mode=config.dmp_layer if variant.uses_layer else "rollout",
                    weights=config.dmp_weights, fit="ridge" if variant.uses_force or config.fit == "ridge" else "rollout",
                    regularization=config.regularization, share=config.dmp_share,
                )  # fmt: skip
                self.layers[lab.label] = layer.to(self.device)
        if resume is not None:
            for label, layer in self.layers.items():
                if hasattr(layer, "w") and f"{label}.w" in resume.training.layer_params:
                    layer.w.data.copy_(torch.as_tensor(resume.training.layer_params[f"{label}.w"]))
        params = list(self.net.parameters()) + [p for layer in self.layers.values() for p in layer.parameters()]
        self.params = FlatParams(params)
        self.method = resolve_optimizer(config, data, variant.uses_layer)
        self.opt: LBFGS | TorchStep
        if self.method == "lbfgs":
            self.opt = LBFGS(self.params, memory=config.lbfgs_memory)
        else:
            # torch's Adam and Adadelta updates on the one flat vector: a step is a few vector operations
            # (benchmarks/adam.py measured a flat Adam of the project's own no faster than torch's here)
            self.params.flat.grad = self.params.grad
            self.opt = TorchStep(self.params.flat, self.method, config.lr)
        if resume is not None and resume.training.optimizer_state and self.method != "lbfgs":
            load_optimizer_state(self.opt, self.params, resume.training.optimizer_state)
        if config.lr_schedule not in LR_SCHEDULES:
            raise UnknownNameError("learning-rate schedule", config.lr_schedule, LR_SCHEDULES)
        self.history: dict[str, list[float]] = {k: list(v) for k, v in (resume.history if resume else {}).items()}
        # the loss as an RMS error in degrees (the default loss space weights channels by their variance)
        self.loss_scale = float(np.mean(self.std**2))

    def mse(self, a: torch.Tensor, b: torch.Tensor) -> torch.Tensor:
        return ((a - b).square() * self.channel_weight).mean()

    def corrupt(self, x: torch.Tensor) -> tuple[torch.Tensor, torch.Tensor | None]:
        cfg = self.config
        if cfg.noise is None or cfg.noise_level == 0:
            return x, None
        noisy, mask = corrupt(
            cfg.noise, x, cfg.noise_level, generator=self.generator, groups=self.groups, low=self.low_t, high=self.high_t
        )
        if cfg.noise_input == "inverted" and cfg.noise in ("masking", "salt-pepper"):
            noisy = noisy / (1.0 - cfg.noise_level)
        return noisy, mask if self.net.mask_input else None

    def losses(self) -> dict[str, torch.Tensor]:
        cfg = self.config
        terms: dict[str, torch.Tensor] = {}

        def add(name: str, value: torch.Tensor) -> None:
            terms[name] = terms.get(name, 0.0) + value  # type: ignore[operator]

        n_labels = len(self.x)
        for label, x in self.x.items():
            if cfg.batch_size and cfg.batch_size < x.shape[0]:
                pick = torch.randperm(x.shape[0], generator=self.generator, device=self.device)[: cfg.batch_size]
                x = x[pick]
            noisy, mask = self.corrupt(x)
            z = self.net.encode(noisy, mask)
            if self.variant.uses_layer:
                z_dmp, _ = self.layers[label](z)
                # one decoder pass for both: the plain reconstruction and what the DMP made
                both = self.net.decode(torch.stack([z, z_dmp]))
                add("reconstruction", self.mse(both[0], x) / n_labels)
                add("dmp", self.mse(both[1], x) / n_labels)
            else:
                add("reconstruction", self.mse(self.net.decode(z), x) / n_labels)
            if self.variant.uses_force:
                add("forcing", cfg.force_weight * self.layers[label].force_error(z) / n_labels)
            if cfg.sparsity > 0:
                add("sparsity", cfg.sparsity * z.abs().mean() / n_labels)
        if self.variant.uses_layer:
            terms["reconstruction"] = cfg.ae_weight * terms["reconstruction"]
        terms["total"] = sum(v for k, v in terms.items())  # type: ignore[assignment]
        return terms

    def evaluate(self) -> dict[str, torch.Tensor]:
        """The loss terms at the current parameters, with the gradient of their total in ``params.grad``."""
        self.params.zero_grad()
        terms = self.losses()
        terms["total"].backward()
        return terms

    def run(self) -> Trained:
        cfg = self.config
        start = self.resume.training.steps_done if self.resume else 0
        total = start + cfg.steps
        t0 = time.perf_counter()
        interrupted = False
        done = start  # steps whose update and history entry are complete
        accepted: dict[str, float] = {}
        try:
            for step in range(start + 1, total + 1):
                if cfg.lr_schedule == "cosine" and not isinstance(self.opt, LBFGS):
                    # decay to 1% of --lr over this run's steps
                    frac = (step - start - 1) / max(cfg.steps - 1, 1)
                    lr = cfg.lr * (0.01 + 0.99 * 0.5 * (1.0 + np.cos(np.pi * frac)))
                    self.opt.lr = lr
                terms = self.evaluate()
                values = {k: float(v.detach()) for k, v in terms.items()}
                if isinstance(self.opt, LBFGS):
                    if self.opt.observe(values["total"], self.params.grad) or not accepted:
                        accepted = values  # the iterate's losses (a rejected trial point keeps them)
                    values = accepted
                else:
                    if not math.isfinite(values["total"]):
                        raise DataError(f"training diverged at step {step} (loss {values['total']}); try a smaller --lr")
                    self.opt.step()
                    self.net.project()  # --decoder-norm: back onto unit-norm decoder columns
                for k, v in values.items():
                    self.history.setdefault(k, []).append(v)
                done = step
                self.progress(TrainStep(step=step, total=total, losses=values, seconds=time.perf_counter() - t0))
                # a decaying learning rate still has to run its course: stop early only without one
                if (self.method == "lbfgs" or cfg.lr_schedule == "constant") and plateaued(
                    self.history["total"][start:], cfg.patience, cfg.plateau, self.loss_scale, cfg.plateau_fraction
                ):
                    break
                if isinstance(self.opt, LBFGS) and self.opt.converged:
                    break
        except KeyboardInterrupt:
            interrupted = True
        if isinstance(self.opt, LBFGS):
            self.opt.restore()  # the last evaluated point may be a rejected trial
        self.history = {k: v[:done] for k, v in self.history.items()}
        return self.finish(done, interrupted)

    def finish(self, steps_done: int, interrupted: bool) -> Trained:
        """Fit the latent DMPs of the trained network; the codec, movements and training state.

        Each movement's DMP is fitted to the clean encodings of its demonstrations
        (a periodic movement's: phase-aligned rhythmic, at their own lengths); a
        discrete movement trained with learned layer weights keeps those.
        """
        self.net.eval()
        codec = NetworkCodec(net=FrozenAutoencoder.of(self.net), mean=self.mean, std=self.std)
        state = TrainingState(steps_done=steps_done, interrupted=interrupted)
        movements = MovementSet()
        for lab in self.data.labels:
            mv = fit_movement(codec, self.data, self.config, lab, self.rhythms[lab.label])
            layer = self.layers.get(lab.label)
            if layer is not None and hasattr(layer, "w"):
                learned = layer.w.detach().double().cpu().numpy()
                state.layer_params[f"{lab.label}.w"] = learned
                if not mv.rhythmic and learned.shape == mv.dmp.weights_.shape:
                    mv.dmp.weights_ = learned
            movements[lab.label] = mv
        state.optimizer_state = optimizer_arrays(self.opt, self.params)
        history = {k: np.asarray(v, dtype=np.float64) for k, v in self.history.items()}
        return Trained(codec=codec, movements=movements, statistics=(self.mean, self.std), history=history, training=state)


def optimizer_arrays(opt: LBFGS | TorchStep, params: FlatParams) -> dict[str, np.ndarray]:
    """An optimizer's state as arrays named ``{parameter index}.{key}`` (for an exact ``--resume``).

    The layout is torch.optim's per parameter tensor, whichever optimizer
    wrote it; L-BFGS stores nothing (a resumed run rebuilds its memory).
    """
    if isinstance(opt, LBFGS):
        return {}
    state = opt.state
    return params.per_param({k: v if torch.is_tensor(v) else torch.as_tensor(v) for k, v in state.items()})


def load_optimizer_state(opt: TorchStep, params: FlatParams, arrays: dict[str, np.ndarray]) -> None:
    try:
        keys = sorted({name.partition(".")[2] for name in arrays})
        state = params.from_per_param(arrays, keys)
        if "step" in state:
            state["step"] = state["step"].to(torch.float32).cpu()
        opt.state = state
    except (ValueError, KeyError, RuntimeError) as exc:
        raise DataError(f"--resume: the stored optimizer state does not fit ({exc})") from None



__all__ = ["AE", "AEDMP", "OBSERVER", "Trainer", "Variant", "build_network", "limb_groups", "resolve_device",
           "torch_network", "train_ae", "train_aedmp", "train_network", "train_observer"]
