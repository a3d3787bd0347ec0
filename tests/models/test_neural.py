"""The autoencoder models: train, save, load, evaluate, generate; the training loop's guarantees."""

from __future__ import annotations

import h5py
import numpy as np
import pytest

from mocapdmp.core import ConfigError, DataError, SchemaVersionError, SkeletonMismatchError, UnknownNameError
from mocapdmp.models import TrainConfig, model_kinds
from mocapdmp.models.generation import generate
from mocapdmp.models.network import NetworkCodec
from mocapdmp.services import evaluate, load_model, save_model, train, train_to_file

TINY = dict(layers=(12, 3), latent=3, steps=60, n_bases=10)


@pytest.fixture(scope="module")
def walk_short(walk_120):
    return walk_120.frames(0, 150)


KINDS = [dict(model=kind, **TINY) for kind in model_kinds()] + [  # every registered kind, then variants
    dict(model="ae", optimizer="lbfgs", **TINY),
    dict(model="aedmp", dmp_layer="one-step", dmp_weights="learned", **TINY),
    dict(model="aedmp", tied=True, activation="sin", optimizer="adadelta", lr=0.1, **TINY),
    dict(model="aedmp", noise="masking", noise_input="research", **TINY),
    dict(model="aedmp", noise="limbs", noise_level=0.3, sparsity=0.01, **TINY),
]


@pytest.mark.parametrize("kw", KINDS, ids=lambda kw: "-".join(str(v) for v in kw.values())[:60])
def test_each_kind_trains_saves_loads_evaluates_generates(walk_short, tmp_path, kw):
    model = train([walk_short], TrainConfig(**kw))
    path = save_model(model, tmp_path / "m.h5")
    again = load_model(path)
    assert again.kind == model.kind and again.config == model.config
    g1, g2 = generate(model, tau=1.5).motion, generate(again, tau=1.5).motion
    np.testing.assert_array_equal(g1.values, g2.values)  # bit for bit
    assert g1.is_complete and g1.n_frames == int(round(149 * 1.5)) + 1
    z = again.encode(walk_short.select(again.channels).values)
    assert z.shape == (150, 50 if kw["model"] == "dmp" else 3)
    np.testing.assert_array_equal(z, model.encode(walk_short.select(model.channels).values))
    result = evaluate(again, [walk_short])
    assert np.isfinite(result.mean_rmse_deg) and result.motions[0].frames == 150
    # the decoder goal poses and reconstruction optimise through, and its gradient
    x, pullback = again.decode_vjp(z[:5])
    _, std = again.normaliser
    np.testing.assert_allclose(x, again.decode(z[:5]), rtol=0, atol=1e-4 * std.max())  # float32 decode
    rng = np.random.default_rng(0)
    d, g, eps = rng.normal(size=z[:5].shape), rng.normal(size=x.shape), 1e-5
    slope = (np.sum(g * again.decode_vjp(z[:5] + eps * d)[0]) - np.sum(g * again.decode_vjp(z[:5] - eps * d)[0])) / (2 * eps)
    np.testing.assert_allclose(np.sum(pullback(g) * d), slope, rtol=1e-6)  # central difference: O(eps^2)
    if isinstance(again.codec, NetworkCodec):
        hist = again.history["total"]
        assert len(hist) == kw["steps"] and hist[-1] < hist[0]  # the loss falls
        with h5py.File(path) as f:
            assert "network.encoder.0.weight" in f["params"] and "mean" in f["normaliser"]
            assert f["history/total"].shape == (kw["steps"],)


def test_default_aedmp_reproduces_a_short_walk(walk_short):
    # a smoke check of the default settings on a short clip (the real figures are in the benchmarks)
    model = train([walk_short], TrainConfig(steps=400))
    assert evaluate(model, [walk_short]).mean_rmse_deg < 1.0


def test_denoising_only_in_training(walk_short):
    model = train([walk_short], TrainConfig(noise="masking", noise_level=0.5, **TINY))
    values = walk_short.select(model.channels).values
    # evaluation sees clean inputs: the encoding is the network's on the clean frames with every input observed
    import torch

    from mocapdmp.models.training.neural import torch_network

    codec = model.codec
    x = torch.as_tensor((values - codec.mean) / codec.std, dtype=torch.float32)
    with torch.no_grad():
        clean = torch_network(model.config, len(model.channels), codec.net.state).encode(x, torch.ones_like(x)).double().numpy()
    np.testing.assert_allclose(model.encode(values), clean, rtol=0, atol=1e-6)
    from mocapdmp.models import prepare
    from mocapdmp.models.training.neural import AEDMP, Trainer
    from mocapdmp.core import no_progress

    cfg = TrainConfig(noise="masking", noise_level=0.5, **TINY)
    tr = Trainer(AEDMP, prepare([walk_short], cfg), cfg, no_progress, None)
    x = tr.x["walk"]
    noisy, _ = tr.corrupt(x)
    assert not np.allclose(noisy.numpy(), x.numpy())
    assert 0.4 < float((noisy == 0).float().mean()) < 0.6


def test_shared_normaliser_over_all_movements(cmu35_30fps, tmp_path):
    walk, run = cmu35_30fps[1], cmu35_30fps[17]
    model = train([walk, run], TrainConfig(**TINY))
    from mocapdmp.models.data import model_values

    pooled = np.concatenate([model_values(walk, model.channels), model_values(run, model.channels)])
    # demos are resampled per label to their median length: one demo each, so the pooled frames are the data
    np.testing.assert_allclose(model.codec.mean, pooled.mean(axis=0), atol=1e-9)
    again = load_model(save_model(model, tmp_path / "m.h5"))
    np.testing.assert_array_equal(again.codec.mean, model.codec.mean)
    np.testing.assert_array_equal(again.codec.std, model.codec.std)
    assert set(again.labels) == {"walk", "run"}
    assert generate(again, "run").motion.n_frames == run.n_frames


def test_seed_repeats(walk_short):
    a = train([walk_short], TrainConfig(seed=3, noise="masking", **TINY))
    b = train([walk_short], TrainConfig(seed=3, noise="masking", **TINY))
    np.testing.assert_array_equal(a.history["total"], b.history["total"])
    np.testing.assert_array_equal(generate(a).motion.values, generate(b).motion.values)


@pytest.mark.parametrize("optimizer", ["lbfgs", "adam"])
def test_ctrl_c_saves_a_loadable_checkpoint_and_resume_continues(walk_short, tmp_path, optimizer):
    def stop_at_25(event):
        if event.step == 25:  # after step 25 completed
            raise KeyboardInterrupt

    cfg = TrainConfig(optimizer=optimizer, **TINY)
    out = tmp_path / "m.h5"
    result = train_to_file([walk_short], cfg, out, progress=stop_at_25)
    assert result.interrupted
    model = load_model(out)
    assert model.training.steps_done == 25 and len(model.history["total"]) == 25
    assert np.isfinite(generate(model).motion.values).all()
    more = train([walk_short], cfg.replace(steps=30), resume=model)
    assert more.training.steps_done == 55 and len(more.history["total"]) == 55
    np.testing.assert_array_equal(more.history["total"][:25], model.history["total"])
    if optimizer == "lbfgs":
        # the checkpoint holds the iterate whose loss was recorded, not a rejected trial point:
        # the resumed run's first evaluation finds that loss again, and L-BFGS never goes up
        np.testing.assert_allclose(more.history["total"][25], model.history["total"][-1], rtol=1e-5)
        assert np.all(np.diff(more.history["total"][25:]) <= 0)


def test_ctrl_c_inside_a_step_leaves_that_step_undone(walk_short, monkeypatch):
    from mocapdmp.models.training.neural import Trainer

    calls = {"n": 0}
    real = Trainer.losses

    def losses(self):  # Ctrl-C arrives in the middle of the 11th evaluation
        calls["n"] += 1
        if calls["n"] == 11:
            raise KeyboardInterrupt
        return real(self)

    monkeypatch.setattr(Trainer, "losses", losses)
    for optimizer in ("lbfgs", "adam"):
        calls["n"] = 0
        model = train([walk_short], TrainConfig(optimizer=optimizer, **TINY))
        assert model.training.interrupted and model.training.steps_done == 10 and len(model.history["total"]) == 10


def test_resume_matches_an_uninterrupted_run(walk_short):
    cfg = TrainConfig(optimizer="adam", lr_schedule="constant", **TINY)
    full = train([walk_short], cfg.replace(steps=40))
    half = train([walk_short], cfg.replace(steps=20))
    rest = train([walk_short], cfg.replace(steps=20), resume=half)
    np.testing.assert_allclose(rest.history["total"], full.history["total"], rtol=1e-5)


def test_resume_reads_the_adam_state_torch_optim_wrote(walk_short):
    # checkpoints written before the flat optimiser hold torch.optim.Adam's per-parameter state
    import torch

    from mocapdmp.core import no_progress
    from mocapdmp.models import prepare
    from mocapdmp.models.training.neural import AEDMP, Trainer

    cfg = TrainConfig(optimizer="adam", lr_schedule="constant", **TINY)
    half = train([walk_short], cfg.replace(steps=20))
    tr = Trainer(AEDMP, prepare([walk_short], cfg), cfg, no_progress, half)
    assert float(tr.opt.state["step"]) == 20
    params = tr.params.params
    ref = torch.optim.Adam([torch.nn.Parameter(p.detach().clone()) for p in params], lr=cfg.lr)
    for i, p in enumerate(ref.param_groups[0]["params"]):
        ref.state[p] = {k: torch.as_tensor(half.training.optimizer_state[f"{i}.{k}"]).clone() for k in ("step", "exp_avg", "exp_avg_sq")}
    tr.evaluate()
    for p, r in zip(params, ref.param_groups[0]["params"]):
        r.grad = p.grad.clone()
    tr.opt.step()
    ref.step()
    for p, r in zip(params, ref.param_groups[0]["params"]):
        np.testing.assert_allclose(p.detach().numpy(), r.detach().numpy(), rtol=1e-6, atol=1e-7)


def test_default_optimizer_is_lbfgs_on_a_fixed_loss_and_adam_otherwise(walk_short):
    from mocapdmp.models import prepare
    from mocapdmp.models.training.neural import resolve_optimizer

    data = prepare([walk_short], TrainConfig())
    assert TrainConfig().optimizer == "auto"
    assert resolve_optimizer(TrainConfig(), data) == "lbfgs"
    assert resolve_optimizer(TrainConfig(noise="masking"), data) == "adam"
    assert resolve_optimizer(TrainConfig(noise="masking", noise_level=0.0), data) == "lbfgs"
    assert resolve_optimizer(TrainConfig(optimizer="adadelta"), data) == "adadelta"
    assert resolve_optimizer(TrainConfig(model="aedmp-observer"), data, dmp_layer=False) == "adam"
    assert resolve_optimizer(TrainConfig(model="ae"), data, dmp_layer=False) == "adam"
    two = prepare([walk_short, walk_short], TrainConfig())  # one movement, two demonstrations
    assert resolve_optimizer(TrainConfig(), two) == "adam"
    assert resolve_optimizer(TrainConfig(optimizer="lbfgs"), two) == "lbfgs"


def test_training_stops_on_a_plateau_and_steps_stay_an_upper_bound(walk_short):
    from mocapdmp.models.training.neural import plateaued

    # a loss of 0.01 (RMS 0.1 at scale 1) that stops moving: the means of two windows of 5 differ by less than 1e-3
    assert plateaued([0.04] * 5 + [0.01] * 5, 5, 1e-3, 1.0) is False
    assert plateaued([0.0100001] * 5 + [0.01] * 5, 5, 1e-3, 1.0) is True
    assert plateaued([0.01] * 9, 5, 1e-3, 1.0) is False  # too short to tell
    assert plateaued([0.01] * 10, 5, 0.0, 1.0) is False  # 0 switches it off
    # the relative part: 0.0102 -> 0.01 is 0.001 in RMS, 1% of 0.1: stopped only if under both
    assert plateaued([0.0102] * 5 + [0.01] * 5, 5, 2e-3, 1.0, fraction=0.05) is True
    assert plateaued([0.0102] * 5 + [0.01] * 5, 5, 2e-3, 1.0, fraction=0.005) is False
    cfg = TrainConfig(**{**TINY, "steps": 400}, patience=10, plateau=1.0)  # a loose plateau: stops early
    model = train([walk_short], cfg)
    assert 20 <= model.training.steps_done < 400 and len(model.history["total"]) == model.training.steps_done
    assert train([walk_short], cfg.replace(plateau=0.0, steps=50)).training.steps_done == 50
    # Adam with a decaying learning rate runs its schedule out; at a constant rate it stops too
    assert train([walk_short], cfg.replace(optimizer="adam", steps=80)).training.steps_done == 80
    assert train([walk_short], cfg.replace(optimizer="adam", lr_schedule="constant", steps=400)).training.steps_done < 400


def test_newer_checkpoint_refused(walk_short, tmp_path):
    path = save_model(train([walk_short], TrainConfig(**TINY)), tmp_path / "m.h5")
    with h5py.File(path, "a") as f:
        f.attrs["schema_version"] = 3
    with pytest.raises(SchemaVersionError, match="newer"):
        load_model(path)


@pytest.mark.parametrize(
    ("kw", "error", "match"),
    [
        (dict(model="vae"), UnknownNameError, "aedmp, aedmp-observer, ae, pca-dmp, dmp"),
        (dict(activation="relu"), UnknownNameError, "tanh, softsign, sin"),
        (dict(noise="fog"), UnknownNameError, "masking, gaussian, salt-pepper, limbs"),
        (dict(layers=(60, 42, 4)), ConfigError, "must end in the latent size 5"),
        (dict(optimizer="sgd"), UnknownNameError, "auto, lbfgs, adam, adadelta"),
        (dict(threads=0), ConfigError, "--threads must be at least 1"),
        (dict(patience=0), ConfigError, "--patience"),
        (dict(device="tpu"), UnknownNameError, "cpu, cuda, auto"),
        (dict(noise="masking", noise_level=1.5), ConfigError, "noise-level"),
    ],
)
def test_bad_settings(walk_short, kw, error, match):
    with pytest.raises(error, match=match):
        train([walk_short], TrainConfig(**{**dict(steps=1), **kw}))


def test_cuda_when_absent(walk_short):
    import torch

    if torch.cuda.is_available():
        model = train([walk_short], TrainConfig(device="cuda", **TINY))
        assert np.isfinite(generate(model).motion.values).all()
    else:
        with pytest.raises(ConfigError, match="no CUDA device"):
            train([walk_short], TrainConfig(device="cuda", **TINY))
    assert train([walk_short], TrainConfig(device="auto", **{**TINY, "steps": 2})).training.steps_done == 2


def test_mismatched_channels(walk_short, tiny_skeleton, tiny_amc):
    from mocapdmp.io import read_amc

    other = read_amc(tiny_amc, tiny_skeleton, fps=120)
    with pytest.raises(SkeletonMismatchError, match="same skeleton"):
        train([walk_short, other], TrainConfig(**TINY))
    with pytest.raises(DataError, match="no motions"):
        train([], TrainConfig(**TINY))


def test_max_steps_environment_bounds_every_training(walk_short, monkeypatch):
    """MOCAPDMP_MAX_STEPS (the docs test's bound) caps config.steps; a bad value is a ConfigError."""
    from mocapdmp.core import ConfigError
    from mocapdmp.services import train

    monkeypatch.setenv("MOCAPDMP_MAX_STEPS", "7")
    model = train([walk_short], TrainConfig(model="ae", optimizer="adam", plateau=0, **TINY))
    assert model.training.steps_done == 7 and len(model.history["total"]) == 7 and model.config.steps == 7
    monkeypatch.setenv("MOCAPDMP_MAX_STEPS", "many")
    with pytest.raises(ConfigError, match="MOCAPDMP_MAX_STEPS must be a whole number"):
        train([walk_short], TrainConfig(model="ae", **TINY))
