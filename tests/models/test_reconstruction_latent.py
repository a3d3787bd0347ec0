"""The ``latent`` reconstruction method: which DMP is its prior, and its periodic residual.

A small autoencoder (a few training steps) on one walk and one run of CMU
subject 35; the walk it fills, 35_07, it never saw. The right leg is missing
from frame 30 on.
"""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import ConfigError
from mocapdmp.core.channels import resolve_channels
from mocapdmp.dmp import DiscreteDMP, RhythmicDMP
from mocapdmp.models import TrainConfig
from mocapdmp.models.reconstruction.latent import Latent, LatentOptions, movement_prior
from mocapdmp.models.reconstruction.method import model_view
from mocapdmp.services import train
from mocapdmp.services.reconstruct import reconstruct

MISSING = dict(missing=["right-leg"], frames="30:", method="latent")
MODEL_NOTE = "latent: the prior is the DMP of movement 'walk'"
UNKNOWN_NOTE = "latent: the motion's movement is not known (no label): a DMP of the recording is the prior"


def small(**kw: object) -> TrainConfig:
    return TrainConfig(model="ae", layers=(16, 4), latent=4, steps=60, n_bases=12, **kw)


@pytest.fixture(scope="module")
def model(cmu35_30fps):
    return train([cmu35_30fps[2], cmu35_30fps[17]], small())


@pytest.fixture(scope="module")
def unseen(cmu35_30fps):
    return cmu35_30fps[7]


_FILLS: dict[tuple, object] = {}


def filled(model, motion, **options):  # type: ignore[no-untyped-def]
    """``reconstruct`` with these options (each combination solved once per session: the solver is deterministic)."""
    key = (id(model), motion.name, motion.label, tuple(sorted(options.items())))
    if key not in _FILLS:
        _FILLS[key] = reconstruct(model, motion, options={k: str(v) for k, v in options.items()}, **MISSING)
    return _FILLS[key]


def missing_mask(result) -> np.ndarray:  # type: ignore[no-untyped-def]
    mask = np.zeros(result.motion.values.shape, dtype=bool)
    a, b = result.frames
    mask[a:b, [result.motion.channels.index(c) for c in result.missing]] = True
    return mask


def test_model_and_fresh_priors_give_different_fills(model, unseen):
    own, fresh = filled(model, unseen, dmp="model"), filled(model, unseen, dmp="fresh")
    mask = missing_mask(own)
    for r in (own, fresh):
        np.testing.assert_array_equal(r.motion.values[~mask], unseen.values[~mask])
        assert np.isfinite(r.motion.values).all()
    # the two priors lead to different paths: the fills differ by more than the solver's precision
    assert np.abs(own.motion.values[mask] - fresh.motion.values[mask]).max() > 1.0


def test_the_note_says_when_the_prior_is_the_movements_dmp(model, unseen):
    assert MODEL_NOTE in filled(model, unseen, dmp="model").notes
    assert not any("prior" in n for n in filled(model, unseen, dmp="fresh").notes)
    # an unlabelled motion and a model of two movements: no movement to take the DMP of
    unlabelled = unseen.replace(label=None)
    r = filled(model, unlabelled, dmp="model")
    assert UNKNOWN_NOTE in r.notes and MODEL_NOTE not in r.notes
    # ... and then the prior is the fresh one: the same fill as asking for it
    np.testing.assert_allclose(r.motion.values, filled(model, unlabelled, dmp="fresh").motion.values, atol=1e-9)


def test_weights_pull_only_the_models_dmp(model, unseen):
    pulled, free = filled(model, unseen, dmp="model"), filled(model, unseen, dmp="model", weights=0)
    mask = missing_mask(pulled)
    assert np.abs(pulled.motion.values[mask] - free.motion.values[mask]).max() > 1.0
    # a fresh DMP has no learned weights to pull towards: the option changes nothing
    np.testing.assert_array_equal(
        filled(model, unseen, dmp="fresh").motion.values, filled(model, unseen, dmp="fresh", weights=0).motion.values
    )


@pytest.mark.parametrize("dmp_type", ["discrete", "rhythmic"])
def test_the_model_prior_is_built_from_the_movements_dmp(cmu35_30fps, dmp_type):
    m = train([cmu35_30fps[2]], small(dmp_type=dmp_type))
    mv = m.movements["walk"]
    assert isinstance(mv.dmp, RhythmicDMP if dmp_type == "rhythmic" else DiscreteDMP)
    T, dt = 50, 1.0 / m.fps
    z = m.encode(m.values_of(cmu35_30fps[7])[:T])
    prior = movement_prior(mv, T, dt, z, None, strength=0.7)
    np.testing.assert_array_equal(prior.w0, mv.dmp.weights_)  # the learned forcing weights are the prior mean
    assert prior.strength == 0.7 and prior.basis.shape == (T, mv.dmp.n_bases)
    assert (prior.alpha, prior.beta) == (mv.dmp.alpha, mv.dmp.beta_)
    if dmp_type == "rhythmic":
        assert prior.goal == "mean"
        # the period the observed channels show, when given, sets the basis's: it repeats every 20 frames
        at = movement_prior(mv, T, dt, z, 20 * dt, strength=0.7).basis
        np.testing.assert_allclose(at[20], at[0], atol=1e-9)
        np.testing.assert_allclose(at[40], at[20], atol=1e-9)
        assert np.abs(at[10] - at[0]).max() > 0.1
    else:
        assert prior.goal == "last"


@pytest.fixture(scope="module")
def view(model, unseen):
    observed = np.isfinite(unseen.values)
    leg = resolve_channels(["right-leg"], unseen.skeleton, among=unseen.channels)
    observed[30:, [unseen.channels.index(c) for c in leg]] = False
    return model_view(model, unseen, observed)


@pytest.fixture(scope="module")
def default_solution(model, view):
    return solve(model, view)


def solve(model, view, **options):  # type: ignore[no-untyped-def]
    return Latent.fit(model, {k: str(v) for k, v in options.items()}).solve(view.values, view.observed, 1.0 / model.fps, "walk")


def test_harmonics_zero_removes_the_periodic_residual(model, view, default_solution):
    missing = ~view.observed
    with_residual, without = default_solution, solve(model, view, harmonics=0)
    assert with_residual.prior == without.prior == "model"
    # the default: the walk's observed channels repeat, so each channel gets a residual, and it matters
    assert with_residual.residual is not None and np.abs(with_residual.residual[missing]).max() > 1.0
    np.testing.assert_allclose(with_residual.values, with_residual.decoded + with_residual.residual, atol=1e-3)
    # harmonics=0: no residual term; what fills the gaps is the decoder's output alone
    assert without.residual is None
    np.testing.assert_array_equal(without.values, without.decoded)
    np.testing.assert_allclose(without.decoded, model.decode(without.z), atol=1e-3)
    assert np.abs(with_residual.values[missing] - without.values[missing]).max() > 1.0


def test_fill_is_the_solution_where_missing(model, view, default_solution):
    sol = default_solution
    out = Latent.fit(model).fill(view.values, view.observed, 1.0 / model.fps, "walk")
    np.testing.assert_array_equal(out.values, np.where(view.observed, view.values, sol.values))
    assert out.notes == sol.notes == (MODEL_NOTE,)


def test_options_out_of_range_are_refused(model):
    for options, text in [
        ({"prior": "-1"}, "option of method latent prior: expected a finite number >= 0, got -1.0"),
        ({"iterations": "0"}, "option of method latent iterations: expected a whole number >= 1, got 0"),
        ({"harmonics": "-2"}, "option of method latent harmonics: expected a whole number >= 0, got -2"),
        ({"anchor": "nan"}, "option of method latent anchor: expected a finite number >= 0, got nan"),
        ({"weights": "inf"}, "option of method latent weights: expected a finite number >= 0, got inf"),
    ]:
        with pytest.raises(ConfigError) as info:
            Latent.fit(model, options)
        assert str(info.value) == text
    with pytest.raises(ConfigError, match="prior: expected a finite number >= 0, got -0.5"):
        Latent.fit(model, LatentOptions(prior=-0.5))  # an Options object is checked too
    assert Latent.fit(model, {"prior": "0", "harmonics": "0", "anchor": "none"}).options.prior == 0.0


@pytest.mark.parametrize("rhythmic", [False, True])
def test_the_prior_residual_and_its_adjoint(model, unseen, rhythmic):
    """The DMP prior's residual is affine in the path and its adjoint is the transpose of its linear part.

    ``r(a Z1 + b Z2) - r(0) == a (r(Z1) - r(0)) + b (r(Z2) - r(0))`` and
    ``<r(Z) - r(0), G> == <Z, adjoint(G)>`` for random paths: the solver's
    gradient of the prior term, ``2 adjoint(r)``, is then exact.
    """
    from mocapdmp.models.reconstruction.latent import fresh_prior

    T, dt = 60, 1.0 / model.fps
    prior = fresh_prior(model, T, dt, 1.1 if rhythmic else None, harmonics=2)
    residual = prior.smoother()
    rng = np.random.default_rng(0)
    Z, Z2, G = rng.normal(size=(3, T, 4))
    r, adjoint = residual(Z)
    r0 = residual(np.zeros_like(Z))[0]
    np.testing.assert_allclose(residual(2.0 * Z - 0.5 * Z2)[0] - r0, 2.0 * (r - r0) - 0.5 * (residual(Z2)[0] - r0), atol=1e-9)
    lhs, rhs = np.sum((r - r0) * G), np.sum(Z * adjoint(G))
    assert abs(lhs - rhs) <= 1e-9 * (abs(lhs) + 1.0)


@pytest.mark.parametrize("options", [{}, {"dmp": "fresh", "anchor": 5.0}, {"harmonics": 0}])
def test_the_objective_gradient_is_exact(model, view, options):
    """The solver's gradient (decoder pullback, prior adjoint, residual, anchor) against central differences."""
    latent = Latent.fit(model, {k: str(v) for k, v in options.items()})
    objective, x0, _ = latent.problem(view.values, view.observed, 1.0 / model.fps, "walk")
    rng = np.random.default_rng(0)
    theta = x0 + 0.1 * rng.normal(size=x0.shape)  # away from the start, where every term has a slope
    _, grad = objective(theta)
    for _ in range(3):
        d = rng.normal(size=theta.shape)
        eps = 1e-6
        slope = (objective(theta + eps * d)[0] - objective(theta - eps * d)[0]) / (2 * eps)
        np.testing.assert_allclose(grad @ d, slope, rtol=1e-5)
