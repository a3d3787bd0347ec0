r"""Feet, floor and joint limits solved where the motion is made: in the model's latent space.

Earlier versions bent joint angles after the decoder (a post-process of
leg IK, removed: measured from outside, it made reconstructions worse and
broke joint limits); here the constraints are solved through the decoder,
as goal poses are. The
unknowns are the latent trajectory ``Z`` (T, K) the draft was decoded
from, a smooth correction ``d`` (T, 3) of the body root's translation and
a small, smooth joint-space residual ``E`` (T, C) for what the latent path
cannot reach (a 5-dimensional space holds every pose of the training
movements, not every placement of a foot). With ``X = decode(Z) + E``
(the modelled channels), the body's foot points
``x_p(t)`` by differentiable forward kinematics (:class:`~mocapdmp.core.fk.Kinematics`,
on ``X``, the draft's other channels and the root moved by ``d``), their
heights ``h_p = (x_p . e_up - floor)`` in metres and the learned
probability ``c_p(t)`` that point ``p`` is in contact (the movement's
contact pattern at the frame's phase, from the training motions:
:mod:`mocapdmp.core.contact_pattern`), L-BFGS minimises

.. math::

    E = w_x \frac{1}{TC} \sum \Big(\frac{X - X_0}{\sigma}\Big)^2
      + w_f \frac{1}{TP} \sum \mathrm{relu}(-h)^2 / s_f^2
      + w_r \frac{1}{TP} \sum c\,\mathrm{relu}(h - r - b)^2 / s_f^2
      + \frac{1}{TP} \sum \big(w_s c_t c_{t+1} + w_k (1 - c_t c_{t+1}) n_t n_{t+1}\big)
        \lVert x^h_{t+1} - x^h_t \rVert^2 / s_s^2
      + w_l \frac{1}{TC} \sum \mathrm{relu}(X - \overline{X})^2 + \mathrm{relu}(\underline{X} - X)^2
      + w_j \frac{1}{TC} \sum \mathrm{relu}(|\Delta X| - \Delta_{max})^2
      + w_z \frac{1}{TK} \sum \lVert \Delta^2 (Z - Z_0) \rVert^2 / \sigma_z^2
      + w_d \frac{1}{T} \big(\sum \lVert \Delta^2 d \rVert^2 / s_d^2 + \epsilon \sum \lVert \Delta d \rVert^2 / s_d^2\big)
      + \frac{1}{TC} \sum w_e (E / \sigma)^2 + w_{e2} (\Delta^2 E / \sigma)^2
      + w_b B

term by term: stay near the model's free output ``X_0`` (in units of each
channel's training spread ``sigma``); no foot point below the floor; a
planted point at most :data:`REST_BAND` ``b`` above its rest height ``r`` (the training
data's 5th percentile) and not sliding (``x^h`` its horizontal position), and a point
that is not planted not skimming the floor (``n``: a smoothstep from 1 at
the floor to 0 at :data:`CLEARANCE`, :func:`closeness`:
a swinging foot close to the floor moves slowly or rises); the joint
limits (ASF: the skeleton's limits widened by how far the training trials
go beyond them; BVH, which has none: the training range of each coded
rotation channel plus :data:`BVH_MARGIN`); no change between frames larger
than the training motions' largest (:func:`_max_steps`); second differences of ``Z``
close to the free output's (no new jumps); a smooth root correction, with
a weak pull on its velocity so the travel keeps its speed unless the feet
need otherwise; and a residual that costs thirty times the data term per
unit, and more where it bends, so the latent path does what it can first; and balance ``B``
(:mod:`mocapdmp.models.balance`): the share of the body's change of momentum
that the planted feet, pushing inside the friction cone, could not give
(in a flight, all of it but gravity's), in body weights, so the motion is
one a body could perform. The scales are :data:`SCALES` (the differences between frames
in them and in the smoothness terms are meant at 30 fps: a 120 fps motion pays the same for the same
speeds and accelerations), the weights
:class:`ConstraintWeights`; the gradient is exact (the decoder's
``decode_vjp`` and the kinematics' VJP: tested against central
differences).

Nothing here looks at contacts detected on the output: where the feet
are planted comes from the model (its contact pattern), and whether the
result has its feet on the floor is measured elsewhere
(:mod:`mocapdmp.core.measures`), from the training data's floor.
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from ..core.fk import Kinematics
from ..core.measures import Baseline
from ..core.motion import Motion
from .draft import Draft
from .balance import Balance
from .grounding import contacts_off
from .minimise import minimise
from .model import Model
from .rootmotion import DERIVED, travel_axes

SCALES = {"floor": 0.01, "slide": 0.005, "root": 0.01}
"""Metres: a centimetre below the floor or off the rest height, 5 mm of sliding per frame, a centimetre of root
correction's second difference, each cost as much as one normalised unit of the data term; the per-frame ones at
:data:`SCALE_RATE` (at another frame rate they are the same speed, 0.15 m/s, and acceleration, 9 m/s^2)."""
SCALE_RATE = 30.0
"""Frames per second at which :data:`SCALES`' per-frame lengths are meant (a 120 fps motion's step of a sliding
foot is a quarter of a 30 fps one's at the same speed: held to 5 mm a frame, it could slide four times as fast)."""
LIMIT_INSIDE = 0.1
"""Degrees inside an ASF limit the constraint aims for: a soft penalty leaves what it balances just beyond its edge."""
BVH_MARGIN = 5.0
"""Degrees of coded rotation a BVH model's output may go beyond its training range."""
SLIDE_TOLERANCE = 0.1
"""Metres per second a planted foot point may move horizontally before it counts as sliding (CMU subject 35's stance
feet roll at about this at 30 fps: heel, ball and toe do not all hold still at once)."""
REST_BAND = 0.02
"""Metres a planted foot point may sit above its rest height (a stance foot rolls: heel, then ball, then toe)."""
ROOT_SCALE = 0.1
"""Metres: the root correction's typical size, the unit :func:`solve` moves it in."""
RESIDUAL_SCALE = 3.0
"""The joint-space residual's typical size in each channel's training spread, the unit :func:`solve` moves it in.

L-BFGS starts from the identity: unknowns in units of their typical size
(the latent path in its spread, the root in 10 cm, the residual in three
spreads) make that a good start. In skeleton units (centimetres on Bandai)
the 150 iterations stopped far from the optimum: the tuning trials' root
residual over its allowance was 0.50 against 0.33 (docs/benchmarks.md,
tune_constraints, the solver rows), and the Bandai walk of the physics
section skated at 0.71 m/s against 0.19 (its earlier and current runs).
"""
CLEARANCE = 0.04
"""Metres: a foot point that is not planted and lower than this over the floor is skimming it when it moves
(the cost of its horizontal step grows as it gets lower)."""
STEP_SLACK = 0.2
"""Degrees per frame a channel may change beyond the training motions' largest step (the measure allows 1)."""


@dataclass(frozen=True)
class ConstraintWeights:
    """The weights of the terms of the objective (see the module docstring).

    ``root`` and ``slide`` were chosen by the dynamics of generated walks and
    runs (MuJoCo's root residual, every kinematic check kept) on a model of
    trials no benchmark reports: ``benchmarks/tune_constraints.py``. An
    ASF skeleton's joint limits are the joints' declared ranges, meant as
    hard (``limits``): at 100 the quadratic penalty left a walk-to-run
    transition 0.35 degrees beyond rfemur.rx's limit in one frame
    (docs/benchmarks.md, physics); at 10000 it holds, and on the tuning
    model every check is as it was (tune_constraints.py's last row). BVH
    has no joint limits: a BVH model's coded rotations keep their training
    range plus a margin, a statistical bound held as softly as before
    (``training_range``). ``balance`` and ``skim`` were chosen the same way
    afterwards (tune_constraints.py's last rows): the balance term halves
    the root residual of the tuning walk and run and more; at ``skim`` 1 the
    per-channel DMP kinds' swinging feet, pushed to balance the body, skimmed
    the floor at up to 0.28 m/s, and with the skimming term's smooth ramp
    (:func:`closeness`) at 3 still 0.26 m/s, so 10 was chosen; since the
    solver moves its unknowns in their own units (:data:`ROOT_SCALE`), 3
    and 10 both keep the dmp kinds' feet and score alike (its rows).
    """

    data: float = 1.0
    floor: float = 30.0
    rest: float = 1.0
    slide: float = 1.0
    slide_tolerance: float = SLIDE_TOLERANCE
    skim: float = 10.0
    limits: float = 10000.0
    training_range: float = 100.0
    steps: float = 100.0
    smooth: float = 1.0
    root: float = 3.0
    root_speed: float = 0.01
    residual: float = 30.0
    residual_smooth: float = 300.0
    balance: float = 300.0


PLANTED = (0.3, 0.7)
"""A foot point counts as planted from not at all (probability 0.3 and below) to fully (0.7 and above)."""


def planted(probability: np.ndarray) -> np.ndarray:
    """How much each foot point is held planted (0 to 1), from its learned contact probability (T, P).

    The pattern's probability is a smooth estimate (a kernel regression over
    the training frames): near touch-down and lift-off it passes through
    intermediate values, where holding the point half planted would keep it
    down longer than the training motions did. The ramp :data:`PLANTED`
    sharpens it.
    """
    lo, hi = PLANTED
    return np.clip((np.asarray(probability, dtype=np.float64) - lo) / (hi - lo), 0.0, 1.0)


RECONSTRUCTION_WEIGHTS = ConstraintWeights(rest=0.0, slide=0.0, skim=0.0, balance=0.0)
"""A reconstruction's constraints: the floor, the joint limits and the steps (see :func:`constrain_fill`); its body
moved as it was captured (the observed root and joints), so the balance term, which moves a body to where a floor
could carry it, is not one of them."""


@dataclass(frozen=True)
class Scene:
    """What the constraints act on, ``T`` frames at ``fps``.

    Attributes
    ----------
    z0 : ndarray, shape (T, K)
        The latent trajectory to start from.
    start : ndarray, shape (T, C)
        The modelled channels' values there: the channels move by
        ``decode(Z) - decode(z0)`` from them (generation: ``decode(z0)``
        itself; reconstruction: a method's fill).
    others : ndarray, shape (T, len(other_channels))
        The skeleton's other channels (root, fill), in :func:`other_channels` order.
    contacts : ndarray, shape (T, P), or None
        The learned contact probabilities of the baseline's foot points.
    fps : float
    travels : bool
        Whether the root travels (learned or observed travel); a walk on the
        spot keeps only the floor and the limits.
    fixed : ndarray of bool, shape (T, C), or None
        Entries that may not change (a reconstruction's observed ones), with their values in ``fixed_values``.
    fixed_values : ndarray, shape (T, C), or None
    root : bool
        Whether the root's translation may be corrected.
    free_weight : float
        The data term's weight on the entries that may change, relative to the fixed ones' (a reconstruction's
        missing entries follow the method's fill only loosely: the observed body and the feet decide).
    """

    z0: np.ndarray
    start: np.ndarray
    others: np.ndarray
    contacts: np.ndarray | None
    fps: float
    travels: bool = True
    fixed: np.ndarray | None = None
    fixed_values: np.ndarray | None = None
    root: bool = True
    free_weight: float = 1.0


@dataclass(frozen=True)
class Problem:
    """A latent-space constraint problem: ``objective(theta)`` and what ``theta`` means."""

    objective: Callable[[np.ndarray], tuple[float, np.ndarray]]
    x0: np.ndarray
    channels: Callable[[np.ndarray], np.ndarray]
    """``channels(theta)``: the modelled channels (T, C) at ``theta`` (fixed entries as they are)."""
    root: Callable[[np.ndarray], np.ndarray]
    """``root(theta)``: the root's correction (T, 3) along the axes ``travel_axes`` names (across, up, along)."""
    scale: np.ndarray
    """Each unknown's typical size (:func:`solve` moves ``theta / scale``): the latent path's spread, a
    :data:`ROOT_SCALE` of root, :data:`RESIDUAL_SCALE` of each channel's training spread."""


def modelled_channels(model: Model) -> list[str]:
    """The model's channels the constraints move (every one but the derived root speeds of old models)."""
    return [c for c in model.channels if c not in DERIVED]


def other_channels(model: Model) -> list[str]:
    """The skeleton channels that are not modelled (nor coded by the model): inputs of the kinematics as data."""
    covered = set(model.coding.channels) if model.coding is not None else set()
    modelled = set(modelled_channels(model))
    return [c for c in model.skeleton.channels if c not in covered and c not in modelled]


def _max_steps(model: Model, baseline: Baseline, fps: float) -> np.ndarray:
    """Per modelled channel, the largest change between consecutive frames at ``fps`` the training motions show.

    ASF: the baseline's largest step of each judged channel (at its frame
    rate, scaled to ``fps``) plus :data:`STEP_SLACK`; BVH's coded channels:
    of the training frames' steps, the largest once as many are left out as
    there are boundaries between demonstrations (the frames are the
    demonstrations end to end, and a step across a boundary is not a step:
    at most that many steps can be larger than the largest real one, so
    this is at most it), plus the slack; infinite where unknown. (A 99.9th
    percentile let the boundaries in: on the physics section's Bandai model,
    17 boundaries in 3,371 steps, it allowed the neck 13.9 degrees a frame
    where the trials move it 5.5 at most.)
    """
    C = len(model.channels)
    out = np.full(C, np.inf)
    to_unit = np.pi / 180.0 if model.skeleton.units.angle == "rad" else 1.0
    if model.coding is None:
        judged = {c: i for i, c in enumerate(baseline.channels)}
        for j, c in enumerate(model.channels):
            i = judged.get(c)
            if i is not None and np.isfinite(baseline.max_step[i]):
                out[j] = (baseline.max_step[i] * baseline.fps / fps + STEP_SLACK) * to_unit
    elif model.training_frames is not None:
        steps = np.abs(np.diff(np.asarray(model.training_frames), axis=0))
        coded = [j for j, c in enumerate(model.channels) if c.rsplit(".", 1)[-1] in ("vx", "vy", "vz")]
        boundaries = max(sum(max(len(model.movement(label).names), 1) for label in model.labels) - 1, 0)
        if boundaries < len(steps):
            kept = np.sort(steps[:, coded], axis=0)[len(steps) - 1 - boundaries]
            out[coded] = kept * model.fps / fps + STEP_SLACK
    return out


def _limits(model: Model, baseline: Baseline, columns: list[int]) -> tuple[np.ndarray, np.ndarray]:
    """Per modelled channel (``columns`` of the FK inputs that are modelled) the range its values should keep."""
    C = len(model.channels)
    low, high = np.full(C, -np.inf), np.full(C, np.inf)
    if model.coding is None:
        to_unit = np.pi / 180.0 if model.skeleton.units.angle == "rad" else 1.0
        judged = {c: i for i, c in enumerate(baseline.channels)}
        for j, c in enumerate(model.channels):
            i = judged.get(c)
            if i is not None and np.isfinite(baseline.lower[i]) and np.isfinite(baseline.upper[i]):
                low[j] = (baseline.lower[i] - baseline.allowance[i] + LIMIT_INSIDE) * to_unit
                high[j] = (baseline.upper[i] + baseline.allowance[i] - LIMIT_INSIDE) * to_unit
    elif model.training_frames is not None:
        frames = np.asarray(model.training_frames)
        coded = [j for j, c in enumerate(model.channels) if c.rsplit(".", 1)[-1] in ("vx", "vy", "vz")]
        low[coded] = frames[:, coded].min(axis=0) - BVH_MARGIN
        high[coded] = frames[:, coded].max(axis=0) + BVH_MARGIN
    return low, high


def closeness(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """How close each foot point is to the floor for the skimming term (1 on or below it, 0 from
    :data:`CLEARANCE` up), and its derivative against ``h`` (metres).

    A smoothstep ``u^2 (3 - 2 u)`` of ``u = clip(1 - h / CLEARANCE, 0, 1)``:
    continuously differentiable, so the objective is too. A linear ramp's
    kink at ``CLEARANCE`` parks swinging points exactly there, where the
    gradient L-BFGS sees is one side's: on a Bandai run it stopped the
    solver 44 iterations in with toes 84 mm under the floor.
    """
    u = np.clip(1.0 - np.asarray(h, dtype=np.float64) / CLEARANCE, 0.0, 1.0)
    return u * u * (3.0 - 2.0 * u), -6.0 * u * (1.0 - u) / CLEARANCE


def build_problem(model: Model, scene: Scene, baseline: Baseline, weights: ConstraintWeights = ConstraintWeights()) -> Problem:
    """The objective of the module docstring for ``scene``."""
    sk = model.skeleton
    Z0 = np.asarray(scene.z0, dtype=np.float64)
    T, K = Z0.shape
    modelled = modelled_channels(model)
    mcols = [model.channels.index(c) for c in modelled]
    # the balance term reads the whole body (the feet first); a walk on the spot has no floor to push it
    balance = None
    if weights.balance > 0 and scene.travels and scene.contacts is not None:
        balance = Balance.of(sk, baseline.points, up=baseline.up, horizontal=baseline.horizontal,
                             floor=baseline.floor, metres_per_unit=baseline.metres_per_unit, fps=scene.fps)  # fmt: skip
    points = baseline.points if balance is None else balance.names
    kin = Kinematics(sk, modelled + other_channels(model), points=points, coding=model.coding)
    base = np.zeros((T, len(kin.channels)))
    base[:, len(modelled):] = scene.others
    across, up_ch, along = travel_axes(sk)
    root_cols = [kin.channels.index(c) if c in kin.channels else -1 for c in (across, up_ch, along)]
    D0 = model.decode(Z0)[:, mcols]
    F = np.asarray(scene.start, dtype=np.float64)
    fixed = np.zeros(F.shape, dtype=bool) if scene.fixed is None else np.asarray(scene.fixed, dtype=bool)
    fixed_values = F if scene.fixed_values is None else np.asarray(scene.fixed_values, dtype=np.float64)
    free = (~fixed).astype(np.float64)
    data_weight = np.where(fixed, 1.0, scene.free_weight)
    _, std = model.normaliser
    std = std[mcols]
    low, high = _limits(model, baseline, mcols)
    low, high = low[mcols], high[mcols]
    w_limits = weights.limits if model.coding is None else weights.training_range  # ASF: joint limits; BVH: ranges
    max_step = _max_steps(model, baseline, scene.fps)[mcols]
    mpu = baseline.metres_per_unit
    up, hor = baseline.up, baseline.horizontal
    rest = np.asarray(baseline.rest, dtype=np.float64)
    c = np.zeros((T, len(baseline.points))) if scene.contacts is None else planted(scene.contacts)
    # a walk on the spot slides its planted feet by design: only the floor and limits hold, and the root may only rise
    travels = scene.travels
    pair = c[1:] * c[:-1] if travels else np.zeros((max(T - 1, 0), c.shape[1]))
    if not travels:
        c = np.zeros_like(c)
    held = c > 0  # the points the balance term lets the floor push
    warm: list[np.ndarray | None] = [None]  # the floor's last least-squares residuals: the next call starts there
    free_root = np.array([travels, True, travels], dtype=np.float64) * float(scene.root)
    P = len(baseline.points)
    C = len(mcols)
    sz = float(np.var(Z0)) + 1e-9
    d2Z0 = np.diff(Z0, 2, axis=0)
    per_frame = SCALE_RATE / scene.fps
    sf, ss, sd = SCALES["floor"], SCALES["slide"] * per_frame, SCALES["root"] / mpu * per_frame**2
    w = weights
    n_z, n_d = T * K, T * 3

    def split(theta: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        return theta[:n_z].reshape(T, K), theta[n_z : n_z + n_d].reshape(T, 3), theta[n_z + n_d :].reshape(T, C)

    def compose(D: np.ndarray, E: np.ndarray) -> np.ndarray:
        return np.where(fixed, fixed_values, F + D - D0 + E)

    def inputs(X: np.ndarray, d: np.ndarray) -> np.ndarray:
        v = base.copy()
        v[:, : len(modelled)] = X
        for k, col in enumerate(root_cols):
            if col >= 0:
                v[:, col] += d[:, k]
        return v

    def objective(theta: np.ndarray) -> tuple[float, np.ndarray]:
        Z, d, E = split(theta)
        Dall, pull = model.decode_vjp(Z)
        D = Dall[:, mcols]
        X = compose(D, E)
        body, fk_pull = kin.vjp(inputs(X, d))
        pos = body[:, :P]
        # stay near the start: the decoder's move, every channel (a fixed entry still ties Z to the body)
        r = (D - D0) / std
        loss = w.data * float(np.sum(data_weight * r * r)) / (T * C)
        gD = 2.0 * w.data * data_weight * r / std / (T * C)
        gX = np.zeros_like(X)
        # feet: below the floor, off the rest height where planted, sliding where planted, skimming where not
        h = (pos[..., up] - baseline.floor) * mpu
        below = np.minimum(h, 0.0)
        off = np.maximum(h - rest - REST_BAND, 0.0)  # a planted point may sit up to REST_BAND above its rest height
        loss += (w.floor * float(np.sum(below**2)) + w.rest * float(np.sum(c * off**2))) / (sf**2 * T * P)
        G = np.zeros_like(body)
        if balance is not None:
            bv = balance.evaluate(body, held, start=warm[0])
            warm[0] = bv.residual
            loss += w.balance * bv.value
            G += w.balance * bv.grad
        G[:, :P, up] += (2.0 * w.floor * below + 2.0 * w.rest * c * off) * mpu / (sf**2 * T * P)
        if T > 1:
            step = (pos[1:][..., hor] - pos[:-1][..., hor]) * mpu
            step2 = np.sum(step**2, axis=-1)
            near, dnear = closeness(h)
            both_low = near[1:] * near[:-1]
            skim = (1.0 - pair) * both_low if travels else np.zeros_like(pair)
            # a planted point may roll at up to SLIDE_TOLERANCE (as the training motions' stance feet do)
            length = np.sqrt(step2 + 1e-18)
            excess = np.maximum(length - w.slide_tolerance / scene.fps, 0.0)
            loss += float(np.sum(w.slide * pair * excess**2 + w.skim * skim * step2)) / (ss**2 * T * P)
            gs = (2.0 * (w.slide * pair * excess / length)[..., None] + 2.0 * (w.skim * skim)[..., None]) * step
            gs *= mpu / (ss**2 * T * P)
            G[1:, :P, hor] += gs
            G[:-1, :P, hor] -= gs
            if travels:
                gh = w.skim * (1.0 - pair) * step2 / (ss**2 * T * P)  # d/d both_low
                G[1:, :P, up] += gh * near[:-1] * dnear[1:] * mpu
                G[:-1, :P, up] += gh * near[1:] * dnear[:-1] * mpu
        # joint limits
        over, under = np.maximum(X - high, 0.0), np.minimum(X - low, 0.0)
        loss += w_limits * float(np.sum(over**2 + under**2)) / (T * C)
        gX += 2.0 * w_limits * (over + under) / (T * C)
        # no step between frames larger than the training motions'
        if T > 1:
            dX = np.diff(X, axis=0)
            jump = np.sign(dX) * np.maximum(np.abs(dX) - max_step, 0.0)
            loss += w.steps * float(np.sum(jump**2)) / (T * C)
            gj = 2.0 * w.steps * jump / (T * C)
            gX[1:] += gj
            gX[:-1] -= gj
        gV = fk_pull(G)
        gX += gV[:, : len(modelled)]
        gD += gX * free  # X moves with D (and E) where it is not fixed
        # the joint-space residual: what the latent path cannot reach, small and smooth
        q = E / std
        loss += w.residual * float(np.sum(q * q)) / (T * C)
        gE = gX * free + 2.0 * w.residual * q / std / (T * C)
        if T > 2:
            e2 = np.diff(E, 2, axis=0) / (std * per_frame**2)  # bending per SCALE_RATE frame, at any frame rate
            loss += w.residual_smooth * float(np.sum(e2 * e2)) / (T * C)
            g2 = 2.0 * w.residual_smooth * e2 / (std * per_frame**2) / (T * C)
            gE[:-2] += g2
            gE[1:-1] -= 2.0 * g2
            gE[2:] += g2
        gE *= free
        gZ = np.zeros_like(Z)
        # no new jumps in the latent path
        if T > 2:
            e = (np.diff(Z, 2, axis=0) - d2Z0) / per_frame**2
            loss += w.smooth * float(np.sum(e * e)) / (T * K * sz)
            ge = 2.0 * w.smooth * e / (T * K * sz) / per_frame**2
            gZ[:-2] += ge
            gZ[1:-1] -= 2.0 * ge
            gZ[2:] += ge
        # a smooth root correction that keeps the speed
        gd = np.stack([gV[:, col] if col >= 0 else np.zeros(T) for col in root_cols], axis=1)
        if T > 2:
            a2 = np.diff(d, 2, axis=0)
            loss += w.root * float(np.sum(a2 * a2)) / (T * sd**2)
            ga = 2.0 * w.root * a2 / (T * sd**2)
            gd[:-2] += ga
            gd[1:-1] -= 2.0 * ga
            gd[2:] += ga
        if T > 1:
            a1 = np.diff(d, axis=0)
            sv = sd / per_frame  # a speed: one frame's step at SCALE_RATE
            loss += w.root_speed * float(np.sum(a1 * a1)) / (T * sv**2)
            g1 = 2.0 * w.root_speed * a1 / (T * sv**2)
            gd[:-1] -= g1
            gd[1:] += g1
        gd *= free_root
        gDall = np.zeros_like(Dall)
        gDall[:, mcols] = gD
        gZ += pull(gDall)
        return loss, np.concatenate([gZ.ravel(), gd.ravel(), gE.ravel()])

    def channels(theta: np.ndarray) -> np.ndarray:
        Z, _, E = split(theta)
        return compose(model.decode(Z)[:, mcols], E)

    def root(theta: np.ndarray) -> np.ndarray:
        return split(theta)[1] * free_root

    x0 = np.concatenate([Z0.ravel(), np.zeros(n_d + T * C)])
    scale = np.concatenate([np.full(n_z, np.sqrt(sz)), np.full(n_d, ROOT_SCALE / mpu),
                            np.tile(RESIDUAL_SCALE * std, T)])  # fmt: skip
    return Problem(objective=objective, x0=x0, channels=channels, root=root, scale=scale)


def solve(model: Model, scene: Scene, baseline: Baseline, weights: ConstraintWeights = ConstraintWeights(),
          iterations: int = 150) -> tuple[np.ndarray, np.ndarray]:  # fmt: skip
    """The constrained modelled channels (T, C) and root correction (T, 3) of ``scene``."""
    problem = build_problem(model, scene, baseline, weights)
    x0, S = problem.x0, problem.scale

    def scaled(u: np.ndarray) -> tuple[float, np.ndarray]:
        loss, grad = problem.objective(x0 + S * u)
        return loss, grad * S

    theta = x0 + S * minimise(scaled, np.zeros_like(x0), iterations)
    return problem.channels(theta), problem.root(theta)


@dataclass(frozen=True)
class Constraints:
    """The pipeline step: solve the draft's latent trajectory and root for the constraints (module docstring).

    A draft without a latent trajectory (a reconstruction: its constraints
    are the ``latent`` method's) or a model without a baseline (trained
    before it, or feet mocapdmp does not know) passes unchanged, with a note.
    """

    weights: ConstraintWeights = ConstraintWeights()
    iterations: int = 150

    def __call__(self, model: Model, draft: Draft) -> Draft:
        grounding = model.grounding
        baseline = None if grounding is None else grounding.baseline
        if baseline is None:
            return draft.noted(contacts_off(grounding) if grounding is None or grounding.ground is None else
                               "contacts are off: the model was trained before mocapdmp learned its contact patterns "
                               "(train it again)")  # fmt: skip
        if draft.z is None:
            return draft
        notes = []
        if draft.travel is None and DERIVED[0] not in model.channels:
            notes.append("the root is in place (a walk on the spot): only the floor and the joint limits are kept, "
                         "planted feet slide by design")  # fmt: skip
        elif draft.contacts is None:
            notes.append("the movement has no contact pattern: only the floor and the joint limits are kept")
        motion = draft.motion
        mcols = [model.channels.index(c) for c in modelled_channels(model)]
        scene = Scene(
            z0=draft.z, start=model.decode(draft.z)[:, mcols], contacts=draft.contacts, fps=motion.fps,
            others=motion.values[:, [motion.channels.index(c) for c in other_channels(model)]],
            travels=draft.travel is not None or DERIVED[0] in model.channels,
        )  # fmt: skip
        X, d = solve(model, scene, baseline, self.weights, self.iterations)
        solved = motion.replace(values=with_channels(model, motion, X, d))
        return dataclasses.replace(draft, motion=solved, raw=draft.before).noted(*notes)


def with_channels(model: Model, motion: Motion, X: np.ndarray, d: np.ndarray | None = None) -> np.ndarray:
    """``motion``'s values (every skeleton channel) with the modelled channels from ``X`` and the root moved by ``d``.

    A BVH model's coded rotations become Euler angles on the branch of the
    motion's first frame.
    """
    sk = model.skeleton
    index = sk.channel_index
    source = model.source_channels
    plain = [j for j, ch in enumerate(source) if ch in index]
    cols = [index[source[j]] for j in plain]
    first = motion.values[0, cols] if model.coding is not None else None
    full = np.zeros((X.shape[0], len(model.channels)))
    full[:, [model.channels.index(c) for c in modelled_channels(model)]] = X
    out = np.array(motion.values, dtype=np.float64)
    out[:, cols] = model.map.to_source(full, start=first)[:, plain]
    if d is not None:
        for k, ch in enumerate(travel_axes(sk)):
            if ch:
                out[:, index[ch]] += d[:, k]
    return out


def constrain_fill(
    model: Model,
    values: np.ndarray,
    observed: np.ndarray,
    filled: np.ndarray,
    others: np.ndarray,
    fps: float,
    label: str | None,
    *,
    weights: ConstraintWeights | None = None,
    iterations: int = 150,
    free_weight: float = 1.0,
) -> tuple[np.ndarray, tuple[str, ...]]:
    """A reconstruction's fill, solved for the feet and limits in latent space: only the missing entries change.

    ``values``, ``observed`` and ``filled`` are the model's channels (T, C)
    at its frame rate (what a method saw and what it returned); ``others`` the
    trial's other skeleton channels there (:func:`other_channels`: its root,
    observed). The trial's phase comes from the filled frames
    (:func:`mocapdmp.models.inference.trial_phases`), the contacts from the
    movement's pattern there; the root is the trial's and does not move.

    ``weights`` default to :data:`RECONSTRUCTION_WEIGHTS`: the floor, the
    joint limits and the steps between frames, which only ever remove what
    a fill got physically wrong. Holding planted feet still and at their
    rest height as well (:class:`ConstraintWeights`' defaults, as
    generation does) made the missing right leg of the validation walks
    35_31 and 35_32 worse, not better (2.45 and 2.67 against 2.30 and 2.67
    degrees; 0.1 to 0.3 m/s of slide allowed: 2.30 to 2.39 and 2.63 to 2.71):
    a still foot does not say where it stands, and the pattern's timing is
    an average, so they are not the default here.
    """
    from .inference import trial_phases

    grounding = model.grounding
    baseline = None if grounding is None else grounding.baseline
    if baseline is None:
        return filled, (contacts_off(grounding) if grounding is None or grounding.ground is None else
                        "contacts are off: the model was trained before mocapdmp learned its contact patterns",)  # fmt: skip
    if any(c in DERIVED for c in model.channels):
        return filled, ("contacts are off: a model with the root's speeds as channels (trained before travel DMPs)",)
    if not np.isfinite(others).all():
        return filled, ("contacts are off: the root or another channel the model does not model is missing too",)
    movements = model.movements
    mv = movements.pick(label if label in movements else None) if (label in movements or len(movements) == 1) else None
    notes: list[str] = []
    contacts = None
    if mv is not None and mv.label in grounding.patterns:  # type: ignore[union-attr]
        if mv.rhythmic:
            phases = trial_phases(model, filled, mv.label)
        else:
            phases = np.linspace(0.0, 1.0, filled.shape[0])
        contacts = grounding.patterns[mv.label].probability(phases)  # type: ignore[union-attr]
    else:
        notes.append("the motion's movement is not known (no label): only the floor and the joint limits are kept")
    mcols = [model.channels.index(c) for c in modelled_channels(model)]
    if contacts is not None:
        baseline, offset = trial_floor(model, baseline, np.asarray(observed, dtype=bool)[:, mcols], filled[:, mcols],
                                       others, contacts)  # fmt: skip
        if offset is not None:
            notes.append(f"contacts: this trial's floor is {offset * 1000:+.1f} mm from the training data's "
                         "(from its observed feet where they are planted)")  # fmt: skip
    scene = Scene(
        z0=model.encode(filled), start=filled[:, mcols], others=others, contacts=contacts, fps=fps,
        fixed=np.asarray(observed, dtype=bool)[:, mcols], fixed_values=np.asarray(values, dtype=np.float64)[:, mcols],
        root=False, free_weight=free_weight,
    )  # fmt: skip
    X, _ = solve(model, scene, baseline, RECONSTRUCTION_WEIGHTS if weights is None else weights, iterations)
    out = np.array(filled, dtype=np.float64)
    out[:, mcols] = X
    return out, tuple(notes)


def trial_floor(
    model: Model, baseline: Baseline, observed: np.ndarray, values: np.ndarray, others: np.ndarray, contacts: np.ndarray
) -> tuple[Baseline, float | None]:
    """The baseline with its floor moved to a trial's own (metres moved, or None where no foot tells).

    Recordings of one subject differ in where their floor lies (CMU
    subject 35's trials by 10 mm and more). A foot point whose channels are
    all observed in the trial shows it: the median, over the frames where
    the movement's pattern has it planted, of its height above its rest
    height. Without such a point the training floor stays.
    """
    modelled = modelled_channels(model)
    kin = Kinematics(model.skeleton, modelled + other_channels(model), coding=model.coding)
    chains = _point_channels(kin, baseline.points, modelled)
    seen = [p for p, chans in enumerate(chains) if chans and observed[:, chans].all()]
    held = planted(contacts) > 0.99
    if not seen or not held[:, seen].any():
        return baseline, None
    pos = Kinematics(model.skeleton, modelled + other_channels(model), points=baseline.points,
                     coding=model.coding).positions(np.concatenate([values, others], axis=1))  # fmt: skip
    h = (pos[..., baseline.up] - baseline.floor) * baseline.metres_per_unit - np.asarray(baseline.rest)[None]
    offset = float(np.median(h[:, seen][held[:, seen]]))
    return dataclasses.replace(baseline, floor=baseline.floor + offset / baseline.metres_per_unit), offset


def _point_channels(kin: Kinematics, points: tuple[str, ...], modelled: list[str]) -> list[list[int]]:
    """For each point, the modelled channels (columns) of the joints on its chain from the root (empty: unknown)."""
    from ..core.kinematics import forward_kinematics  # noqa: F401 - the Pose names are the kinematics' own

    names = kin.all_names
    parents = _parents(kin.skeleton)
    out = []
    for p in points:
        chain, i = set(), names.index(p)
        while i >= 0:
            chain.add(names[i])
            i = parents[i]
        out.append([j for j, c in enumerate(modelled) if c.rsplit(".", 1)[0] in chain])
    return out


def _parents(sk: object) -> list[int]:
    from ..core.fk import _tree

    return _tree(sk)[1]  # type: ignore[arg-type]
