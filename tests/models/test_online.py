"""Online reconstruction: each frame from the past alone, for every method and model kind.

Tiny models on two CMU subject-35 walks at 30 fps (35_02, 35_03); the walk
they fill, 35_07 (90 frames), none of them saw. The right leg is missing
from frame 40 on.
"""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import ConfigError, DataError, UnknownNameError
from mocapdmp.core.channels import resolve_channels
from mocapdmp.core.imputation import fill_pca
from mocapdmp.models import TrainConfig
from mocapdmp.models.online import ONLINE, PPCA, SkeletonTracker, Tracker, WindowedOnline, online_method
from mocapdmp.models.online_phase import PhaseOptions, PhaseTracker
from mocapdmp.models.reconstruction.method import model_view
from mocapdmp.services import train
from mocapdmp.services.online import reconstruct_online

from .toy_method import Hold

START = 40
KINDS = {
    "dmp": dict(model="dmp", n_bases=12),
    "pca-dmp": dict(model="pca-dmp", latent=4, n_bases=12),
    "aedmp": dict(model="aedmp", layers=(16, 4), latent=4, steps=30, n_bases=12, noise="limbs", noise_level=0.5),
}


@pytest.fixture(scope="module")
def trials(cmu35, cmu35_skeleton):  # type: ignore[no-untyped-def]
    """The few trials these tests use (not the whole session fixture: reading 31 files is most of a small test's time)."""
    from mocapdmp.io import read_amc

    return {n: read_amc(cmu35 / "30fps" / f"35_{n:02d}.amc", cmu35_skeleton, fps=30, label="run" if n == 17 else "walk")
            for n in (2, 3, 7, 17)}  # fmt: skip


@pytest.fixture(scope="module")
def models(trials):  # type: ignore[no-untyped-def]
    walks = [trials[2], trials[3]]
    out = {kind: train(walks, TrainConfig(**cfg)) for kind, cfg in KINDS.items()}
    out["discrete"] = train(walks[:1], TrainConfig(model="dmp", n_bases=12))  # one demonstration: a discrete DMP
    return out


@pytest.fixture(scope="module")
def unseen(trials):  # type: ignore[no-untyped-def]
    return trials[7]


def leg_missing(motion):  # type: ignore[no-untyped-def]
    observed = np.isfinite(motion.values)
    observed[START:, [motion.channels.index(c) for c in resolve_channels(["right-leg"], motion.skeleton)]] = False
    return observed


def run_online(model, motion, method="latent", **options):  # type: ignore[no-untyped-def]
    return reconstruct_online(model, motion, missing=["right-leg"], frames=(START, motion.n_frames), method=method,
                              options={k: str(v) for k, v in options.items()}, measure=False)  # fmt: skip


@pytest.mark.parametrize("kind", ["dmp", "aedmp", "discrete"])
def test_changing_any_later_input_frame_never_changes_an_earlier_output(models, unseen, kind):
    """The file path (reconstruct --online): outputs up to t are a function of inputs up to t only."""
    model = models[kind]
    base = run_online(model, unseen).motion.values
    rng = np.random.default_rng(1)
    for t in (10, 70):
        values = unseen.values.copy()
        values[t + 1 :] += rng.normal(scale=20.0, size=values[t + 1 :].shape)  # every later frame changed
        values[t + 1 :: 3, ::2] = np.nan  # and later gaps too
        changed = run_online(model, unseen.replace(values=values)).motion.values
        np.testing.assert_array_equal(changed[: t + 1], base[: t + 1])
        assert not np.allclose(changed[t + 1 :], base[t + 1 :], equal_nan=True)


@pytest.mark.parametrize("method", sorted(ONLINE))
def test_every_online_form_is_causal_and_keeps_observed_values(models, unseen, method):
    model = models["aedmp"]
    observed = leg_missing(unseen)
    frames = np.where(observed, unseen.values, np.nan)
    tracker = SkeletonTracker(model, unseen.channels, label="walk", method=method)
    out = tracker.run(frames, observed)
    assert np.isfinite(out).all()
    np.testing.assert_array_equal(out[observed], unseen.values[observed])
    later = frames.copy()
    later[60:] = 0.0
    again = SkeletonTracker(model, unseen.channels, label="walk", method=method).run(later, observed)
    np.testing.assert_array_equal(again[:60], out[:60])


@pytest.mark.parametrize("kind", ["dmp", "pca-dmp", "aedmp", "discrete"])
def test_latent_online_fills_the_missing_leg_better_than_the_training_mean(models, unseen, kind):
    model = models[kind]
    latent, mean = run_online(model, unseen), run_online(model, unseen, method="mean")
    assert latent.mean_rmse_deg < 0.8 * mean.mean_rmse_deg, (kind, latent.mean_rmse_deg, mean.mean_rmse_deg)
    assert latent.method == "latent" and latent.notes[0].startswith("online: each frame filled from the frames up to it")


def test_one_dmp_per_channel_filters_each_channel_alone_as_the_full_filter_would(models, unseen):
    model = models["dmp"]  # the identity codec: the covariance stays per channel
    view = model_view(model, unseen, leg_missing(unseen))
    out = []
    for per_channel in (True, False):
        t = Tracker(model, label="walk", options={"anchor": "5"})
        t.method.diagonal = per_channel  # type: ignore[attr-defined]
        out.append(np.array([t.step(v, m) for v, m in zip(view.values, view.observed)]))
    np.testing.assert_allclose(out[0], out[1], rtol=0, atol=1e-9)


def test_run_equals_frame_by_frame_steps(models, unseen):
    model = models["aedmp"]
    observed = leg_missing(unseen)
    frames = np.where(observed, unseen.values, np.nan)
    one = SkeletonTracker(model, unseen.channels, label="walk")
    stepped = np.array([one.step(f, o) for f, o in zip(frames, observed)])
    np.testing.assert_array_equal(SkeletonTracker(model, unseen.channels, label="walk").run(frames, observed), stepped)


def test_a_tracker_of_model_channels_fills_what_is_nan(models, unseen):
    model = models["aedmp"]
    view = model_view(model, unseen, leg_missing(unseen))
    tracker = Tracker(model, label="walk")
    out = np.array([tracker.step(np.where(m, v, np.nan)) for v, m in zip(view.values, view.observed)])
    assert np.isfinite(out).all() and tracker.frames == unseen.n_frames
    np.testing.assert_array_equal(out[view.observed], view.values[view.observed])
    est = tracker.phase
    assert est is not None and est.periodic and 0 <= est.phase < 2 * np.pi
    walk = model.movement("walk").dmp
    assert 0.6 / walk.period_ <= est.rate <= 1.6 / walk.period_


def test_predict_continues_as_frames_with_nothing_observed_and_keeps_the_state(models, unseen):
    model = models["aedmp"]
    view = model_view(model, unseen, leg_missing(unseen))
    a, b = Tracker(model, label="walk"), Tracker(model, label="walk")
    for v, m in zip(view.values[:50], view.observed[:50]):
        a.step(v, m)
        b.step(v, m)
    ahead = a.predict(20)
    assert ahead.shape == (20, len(model.channels))
    blank = np.full(len(model.channels), np.nan)
    np.testing.assert_allclose(ahead, np.array([b.step(blank) for _ in range(20)]), rtol=1e-9, atol=1e-9)
    # predicting changed nothing: the next frame is what it would have been
    fresh = Tracker(model, label="walk")
    expected = [fresh.step(v, m) for v, m in zip(view.values[:51], view.observed[:51])][-1]
    np.testing.assert_array_equal(a.step(view.values[50], view.observed[50]), expected)


def test_reset_starts_a_new_trial(models, unseen):
    model = models["aedmp"]
    view = model_view(model, unseen, leg_missing(unseen))
    t = Tracker(model, label="walk")
    first = [t.step(v, m) for v, m in zip(view.values[:30], view.observed[:30])]
    t.reset()
    again = [t.step(v, m) for v, m in zip(view.values[:30], view.observed[:30])]
    np.testing.assert_array_equal(np.array(first), np.array(again))
    assert t.frames == 30


def test_before_any_frame_predict_is_the_movements_own_rollout(models):
    model = models["aedmp"]
    mv = model.movement("walk")
    # the tracker decodes in float64, the model in the network's float32
    np.testing.assert_allclose(Tracker(model, label="walk").predict(15), model.decode(mv.rollout(frames=15)), atol=1e-3)


def test_the_frame_wise_forms_equal_their_offline_methods_frame_by_frame(models, unseen):
    model = models["aedmp"]
    view = model_view(model, unseen, leg_missing(unseen))
    x, m = view.values, view.observed
    train_frames = model.require_training_frames()
    pca = PPCA(train_frames)
    np.testing.assert_allclose(np.array([pca.fill(v, o) for v, o in zip(x, m)]), fill_pca(x, m, train_frames), atol=1e-6)
    dae = Tracker(model, method="dae")
    # the network runs in float32: one frame and a batch of them sum in another order
    np.testing.assert_allclose(np.array([dae.step(v, o) for v, o in zip(x, m)]),
                               np.where(m, x, model.autoencode(np.where(m, x, np.nan), m)), rtol=1e-5, atol=1e-4)  # fmt: skip
    hold = Tracker(model, method="interp")
    held = np.array([hold.step(v, o) for v, o in zip(x, m)])
    np.testing.assert_array_equal(held[START:, ~m[-1]], np.broadcast_to(x[START - 1, ~m[-1]], held[START:, ~m[-1]].shape))


def test_a_method_without_an_online_form_runs_on_a_window_of_the_past(models, unseen):
    model = models["dmp"]
    form = WindowedOnline.of(Hold)
    view = model_view(model, unseen, leg_missing(unseen))
    x, m = view.values, view.observed
    online = form.fit(model, {"backward": "true"}, dt=1 / 30)
    out = np.array([online.step(np.where(o, v, np.nan), o) for v, o in zip(x, m)])
    # backward hold over the past alone: a missing value has no later observed one in its window, so it is the mean
    mean = model.require_training_frames().mean(axis=0)
    np.testing.assert_allclose(out[START:, ~m[-1]], np.broadcast_to(mean[~m[-1]], out[START:, ~m[-1]].shape))


def test_a_bvh_model_takes_and_gives_euler_frames(bandai1):  # type: ignore[no-untyped-def]
    from mocapdmp.services import load_motion

    walk = load_motion(str(bandai1 / "walk_normal_001.bvh"), label="walk")
    model = train([walk.frames(0, 120)], TrainConfig(model="dmp", n_bases=10, dmp_type="rhythmic"))
    motion = walk.frames(120, 150)
    observed = np.isfinite(motion.values)
    leg = [motion.channels.index(c) for c in resolve_channels(["right-leg"], motion.skeleton)]
    observed[15:, leg] = False
    out = SkeletonTracker(model, motion.channels, label="walk").run(np.where(observed, motion.values, np.nan), observed)
    assert np.isfinite(out).all()
    np.testing.assert_array_equal(out[observed], motion.values[observed])
    err = np.abs((out[15:, leg] - motion.values[15:, leg] + 180) % 360 - 180)
    assert float(np.sqrt(np.mean(err**2))) < 25.0  # a coded joint filled and decoded back to continuous Euler angles


def test_phase_and_tempo_follow_a_stream_faster_than_the_template():
    M = 120
    grid = np.arange(M) / M
    template = np.stack([np.sin(2 * np.pi * grid), np.cos(2 * np.pi * grid), np.sin(4 * np.pi * grid)], axis=1) * 30
    dt, rate = 1 / 60, 1.0
    tracker = PhaseTracker(template, np.ones(3), rate, dt, periodic=True)
    true_rate = 1.25
    c = 0.3 + true_rate * dt * np.arange(600)
    frames = np.stack([np.sin(2 * np.pi * c), np.cos(2 * np.pi * c), np.sin(4 * np.pi * c)], axis=1) * 30
    for f in frames:
        est = tracker.update(f)
    assert est.rate == pytest.approx(true_rate, rel=0.02)
    assert abs((est.cycles - c[-1] + 0.5) % 1.0 - 0.5) < 0.01
    # a frame with nothing observed: the prediction alone
    before = tracker.c
    tracker.update(np.full(3, np.nan))
    assert tracker.c == pytest.approx(before + est.rate * dt)


def test_phase_tracker_of_a_discrete_movement_is_progress():
    M = 60
    u = np.linspace(0, 1, M)
    template = np.stack([u * 40, np.sin(3 * u) * 20], axis=1)
    clean = PhaseOptions(window=0.3, measurement_noise=1e-3, rate_noise=1e-2)  # noise-free frames: trust them
    tracker = PhaseTracker(template, np.ones(2), 0.5, 1 / 30, periodic=False, options=clean)
    true = np.linspace(0.0, 1.0, 40)  # the movement at 1.54 times its own rate (1.3 s, where it takes 2 s)
    for p in true:
        est = tracker.update(np.array([p * 40, np.sin(3 * p) * 20]))
    assert est.cycles == pytest.approx(1.0, abs=0.03) and not est.periodic


def test_bad_frames_methods_and_options_are_refused(models, trials):
    model = models["aedmp"]
    with pytest.raises(DataError, match="a frame holds"):
        Tracker(model, label="walk").step(np.zeros(3))
    with pytest.raises(UnknownNameError):
        online_method("magic")
    with pytest.raises(ConfigError, match="option of method latent \\(online\\)"):
        Tracker(model, label="walk", options={"prior": "-1"})
    with pytest.raises(ConfigError, match="method dae needs an autoencoder model"):
        Tracker(models["dmp"], method="dae")
    two = train([trials[2], trials[17]], TrainConfig(model="dmp", n_bases=8))
    with pytest.raises(ConfigError, match="give the movement"):
        Tracker(two)
