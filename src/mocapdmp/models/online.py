"""Online reconstruction: a model's channels filled, and continued, frame by frame from the past alone.

A live capture or an exoskeleton cannot wait for the end of a trial.
:class:`Tracker` takes one frame at a time (NaN where a value is missing)
and returns it complete, computed from that frame and the ones before it
only; :meth:`Tracker.predict` continues the next frames from where it is.
The frames are the model's channels (:attr:`Tracker.channels`, in
:attr:`~mocapdmp.models.model.Model.channels` order, degrees);
:class:`SkeletonTracker` takes and returns frames of skeleton channels
instead (any columns of the model's skeleton: a BVH model's Euler angles,
the root and the channels the model does not model), converting each frame
as it comes.

Each reconstruction method has an online form (:data:`ONLINE`):

``latent``
    The causal counterpart of the ``latent`` method: a Kalman filter in
    the model's latent space with the movement's DMP as its dynamics
    (:class:`LatentOnline`). Phase and tempo are followed online
    (:class:`~.online_phase.PhaseTracker`); each frame the DMP steps the
    latent state from the previous phase to the new one (the exact step of
    :mod:`mocapdmp.dmp.step`, at the tracked tempo), and a few Gauss-Newton
    iterations fit the latent to the observed channels through the decoder
    with that prediction as prior (an iterated extended Kalman filter). A
    rhythmic movement also keeps, per channel, a periodic residual in the
    tracked phase (a Fourier series, ridge-regularised, fitted on the
    channel's own observed frames so far, forgetting over ``memory``
    seconds): what this recording's earlier cycles showed about a channel
    that is now missing.
``dae``, ``nearest``, ``pca``, ``mean``
    Frame-wise methods are causal as they are: each frame alone (``pca``:
    its PPCA conditional mean in closed form, the fixed point the offline
    method iterates to).
``interp``
    Cannot be made causal: its cubic bridge needs the observed frame after
    a gap. Online it holds each channel's last observed value (what
    ``interp`` does after a channel's last observed frame), the training
    mean before the first.

A method a plug-in registers (:func:`~.reconstruction.registry.register_method`)
has no online form of its own: it runs on a sliding window of the last
:data:`WINDOW_SECONDS` seconds of frames, and its fill of the window's last
frame is the output (causal by construction, at the cost of one whole
``fill`` per frame). What cannot be made causal at all is named in
docs/mathematics.md (online reconstruction): the ``latent`` method's
whole-trial solve (replaced by the filter above), the contact constraints
and resampling.
"""

from __future__ import annotations

import math
from abc import ABC, abstractmethod
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from typing import Any, ClassVar

import numpy as np
from scipy.linalg import lapack

from ..core.errors import ConfigError, DataError, SkeletonMismatchError
from ..core.imputation import n_components_for, ppca
from ..core.motion import Motion, unwrap_angles
from ..core.options import bounded, build, check_bounds
from ..core.skeleton import is_rotation
from ..dmp import DiscreteDMP, RhythmicDMP
from ..dmp.step import Stepper, step_state, step_transition
from .codec import AffineCodec, IdentityCodec
from .data import angle_period
from .model import Model
from .network import NetworkCodec
from .online_phase import PhaseEstimate, PhaseOptions, PhaseTracker
from .periodic import angle_weights
from .reconstruction.method import Method, NoOptions
from .reconstruction.registry import METHODS
from .rootmotion import DERIVED

WINDOW_SECONDS = 2.0
"""The past a plug-in method without an online form sees at each frame."""

TEMPLATE_SAMPLES = 120
"""Phases at which a movement's template (limit cycle or rollout) is kept for the phase search (3 degrees apart;
the search refines between them)."""

RESIDUAL_SOLVES_PER_SECOND = 30.0
"""The periodic residual's coefficients are solved again every frame up to this frame rate, every k-th frame above
(a frame adds a few thousandths of their statistics; at 120 fps, every 4th)."""

MEASUREMENT_VARIANCE = 0.01
"""Variance of an observed channel about the decoded latent, in units of the mean channel variance (the filter's scale)."""


def _solve(A: np.ndarray, B: np.ndarray) -> np.ndarray:
    """``A^-1 B`` for a small square ``A`` (LAPACK's gesv directly: numpy's wrapper costs more than the solve)."""
    _, _, X, info = lapack.dgesv(A, B)
    return X if info == 0 else np.linalg.solve(A, B)  # numpy's error for a singular A


def _propagate(P: np.ndarray, A: np.ndarray, eye: np.ndarray) -> np.ndarray:
    """``F P F^T`` for ``F = kron(A, I_K)`` (A (2, 2), P (2K, 2K)): as products for a small K, blockwise for a large one."""
    K = eye.shape[0]
    if K <= 8:
        F = (A[:, None, :, None] * eye[None, :, None, :]).reshape(2 * K, 2 * K)
        return F @ P @ F.T
    P4 = np.einsum("ac,ckdl->akdl", A, P.reshape(2, K, 2, K))
    return np.einsum("bd,akdl->akbl", A, P4).reshape(2 * K, 2 * K)


class OnlineMethod(ABC):
    """A reconstruction method's online form: one frame at a time, from the past alone.

    Subclasses set ``name`` and ``Options`` and implement :meth:`step`
    (and :meth:`predict`, :meth:`reset` where they keep state).
    """

    name: ClassVar[str] = ""
    Options: ClassVar[type] = NoOptions

    def __init__(self, model: Model, options: Any, dt: float, label: str | None) -> None:
        self.model, self.options, self.dt, self.label = model, options, float(dt), label
        self.notes: list[str] = []

    @classmethod
    def fit(cls, model: Model, options: Any = None, *, dt: float, label: str | None = None) -> OnlineMethod:
        """The online form ready for ``model`` at frame interval ``dt``; ``options`` as :meth:`Method.fit` takes them."""
        what = f"option of method {cls.name} (online)"
        if options is None or isinstance(options, Mapping):
            options = build(cls.Options, options or {}, what=what)
        elif not isinstance(options, cls.Options):
            raise ConfigError(f"method {cls.name} (online) takes {cls.Options.__name__}, got {type(options).__name__}")
        else:
            check_bounds(options, what=what)
        return cls(model, options, dt, label)

    @abstractmethod
    def step(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        """The frame ``x`` (C,) complete (NaN where ``observed`` is False); observed entries may come back changed."""

    def predict(self, n: int) -> np.ndarray:
        """The next ``n`` frames (n, C) as the method would fill them with nothing observed; the state is kept."""
        blank = np.full(len(self.model.channels), np.nan)
        none = np.zeros(blank.size, dtype=bool)
        return np.array([self._blank(blank, none) for _ in range(int(n))]).reshape(int(n), blank.size)

    def _blank(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        return self.step(x, observed)

    def reset(self) -> None:
        """Forget every frame."""

    @property
    def phase(self) -> PhaseEstimate | None:
        """The movement's phase and tempo as tracked (None: the method follows none)."""
        return None


# --- the frame-wise methods -----------------------------------------------------------------------


class MeanOnline(OnlineMethod):
    name = "mean"

    def __init__(self, model: Model, options: Any, dt: float, label: str | None) -> None:
        super().__init__(model, options, dt, label)
        self.mean = model.require_training_frames().mean(axis=0)

    def step(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        return self.mean.copy()


class NearestOnline(OnlineMethod):
    """Each frame's nearest training frame in its observed channels (each scaled by its training std)."""

    name = "nearest"

    def __init__(self, model: Model, options: Any, dt: float, label: str | None) -> None:
        super().__init__(model, options, dt, label)
        train = model.require_training_frames().astype(np.float64)
        from ..core.channels import STD_FLOOR

        self.train = train
        self.std = np.maximum(train.std(axis=0), STD_FLOOR)
        self.tn = train / self.std
        self.tn2 = self.tn**2
        self.mean = train.mean(axis=0)

    def step(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        if not observed.any():
            return self.mean.copy()
        m = observed.astype(np.float64)
        xn = np.where(observed, x / self.std, 0.0)
        d = self.tn2 @ m - 2.0 * (self.tn @ (m * xn))
        return self.train[int(np.argmin(d))].copy()


class PPCA:
    """The PPCA conditional mean of one frame's missing channels, in closed form (the offline ``pca`` method's fixed point).

    With loadings ``W`` (C, k) of the standardised training frames and noise
    ``s2``, the frame's latent given its observed channels ``o`` is
    ``(W_o^T W_o + s2 I)^-1 W_o^T x_o`` and the missing channels ``W_m`` times it.
    """

    def __init__(self, training: np.ndarray, variance: float = 0.95) -> None:
        self.mean, self.std, self.W, self.s2 = ppca(training, n_components_for(training, variance))
        self._cache: dict[bytes, np.ndarray] = {}

    def fill(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        key = np.packbits(observed).tobytes()
        proj = self._cache.get(key)
        if proj is None:  # (k, n_observed): the latent from the observed standardised channels
            Wo = self.W[observed]
            proj = np.linalg.solve(Wo.T @ Wo + self.s2 * np.eye(self.W.shape[1]), Wo.T)
            if len(self._cache) < 256:
                self._cache[key] = proj
        xo = (x[observed] - self.mean[observed]) / self.std[observed]
        full = (self.W @ (proj @ xo)) * self.std + self.mean
        return np.where(observed, x, full)


@dataclass(frozen=True)
class PCAOnlineOptions:
    """``variance``: the share of the standardised training frames' variance the components explain (0 to 1)."""

    variance: float = bounded(0.95, above=0, max=1)


class PCAOnline(OnlineMethod):
    name = "pca"
    Options = PCAOnlineOptions

    def __init__(self, model: Model, options: Any, dt: float, label: str | None) -> None:
        super().__init__(model, options, dt, label)
        self.ppca = PPCA(model.require_training_frames(), options.variance)

    def step(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        return self.ppca.fill(x, observed)


class DAEOnline(OnlineMethod):
    """Each frame through the denoising encoder and decoder (the ``dae`` method is frame-wise already)."""

    name = "dae"

    def __init__(self, model: Model, options: Any, dt: float, label: str | None) -> None:
        if not model.reads_missing:
            raise ConfigError(f"method dae needs an autoencoder model; this is a {model.kind} model")
        super().__init__(model, options, dt, label)

    def step(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        return self.model.autoencode(x[None], observed[None])[0]


class HoldOnline(OnlineMethod):
    """``interp`` online: each channel's last observed value (the training mean before its first)."""

    name = "interp"

    def __init__(self, model: Model, options: Any, dt: float, label: str | None) -> None:
        super().__init__(model, options, dt, label)
        self.reset()

    def reset(self) -> None:
        self.last = np.array(self.model.normaliser[0], dtype=np.float64)

    def step(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        self.last = np.where(observed, x, self.last)
        return self.last.copy()

    def _blank(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        return self.last.copy()


class WindowedOnline(OnlineMethod):
    """A method without an online form, on the last :data:`WINDOW_SECONDS` seconds of frames (its fill of the last one)."""

    method: ClassVar[type[Method]]

    def __init__(self, model: Model, options: Any, dt: float, label: str | None) -> None:
        super().__init__(model, options, dt, label)
        self.solver = self.method.fit(model, options)
        self.size = max(2, int(round(WINDOW_SECONDS / self.dt)) + 1)
        self.reset()

    @classmethod
    def of(cls, method: type[Method]) -> type[WindowedOnline]:
        return type(f"Windowed{method.__name__}", (cls,), {"name": method.name, "Options": method.Options, "method": method})

    def reset(self) -> None:
        self.values: list[np.ndarray] = []
        self.observed: list[np.ndarray] = []

    def step(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        self.values.append(x)
        self.observed.append(observed)
        del self.values[: -self.size], self.observed[: -self.size]
        filled = self.solver.fill(np.array(self.values), np.array(self.observed), self.dt, label=self.label)
        return np.asarray(filled.values[-1], dtype=np.float64)

    def predict(self, n: int) -> np.ndarray:
        saved = (list(self.values), list(self.observed))
        try:
            return super().predict(n)
        finally:
            self.values, self.observed = saved


# --- latent: the DMP as a Kalman filter's dynamics ------------------------------------------------


@dataclass(frozen=True)
class LatentOnlineOptions:
    """Settings of the ``latent`` method's online form (see :class:`LatentOnline`).

    Attributes
    ----------
    prior : float
        Trust in the DMP's dynamics against the frames: the latent's process
        noise is ``0.1 / prior`` (in units of the latent's variance over the
        movement, at the movement's own time scale).
    harmonics : int
        Harmonics of the periodic residual (0: none; discrete movements have none).
    residual_ridge : float
        Relative ridge on the residual's coefficients.
    memory : float
        Seconds over which the residual forgets (exponentially).
    anchor : float
        Pull towards the encoder's reading of the frame (0: none). Unlike the
        offline method's (30 where a channel is missing in every frame), 0 was
        best online on the validation walks with the right leg missing in
        every frame (benchmarks/online.py).
    iterations : int
        Gauss-Newton iterations of each frame's fit (an iterated EKF).
    phase_noise, rate_noise, phase_measurement, window : float
        The phase tracker's settings (:class:`~.online_phase.PhaseOptions`).
    """

    # chosen on the validation walks 35_31, 35_32 and two trials at another rate and pace, never on a reported walk
    # (benchmarks/online.py --tune, docs/benchmarks.md); memory is not: the trials are shorter than it
    prior: float = bounded(10.0, above=0)
    harmonics: int = bounded(4, min=0)
    residual_ridge: float = bounded(1.0, min=0)
    memory: float = bounded(20.0, above=0)
    anchor: float = bounded(0.0, min=0)
    iterations: int = bounded(1, min=1)
    phase_noise: float = bounded(PhaseOptions.phase_noise, above=0)
    rate_noise: float = bounded(PhaseOptions.rate_noise, above=0)
    phase_measurement: float = bounded(PhaseOptions.measurement_noise, above=0)
    window: float = bounded(PhaseOptions.window, above=0, max=0.5)

    def phase_options(self) -> PhaseOptions:
        return PhaseOptions(phase_noise=self.phase_noise, rate_noise=self.rate_noise,
                            measurement_noise=self.phase_measurement, window=self.window)  # fmt: skip


def decoder_jacobian(model: Model):  # type: ignore[no-untyped-def]
    """``jac(z, tangent=True) -> (decode(z) (C,), J (C, K))`` in float64: the decoder at one latent and its Jacobian.

    Constant for the linear built-in codecs; carried forward through the
    layers for an autoencoder (:meth:`~mocapdmp.nn.forward.FrozenAutoencoder.decoder_jacobian`);
    for any other codec ``C`` vector-Jacobian products of
    :meth:`~mocapdmp.models.codec.Codec.decode_vjp` at once (the identity
    pulled back through ``z`` repeated ``C`` times), which every codec
    supports. ``tangent=False`` returns ``(decode(z), None)``.
    """
    C = len(model.channels)
    codec = model.codec
    if isinstance(codec, (IdentityCodec, AffineCodec)):
        K = model.movements[model.labels[0]].dmp.weights_.shape[1]
        x0, pull = model.decode_vjp(np.zeros((C, K)))
        J = np.asarray(pull(np.eye(C)), dtype=np.float64)  # row c: d x_c / d z
        b = np.asarray(x0[0], dtype=np.float64)
        return lambda z, tangent=True: (b + J @ z, J if tangent else None)
    if isinstance(codec, NetworkCodec):
        net_jac = codec.net.decoder_jacobian()
        mean, std = np.asarray(codec.mean, dtype=np.float64), np.asarray(codec.std, dtype=np.float64)

        def network(z: np.ndarray, tangent: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
            x, Jn = net_jac(z, tangent)
            return x * std + mean, None if Jn is None else Jn * std[:, None]

        return network
    eye = np.eye(C)

    def generic(z: np.ndarray, tangent: bool = True) -> tuple[np.ndarray, np.ndarray | None]:
        if not tangent:
            return np.asarray(model.decode(z[None])[0], dtype=np.float64), None
        x, pull = model.decode_vjp(np.broadcast_to(z, (C, z.size)))
        return np.asarray(x[0], dtype=np.float64), np.asarray(pull(eye), dtype=np.float64)

    return generic


class PeriodicResidual:
    """Per channel, a Fourier series in the phase, fitted on the channel's own observed frames, forgetting exponentially.

    Channel ``c``'s coefficients solve ``(G_c + ridge tr(G_c) / F I) a_c = b_c``
    with ``G_c = sum_t l^(T-t) f_t f_t^T`` and ``b_c = sum_t l^(T-t) e_ct f_t``
    over the frames ``t`` where ``c`` was observed (``f_t`` the features
    ``1, cos(k phi_t), sin(k phi_t)``, ``e_ct`` its residual, ``l`` the
    forgetting factor). Channels observed in the same frames share their
    ``G``: it is kept once per such group (a handful in practice), so a
    frame costs one small solve per group.
    """

    def __init__(self, n_channels: int, harmonics: int, ridge: float, forget: float) -> None:
        self.C, self.ridge, self.forget = int(n_channels), float(ridge), float(forget)
        self.harm = 2.0 * math.pi * np.arange(1, int(harmonics) + 1, dtype=np.float64)
        self.F = 2 * int(harmonics) + 1
        self.eye = np.eye(self.F)
        self.reset()

    def reset(self) -> None:
        self.group = np.zeros(self.C, dtype=np.int64)
        self.gram = np.zeros((1, self.F, self.F))
        self.moment = np.zeros((self.C, self.F))
        self.coef = np.zeros((self.C, self.F))
        self.seen = np.zeros(self.C, dtype=bool)
        self.last: np.ndarray | None = None
        self.group_observed = np.zeros(1, dtype=bool)
        # the statistics are kept divided by forget^t (the coefficients do not change with a common scale):
        # a frame adds weight forget^-t instead of every sum shrinking by forget
        self.weight = 1.0

    def features(self, cycles: np.ndarray | float) -> np.ndarray:
        """The features at positions in cycles: (F,) for a number, (n, F) for an array."""
        if np.ndim(cycles) == 0:
            a = float(cycles) * self.harm
            return np.concatenate(([1.0], np.cos(a), np.sin(a)))
        a = np.multiply.outer(cycles, self.harm)
        return np.concatenate([np.ones(np.shape(cycles) + (1,)), np.cos(a), np.sin(a)], axis=-1)

    def learn(self, f: np.ndarray, observed: np.ndarray, residual: np.ndarray) -> None:
        """One frame: the observed channels' residuals (C,) at features ``f`` (F,)."""
        self.weight /= self.forget
        if self.weight > 1e150:  # renormalise long before overflow (after hours of frames)
            self.gram /= self.weight
            self.moment /= self.weight
            self.weight = 1.0
        wf = self.weight * f
        if self.last is not None and np.array_equal(observed, self.last):
            # the same channels as the frame before: every group is observed whole or not at all
            self.gram[self.group_observed] += np.outer(wf, f)
        else:
            kinds, self.group = np.unique(2 * self.group + observed, return_inverse=True)
            self.group_observed = (kinds % 2).astype(bool)
            self.gram = self.gram[kinds // 2] + self.group_observed[:, None, None] * np.outer(wf, f)
            self.last = observed.copy()
            self.seen |= observed
        self.moment[observed] += residual[observed, None] * wf

    def solve(self) -> np.ndarray:
        """The coefficients (C, F) (zero for a channel never observed)."""
        if not self.seen.any():
            return self.coef
        g = self.gram
        ridge = (self.ridge / self.F) * np.einsum("gii->g", g) + 1e-9 * self.weight
        inv = np.linalg.inv(g + ridge[:, None, None] * self.eye)
        self.coef = np.einsum("cgf,cf->cg", inv[self.group], self.moment)
        return self.coef


class MovementDynamics:
    """A movement's DMP as a filter's dynamics: its template (limit cycle or rollout) and its input at a position.

    A position is in cycles (rhythmic) or in the fraction of the movement done (discrete).
    """

    def __init__(self, model: Model, dmp: RhythmicDMP | DiscreteDMP, samples: int = TEMPLATE_SAMPLES) -> None:
        self.dmp = dmp
        self.periodic = isinstance(dmp, RhythmicDMP)
        if isinstance(dmp, RhythmicDMP):
            latent, latent_vel = dmp.limit_cycle(samples)
            self.duration = dmp.period_
            self.goal = np.asarray(dmp.anchor_, dtype=np.float64)
        else:
            path = dmp.rollout()
            self.duration = (path.shape[0] - 1) * dmp.dt_
            u, grid = np.linspace(0.0, 1.0, path.shape[0]), np.linspace(0.0, 1.0, samples)
            latent = np.stack([np.interp(grid, u, path[:, k]) for k in range(path.shape[1])], axis=1)
            latent_vel = np.gradient(latent, self.duration / (samples - 1), axis=0)
            self.goal = np.asarray(dmp.goal_, dtype=np.float64)
        self.template_z, self.template_zd = latent, latent_vel
        self.decoded = model.decode(latent)
        self.abg = dmp.alpha * dmp.beta_ * self.goal

    def system_tau(self, rate: float) -> float:
        """The transformation system's tau at a rate (cycles per second)."""
        return 1.0 / (2.0 * math.pi * rate) if self.periodic else 1.0 / (self.duration * rate)

    def dmp_phase(self, cycles: float) -> float:
        """The DMP's own phase at a position: ``phi`` (radians) or the canonical ``s``."""
        if self.periodic:
            return 2.0 * math.pi * cycles
        return math.exp(-self.dmp.alpha_s * self.duration * min(max(cycles, 0.0), 1.0))  # type: ignore[union-attr]

    def input(self, cycles: float, start: np.ndarray) -> np.ndarray:
        """The system's input ``v = alpha beta g + f`` at a position (the DMP's forcing term, one phase)."""
        dmp = self.dmp
        if isinstance(dmp, RhythmicDMP):  # von Mises bases, as RhythmicDMP.forcing, for one phase
            psi = np.exp(dmp.h_ * (np.cos(2.0 * math.pi * cycles - dmp.centres_) - 1.0))
            return self.abg + (psi @ dmp.weights_) / psi.sum()
        return self.abg + dmp.forcing(np.array([self.dmp_phase(cycles)]), goal=self.goal, y0=start)[0]


def _channel_update(cov: np.ndarray, z: np.ndarray, vel: np.ndarray, y: np.ndarray, observed: np.ndarray, s2: float,
                    z_enc: np.ndarray | None, a_info: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:  # fmt: skip
    """:meth:`LatentOnline._correct` when the decoder is the identity: each channel's scalar Kalman update.

    Exact, as the Gauss-Newton step is. ``cov`` (3, K) holds each channel's
    ``(zz, zd, dd)``. The frame measures ``z_c = y_c`` with variance ``s2``
    where observed; the anchor measures ``z = z_enc`` with variance
    ``1 / a_info`` after it. Returns the updated ``(cov, z, vel)``.
    """
    zz, zd, dd = cov
    for target, variance, where in ((y, s2, observed), (z_enc, 1.0 / a_info if a_info > 0 else 0.0, None)):
        if target is None:
            continue
        S = zz + variance
        kz, kd = zz / S, zd / S
        if where is not None:
            kz, kd = np.where(where, kz, 0.0), np.where(where, kd, 0.0)
        e = np.where(np.isfinite(target), target - z, 0.0)
        z, vel = z + kz * e, vel + kd * e
        zz, zd, dd = zz - kz * zz, zd - kz * zd, dd - kd * zd
    return np.stack([zz, zd, dd]), z, vel


class LatentOnline(OnlineMethod):
    """The ``latent`` method online: an iterated extended Kalman filter with the movement's DMP as dynamics.

    State: the latent position and velocity ``x = (z, zd)`` (2K) with
    covariance ``P``, the tracked phase and tempo, and each channel's
    periodic residual. Per frame (nothing of a later frame enters):

    1. phase and tempo (:class:`~.online_phase.PhaseTracker`, its template
       the decoded limit cycle plus the residual so far);
    2. predict: the DMP's exact step from the previous phase to the new one
       at the tracked tempo (``v = alpha beta g + f(phase)``,
       :func:`~mocapdmp.dmp.step.step_transition`), ``P`` grown by white-noise
       acceleration of intensity ``0.1 / prior`` (in the latent's variance over
       the movement, at its own time scale);
    3. correct: Gauss-Newton on ``|y - decode(z)|^2 / s2`` over the observed
       channels (``y`` the frame less its residual, ``s2`` :data:`MEASUREMENT_VARIANCE`
       of the mean channel variance) plus ``(x - x_pred)^T P^-1 (x - x_pred)``
       (plus the anchor to the encoder's latent, if one is set); ``P`` the
       inverse of its Gauss-Newton Hessian;
    4. output: ``decode(z)`` plus the residual at the phase;
    5. learn: each observed channel's ``x - decode(z)`` joins its residual's statistics.
    """

    name = "latent"
    Options = LatentOnlineOptions

    def __init__(self, model: Model, options: LatentOnlineOptions, dt: float, label: str | None) -> None:
        super().__init__(model, options, dt, label)
        if label is None and len(model.movements) > 1:
            raise ConfigError(f"method latent online follows one movement's DMP; the model knows {len(model.movements)} "
                              f"({', '.join(model.labels)}): give the movement (--label)")  # fmt: skip
        dyn = self.dynamics = MovementDynamics(model, model.movement(label).dmp)
        self.dmp, self.periodic, self.duration, self.goal = dyn.dmp, dyn.periodic, dyn.duration, dyn.goal
        latent, decoded = dyn.template_z, dyn.decoded
        self.template_z, self.template_zd = latent, dyn.template_zd
        K = self.K = latent.shape[1]
        rate = 1.0 / self.duration
        self.tracker = PhaseTracker(decoded, angle_weights(model.channels, model.skeleton), rate, dt,
                                    periodic=self.periodic, options=options.phase_options())  # fmt: skip
        std = np.asarray(model.normaliser[1], dtype=np.float64)
        self.s2 = MEASUREMENT_VARIANCE * float(np.mean(std**2))
        self.zvar = float(np.var(latent)) + 1e-9
        self.omega = 2.0 * math.pi * rate  # the movement's own time scale, rad/s
        G = np.array([[dt**3 / 3.0, dt**2 / 2.0], [dt**2 / 2.0, dt]])
        self.eye_K = np.eye(K)
        self.Q = (0.1 / options.prior) * self.zvar * self.omega**4 * np.kron(G, self.eye_K)
        H = options.harmonics if self.periodic else 0
        self.residual = PeriodicResidual(len(model.channels), H, options.residual_ridge, math.exp(-dt / options.memory)) if H else None
        self.grid_features = None if self.residual is None else self.residual.features(self.tracker.grid)
        self.jac = decoder_jacobian(model)
        # one DMP per channel (the identity codec): every channel its own 2-state filter, the covariance kept per channel
        self.diagonal = isinstance(model.codec, IdentityCodec)
        self.ppca = None if model.reads_missing or model.training_frames is None else PPCA(model.require_training_frames())
        self.solve_every = max(1, int(round(1.0 / (dt * RESIDUAL_SOLVES_PER_SECOND))))
        self.reset()

    # --- state ---------------------------------------------------------------------------------
    def reset(self) -> None:
        K = self.K
        self.tracker.reset()
        if self.residual is not None:
            self.residual.reset()
        self.started = False
        self.z, self.zd, self.v, self.start_z = np.zeros(K), np.zeros(K), np.zeros(K), np.zeros(K)
        self.P = np.eye(2 * K)
        self.count = 0

    @property
    def phase(self) -> PhaseEstimate | None:
        return self.tracker.estimate if self.started else None

    # --- pieces --------------------------------------------------------------------------------
    def _solve_residual(self) -> None:
        """The residual's coefficients from the frames so far (every :attr:`solve_every` frames)."""
        if self.residual is not None and self.count % self.solve_every == 0:
            self.residual.solve()
        self.count += 1

    def _template_offset(self, rows: np.ndarray) -> np.ndarray:
        """The residual at template rows (n, C): what the phase search adds to the movement's cycle."""
        assert self.residual is not None and self.grid_features is not None
        return self.grid_features[rows] @ self.residual.coef.T

    def _residual_at(self, cycles: float) -> tuple[np.ndarray | float, np.ndarray | None]:
        """The residual (C,) at a position and its features (0 and None without one)."""
        if self.residual is None:
            return 0.0, None
        f = self.residual.features(cycles)
        return self.residual.coef @ f, f

    def _encode(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray | None:
        """The encoder's latent of the frame (a codec that cannot read missing entries: PPCA-completed first); None if it cannot."""
        if self.model.reads_missing or observed.all():
            return np.asarray(self.model.encode(np.where(observed, x, np.nan)[None])[0], dtype=np.float64)
        if self.ppca is None:
            return None
        return np.asarray(self.model.encode(self.ppca.fill(x, observed)[None])[0], dtype=np.float64)

    def _start(self, x: np.ndarray | None, observed: np.ndarray | None) -> None:
        K = self.K
        if x is None or observed is None:  # nothing observed yet: the movement's stored start, at its start
            self.tracker.advance()
            self.tracker.c = 0.0
            self.z, self.zd = np.array(self.dmp.y0_, dtype=np.float64), np.array(self.dmp.yd0_, dtype=np.float64)
        else:
            est = self.tracker.update(x, observed)
            M = self.template_z.shape[0]
            j = int(round(self.tracker.position(est.cycles) * (M if self.periodic else M - 1))) % M
            z = self._encode(x, observed)
            self.z = self.template_z[j].copy() if z is None else z
            self.zd = np.array(self.template_zd[j], dtype=np.float64)
        self.start_z = self.z.copy()
        self.P = np.diag(np.r_[np.full(K, 0.1 * self.zvar), np.full(K, 0.1 * self.zvar * self.omega**2)])
        if self.diagonal:  # (zz, zd, dd) per channel
            self.cov = np.stack([np.full(K, 0.1 * self.zvar), np.zeros(K), np.full(K, 0.1 * self.zvar * self.omega**2)])
        self.v = self.dynamics.input(self.tracker.c, self.start_z)
        self.started = True

    def _predict(self) -> None:
        """The DMP's step to the tracker's new position at its rate; ``P`` grown."""
        tracker = self.tracker
        tr = step_transition(self.dmp.alpha, self.dmp.beta_, self.dynamics.system_tau(tracker.r), self.dt)
        v1 = self.dynamics.input(tracker.c, self.start_z)
        self.z, self.zd = step_state(self.z, self.zd, self.v, v1, tr)
        self.v = v1
        if self.diagonal:
            (a, b), (c, d) = tr.A
            zz, zd, dd = self.cov
            K = self.K
            self.cov = np.stack([a * a * zz + 2 * a * b * zd + b * b * dd + self.Q[0, 0],
                                 a * c * zz + (a * d + b * c) * zd + b * d * dd + self.Q[0, K],
                                 c * c * zz + 2 * c * d * zd + d * d * dd + self.Q[K, K]])  # fmt: skip
        else:
            self.P = _propagate(self.P, tr.A, self.eye_K) + self.Q

    def _correct(self, x: np.ndarray, observed: np.ndarray, residual: np.ndarray | float) -> None:
        """Gauss-Newton on the latent ``z`` alone (the frame sees only it), then ``zd`` by its covariance with ``z``.

        With the prior ``N(x_pred, P)`` and a measurement of ``z`` only, the
        posterior's ``z`` minimises the data term plus ``(z - z_pred)^T
        Pzz^-1 (z - z_pred)``; the rest follows linearly:
        ``x = x_pred + L (z - z_pred)`` and ``P <- P - L (Pzz - S) L^T`` with
        ``L = P[:, z] Pzz^-1`` and ``S`` the posterior covariance of ``z``
        (exact for the linearised measurement). The decoded frame at the new
        ``z`` is the decoder linearised where it was last evaluated (an EKF's output).
        """
        K = self.K
        anchor = self.options.anchor
        z_enc = self._encode(x, observed) if anchor > 0 else None
        # the offline method's balance: anchor / (K var(z)) per latent against 1 / (n_observed var) per channel
        a_info = anchor * float(observed.sum()) / (MEASUREMENT_VARIANCE * K * self.zvar) if z_enc is not None else 0.0
        if self.diagonal:
            self.cov, self.z, self.zd = _channel_update(self.cov, self.z, self.zd, x - residual, observed, self.s2,
                                                        z_enc, a_info)  # fmt: skip
            self.decoded = self.z.copy()
            return
        zp, P = self.z, self.P
        Pz_inv = _solve(P[:K, :K], self.eye_K)
        weight = observed / self.s2  # 1 / s2 on the observed channels, 0 on the missing ones
        target = np.where(observed, x - residual, 0.0)
        z = zp
        for i in range(self.options.iterations):
            h, J = self.jac(z)
            zl = z
            JW = J.T * weight
            Lam = Pz_inv + JW @ J
            grad = JW @ (np.where(observed, h, 0.0) - target)
            if i:
                grad += Pz_inv @ (z - zp)
            if z_enc is not None:
                Lam = Lam + a_info * self.eye_K
                grad += a_info * (z - z_enc)
            sol = _solve(Lam, np.concatenate([grad[:, None], self.eye_K], axis=1))
            z = z - sol[:, 0]
        S = sol[:, 1:]
        L = np.concatenate([self.eye_K, P[K:, :K] @ Pz_inv])  # (2K, K): x moves along P[:, z] Pzz^-1
        dz = z - zp
        self.zd = self.zd + L[K:] @ dz
        self.P = P - L @ (P[:K, :K] - S) @ L.T
        self.decoded = h + J @ (z - zl)
        self.z = z

    # --- the step --------------------------------------------------------------------------------
    def step(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        if not observed.any():
            return self._blank(x, observed)
        self._solve_residual()
        if not self.started:
            self._start(x, observed)
        else:
            res = self.residual
            offset = None if res is None or not res.seen.any() else self._template_offset
            self.tracker.update(x, observed, offset=offset)
            self._predict()
        residual, f = self._residual_at(self.tracker.c)
        self._correct(x, observed, residual)
        decoded = self.decoded
        if self.residual is not None and f is not None:
            self.residual.learn(f, observed, x - decoded)
        return decoded + residual

    def _blank(self, x: np.ndarray, observed: np.ndarray) -> np.ndarray:
        """A frame with nothing observed: the prediction alone."""
        if not self.started:
            self._start(None, None)
        else:
            self.tracker.advance()
            self._predict()
        self._solve_residual()
        return self.jac(self.z, False)[0] + self._residual_at(self.tracker.c)[0]

    def predict(self, n: int) -> np.ndarray:
        """The next ``n`` frames: the DMP rolled on from the current state at the tracked phase and tempo, decoded, plus the residual."""
        n = int(n)
        if n <= 0:
            return np.zeros((0, len(self.model.channels)))
        if not self.started:  # nothing seen: the movement from its stored start (frames 0 .. n - 1)
            stepper = Stepper.start(self.dmp, dt=self.dt)
            zs = np.vstack([stepper.y[None], stepper.run(n - 1)])
            cycles = self.tracker.nominal * self.dt * np.arange(n)
        else:
            est = self.tracker.estimate
            speed = self.tracker.nominal / est.rate  # the DMP's temporal scaling: slower above 1
            stepper = Stepper.start(self.dmp, y0=self.z, yd0=self.zd, tau=speed, dt=self.dt,
                                    phase=self.dynamics.dmp_phase(est.cycles), origin=self.start_z)  # fmt: skip
            zs = stepper.run(n)
            cycles = est.cycles + est.rate * self.dt * np.arange(1, n + 1)
        out = np.array([self.jac(z, False)[0] for z in zs])  # the decoder as the filter evaluates it (float64)
        if self.residual is not None:
            out = out + self.residual.features(cycles) @ self.residual.solve().T
        return out


# --- the registry and the trackers ------------------------------------------------------------------

ONLINE: dict[str, type[OnlineMethod]] = {
    "latent": LatentOnline,
    "dae": DAEOnline,
    "nearest": NearestOnline,
    "pca": PCAOnline,
    "mean": MeanOnline,
    "interp": HoldOnline,
}
"""Each built-in method's online form, by the method's name."""


def online_method(name: str) -> type[OnlineMethod]:
    """The online form of the method ``name``; a method registered without one runs on a window of the past."""
    if name in ONLINE:
        return ONLINE[name]
    return WindowedOnline.of(METHODS.load(name))


class Tracker:
    """Fill a model's channels frame by frame from the past alone (see the module docstring).

    Parameters
    ----------
    model : Model
    label : str, optional
        The movement the frames show (needed by ``latent`` when the model knows several).
    method : str, optional
        A reconstruction method's name (default ``latent``).
    options : mapping or the method's online ``Options``, optional
    fps : float, optional
        Frames per second of the stream (default the model's).
    """

    def __init__(
        self,
        model: Model,
        *,
        label: str | None = None,
        method: str | None = None,
        options: Any = None,
        fps: float | None = None,
    ) -> None:
        if any(c in DERIVED for c in model.channels):
            raise ConfigError("this model has the root's speeds as channels (trained before travel had DMPs of its own): "
                              "they need the next frame, so it cannot run online; train it again")  # fmt: skip
        self.model = model
        self.fps = float(model.fps if fps is None else fps)
        if not (self.fps > 0 and math.isfinite(self.fps)):
            raise ConfigError(f"fps must be a positive number, got {fps!r}")
        self.method_name = method or "latent"
        self.method = online_method(self.method_name).fit(model, options, dt=1.0 / self.fps, label=label)
        self.frames = 0

    @property
    def channels(self) -> tuple[str, ...]:
        """The channels of a frame, in order: the model's."""
        return self.model.channels

    @property
    def phase(self) -> PhaseEstimate | None:
        """The movement's phase and tempo at the last frame, where the method follows them."""
        return self.method.phase

    @property
    def notes(self) -> tuple[str, ...]:
        return tuple(self.method.notes)

    def step(self, frame: np.ndarray, observed: np.ndarray | None = None) -> np.ndarray:
        """The frame (C,) complete: observed entries as they came, missing ones (NaN, or ``observed`` False) filled."""
        x = np.asarray(frame, dtype=np.float64)
        if x.shape != (len(self.model.channels),):
            raise DataError(f"a frame holds {len(self.model.channels)} values (the model's channels), got shape {x.shape}")
        m = np.isfinite(x)
        if observed is not None:
            m &= observed
            x = np.where(m, x, np.nan)
        return self._step(x, m)

    def _step(self, x: np.ndarray, m: np.ndarray) -> np.ndarray:
        """:meth:`step` of a checked frame: ``x`` (C,) NaN exactly where ``m`` is False."""
        out = self.method.step(x, m)
        self.frames += 1
        return np.where(m, x, out)

    def predict(self, n: int) -> np.ndarray:
        """The next ``n`` frames (n, C), from the frames so far; the tracker's state is unchanged."""
        if n < 0:
            raise ConfigError(f"the number of frames must be at least 0, got {n}")
        return self.method.predict(int(n))

    def reset(self) -> None:
        """Forget every frame: the next one is a new trial's first."""
        self.method.reset()
        self.frames = 0


class FrameMap:
    """Between frames of skeleton channels (``columns``) and frames of a model's channels, one frame at a time.

    Every model channel's source columns must be among ``columns``. Angles
    are unwrapped against the previous frame (as :func:`~.data.model_values`
    unwraps a motion along time); a BVH model's joints are coded per frame
    (observed where all three of their Euler channels are) and decoded back
    continuous with the previous output frame.
    """

    def __init__(self, model: Model, columns: Sequence[str], fill: np.ndarray) -> None:
        self.model = model
        self.columns = tuple(columns)
        index = {c: i for i, c in enumerate(self.columns)}
        source = model.source_channels
        absent = [c for c in source if c not in index]
        if absent:
            raise SkeletonMismatchError(f"the frames lack {len(absent)} of the model's channels (e.g. {', '.join(absent[:4])})")
        self.source_cols = np.array([index[c] for c in source])
        self.coding = model.coding
        if self.coding is None:
            self.needs = [np.array([i]) for i in range(len(source))]
        else:
            euler = {f"{j}.{axis}": names for j, names in zip(self.coding.joints, self.coding.euler) for axis in ("vx", "vy", "vz")}
            self.needs = [np.array([source.index(n) for n in euler.get(c, (c,))]) for c in model.channels]
            order = np.argsort([model.skeleton.channel_index[c] for c in source])
            self.source_order = order
        rotation = np.array([is_rotation(c) for c in model.channels])
        self.turn = angle_period(model.skeleton)
        self.rotation_turn = np.where(rotation, self.turn, 0.0)
        self.any_rotation = bool(rotation.any())
        # what fills a column the model does not model: its training value; nothing for one it does not know
        self.fill = np.full(len(self.columns), np.nan)
        for c, v in zip(model.fill_channels, fill):
            if c in index:
                self.fill[index[c]] = v
        self.reset()

    def reset(self) -> None:
        self.last = np.full(len(self.model.channels), np.nan)
        self.last_source: np.ndarray | None = None

    def to_model(self, frame: np.ndarray, observed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """A frame of ``columns`` (with ``observed``) as model channels ``(x (C,), observed (C,))``, ``x`` NaN where missing."""
        src = frame[self.source_cols]
        obs_src = observed[self.source_cols]
        if self.coding is None:
            m = obs_src
            x = np.where(m, src, np.nan)
        else:
            m = np.array([obs_src[n].all() for n in self.needs])
            order = self.source_order
            names = tuple(np.array(self.model.source_channels)[order])
            one = Motion(values=np.where(obs_src, src, 0.0)[order][None], channels=names, fps=1.0,
                         skeleton=self.model.skeleton, name="frame")  # fmt: skip
            x = np.where(m, self.model.map.values_of(one)[0], np.nan)
        if self.any_rotation:  # each angle unwrapped against the last value of its channel (none yet: as it is)
            last = self.last
            x = x + np.round((np.where(np.isnan(last), x, last) - x) / self.turn) * self.rotation_turn
            self.last = np.where(m, x, last)
        return x, m

    def to_model_many(self, frames: np.ndarray, observed: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:meth:`to_model` of frames (T, columns) at once, in order (a model that codes no rotations)."""
        assert self.coding is None
        m = observed[:, self.source_cols]
        x = np.where(m, frames[:, self.source_cols], np.nan)
        if self.any_rotation:
            rot = np.flatnonzero(self.rotation_turn)
            seq = np.concatenate([self.last[None, rot], x[:, rot]])  # continue from the last value of each channel
            x[:, rot] = unwrap_angles(seq, period=self.turn)[1:]
            ok = m[:, rot]
            seen = ok.any(axis=0)
            last_row = x.shape[0] - 1 - np.argmax(ok[::-1], axis=0)  # each channel's last observed frame
            self.last[rot[seen]] = x[last_row[seen], rot[seen]]
        return x, m

    def to_columns_many(self, filled: np.ndarray, frames: np.ndarray, observed: np.ndarray) -> np.ndarray:
        """:meth:`to_columns` of frames (T, C) at once (a model that codes no rotations)."""
        assert self.coding is None
        out = np.where(observed, frames, self.fill)
        cols = self.source_cols
        out[:, cols] = np.where(observed[:, cols], frames[:, cols], filled)
        self.last_source = out[-1, cols].copy()
        return out

    def to_columns(self, filled: np.ndarray, frame: np.ndarray, observed: np.ndarray) -> np.ndarray:
        """The complete frame of ``columns``: observed values as they came, the model's channels from ``filled`` (C,)."""
        out = np.where(observed, frame, self.fill)
        src = self.model.map.to_source(filled[None], start=self.last_source)[0] if self.coding is not None else filled
        cols = self.source_cols
        out[cols] = np.where(observed[cols], frame[cols], src)
        self.last_source = out[cols].copy()  # the next frame's Euler angles continue these
        return out


class SkeletonTracker:
    """A :class:`Tracker` on frames of skeleton channels (``columns``, default the model's skeleton's).

    Each frame in, in ``columns`` order: the model's channels are filled by
    the tracker, a missing column the model does not model takes its
    training value (the movement's fill), observed values come back as they
    came.
    """

    def __init__(self, model: Model, columns: Sequence[str] | None = None, **kwargs: Any) -> None:
        self.tracker = Tracker(model, **kwargs)
        label = kwargs.get("label")
        fills = [model.movements[label].fill] if label in model.movements else [mv.fill for mv in model.movements.values()]
        self.map = FrameMap(model, model.skeleton.channels if columns is None else columns, np.mean(fills, axis=0))

    @property
    def columns(self) -> tuple[str, ...]:
        return self.map.columns

    def step(self, frame: np.ndarray, observed: np.ndarray | None = None) -> np.ndarray:
        frame = np.asarray(frame, dtype=np.float64)
        if frame.shape != (len(self.columns),):
            raise DataError(f"a frame holds {len(self.columns)} values, got shape {frame.shape}")
        obs = np.isfinite(frame) if observed is None else np.asarray(observed, dtype=bool) & np.isfinite(frame)
        x, m = self.map.to_model(frame, obs)
        return self.map.to_columns(self.tracker._step(x, m), frame, obs)

    def run(self, frames: np.ndarray, observed: np.ndarray | None = None) -> np.ndarray:
        """:meth:`step` over frames (T, columns) in order: the same frames, the conversions done for all of them at once.

        A frame's conversion to the model's channels and back uses only it
        and the frames before it (angles unwrapped along time, as one frame
        at a time does), so the result is :meth:`step`'s, frame by frame.
        """
        frames = np.asarray(frames, dtype=np.float64)
        if frames.ndim != 2 or frames.shape[1] != len(self.columns):
            raise DataError(f"frames of {len(self.columns)} values expected, got shape {frames.shape}")
        obs = np.isfinite(frames) if observed is None else np.asarray(observed, dtype=bool) & np.isfinite(frames)
        if self.map.coding is not None:  # rotations decoded continuous with the frame written before: one by one
            return np.array([self.step(f, o) for f, o in zip(frames, obs)]).reshape(frames.shape)
        x, m = self.map.to_model_many(frames, obs)
        step = self.tracker._step
        filled = np.empty_like(x)
        for t in range(x.shape[0]):
            filled[t] = step(x[t], m[t])
        return self.map.to_columns_many(filled, frames, obs)

    def predict(self, n: int) -> np.ndarray:
        """The next ``n`` frames of the model's channels (n, C) (see :meth:`Tracker.predict`)."""
        return self.tracker.predict(n)

    def reset(self) -> None:
        self.tracker.reset()
        self.map.reset()


__all__ = [
    "FrameMap", "LatentOnline", "LatentOnlineOptions", "ONLINE", "OnlineMethod", "PPCA", "PhaseEstimate",
    "SkeletonTracker", "Tracker", "WINDOW_SECONDS", "decoder_jacobian", "online_method",
]  # fmt: skip
