"""Reconstruction methods that use a trained model: ``dae`` and ``latent``.

``dae``
    Each frame through the denoising encoder and decoder, the missing inputs
    given as the network was trained to see them (zero in normalised space,
    the indicator input off).
``latent``
    The latent trajectory that best explains the observed channels through
    the decoder, with a DMP as the temporal prior: per-frame latents ``Z``
    minimise the (degree-weighted) error on the observed entries plus
    ``prior`` times their distance from the closest DMP trajectory (the
    closed-form free rollout of ``Z`` itself). When the channels observed in
    every frame repeat (walking, running: the period is estimated from
    them), the prior is a rhythmic DMP of that period, and each channel also
    gets a periodic residual (a short Fourier series of the same period,
    ridge-regularised) fitted on its own observed frames: the decoder
    supplies what the rest of the body implies, the residual what this
    recording's own earlier cycles showed about the channel. Otherwise the
    prior is a discrete DMP with as many bases per second as the model's
    movements, and there is no residual. Started from ``dae`` (and held near
    it when the missing channels are missing in every frame), solved
    jointly with L-BFGS.
"""

from __future__ import annotations

import numpy as np
import torch

from ..core.errors import ConfigError
from ..dmp import DiscreteDMP
from ..nn import LatentDMP
from .base import Model
from .decoding import Decoder, bases_per_second
from .neural import NeuralModel


def reconstruct_dae(model: Model, values: np.ndarray, observed: np.ndarray, dt: float | None = None) -> np.ndarray:
    """Frame-wise denoising-autoencoder fill (observed entries kept)."""
    if not isinstance(model, NeuralModel):
        raise ConfigError(f"method dae needs an autoencoder model (ae, aedmp-observer, aedmp); this is a {model.kind} model")
    return np.where(observed, values, model.reconstruct_values(np.where(observed, values, np.nan), observed))


def fourier_design(n_frames: int, dt: float, period: float, harmonics: int) -> np.ndarray:
    """Columns ``1, cos(k w t), sin(k w t)`` for ``k = 1..harmonics``, shape (n_frames, 2 harmonics + 1)."""
    t = np.arange(n_frames) * dt
    k = np.arange(1, harmonics + 1)
    w = 2.0 * np.pi / period
    return np.concatenate([np.ones((n_frames, 1)), np.cos(np.outer(t, w * k)), np.sin(np.outer(t, w * k))], axis=1)


def observed_period(values: np.ndarray, observed: np.ndarray, dt: float) -> float | None:
    """The period of the channels observed in every frame, or None if they show no repetition."""
    from ..core.errors import DataError
    from ..dmp import estimate_period

    full = observed.all(axis=0)
    if full.sum() < 1 or values.shape[0] < 8:
        return None
    try:
        return estimate_period(values[:, full], dt)
    except DataError:
        return None


def reconstruct_latent(
    model: Model,
    values: np.ndarray,
    observed: np.ndarray,
    dt: float,
    *,
    prior: float = 10.0,
    harmonics: int = 4,
    residual_ridge: float = 0.3,
    anchor: float | None = None,
    iterations: int = 300,
) -> np.ndarray:
    """Fill by optimising the latent trajectory (see the module docstring).

    Parameters
    ----------
    values, observed : arrays, shape (T, C)
        Modelled channels (degrees) and the mask of observed entries.
    dt : float
        Seconds per frame.
    prior : float
        Weight of the DMP prior on the latent path against the observed-data error.
    harmonics : int
        Harmonics of the periodic residual (0: none). Used when the fully
        observed channels show a period.
    residual_ridge : float
        Relative ridge on the periodic residual's coefficients.
    anchor : float, optional
        Weight pulling ``Z`` towards the denoising encoder's latents. By
        default 30 when every missing channel is missing in every frame
        (nothing of its own to learn a residual from: stay near ``dae``), else 0.
    iterations : int
        L-BFGS iterations.
    """
    T = values.shape[0]
    dec = Decoder(model)
    z_start = dec.encode_start(values, observed)
    xn = np.where(observed, (values - dec.mean) / dec.std, 0.0)
    w = dec.std**2 / np.mean(dec.std**2)
    f32 = torch.float32
    x_t = torch.as_tensor(xn, dtype=f32)
    m_t = torch.as_tensor(observed * w, dtype=f32)
    n_obs = float(observed.sum())
    if anchor is None:
        partly = ~observed.all(axis=0)
        anchor = 30.0 if partly.any() and not observed[:, partly].any() else 0.0
    Z = torch.nn.Parameter(torch.as_tensor(z_start, dtype=f32))
    z_anchor = torch.as_tensor(z_start, dtype=f32)
    z_scale = float(np.var(z_start)) + 1e-9
    params = [Z]
    period = observed_period(values, observed, dt) if (harmonics > 0 or prior > 0) else None
    use_prior = prior > 0 and T >= 6
    if use_prior:
        if period is not None:
            from ..dmp import RhythmicDMP

            rdmp = RhythmicDMP(n_bases=max(8, 2 * harmonics + 2), period=period)
            basis = rdmp.setup(T, dt)
            sysd = rdmp.system
        else:
            n_bases = int(np.clip(round(bases_per_second(model) * (T - 1) * dt), 4, max(4, T // 2)))
            ddmp = DiscreteDMP(n_bases=n_bases)
            basis = ddmp.setup(T, dt)
            sysd = ddmp.system
        layer = LatentDMP(
            basis, dt=dt, alpha=float(sysd["alpha"]), beta=float(sysd["beta"]), tau=float(sysd["tau"]),
            n_dims=Z.shape[1], n_demos=1, goal=str(sysd["goal"]), dtype=f32,
        )  # fmt: skip
        scale = float(np.var(z_start)) + 1e-9
    use_residual = period is not None and harmonics > 0 and not observed.all()
    if use_residual:
        F = torch.as_tensor(fourier_design(T, dt, period, harmonics), dtype=f32)
        gram = float((F.T @ F).diagonal().mean())
        C = torch.nn.Parameter(torch.zeros(F.shape[1], values.shape[1], dtype=f32))
        params.append(C)
    opt = torch.optim.LBFGS(params, lr=1.0, max_iter=iterations, tolerance_change=1e-10, line_search_fn="strong_wolfe")

    def predict() -> torch.Tensor:
        out = dec.fn(Z)
        return out + F @ C if use_residual else out

    def closure() -> torch.Tensor:
        opt.zero_grad()
        loss = ((predict() - x_t).square() * m_t).sum() / n_obs
        if use_prior:
            smooth, _ = layer(Z[None])
            loss = loss + prior * (Z - smooth[0]).square().mean() / scale
        if use_residual:
            loss = loss + residual_ridge * gram * C.square().sum() / n_obs
        if anchor > 0:
            loss = loss + anchor * (Z - z_anchor).square().mean() / z_scale
        loss.backward()
        return loss

    opt.step(closure)
    with torch.no_grad():
        out = predict().double().numpy() * dec.std + dec.mean
    return np.where(observed, values, out)
