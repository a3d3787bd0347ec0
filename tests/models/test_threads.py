"""The thread policy: the chooser, reading the machine's load, and training applying and restoring it."""

from __future__ import annotations

import pytest
import torch
from threadpoolctl import threadpool_info

from mocapdmp.core import ConfigError
from mocapdmp.models import TrainConfig, prepare
from mocapdmp.models.training.threads import (
    WORK_PER_THREAD,
    _runnable_now,
    available_cores,
    choose_threads,
    free_cores,
    step_work,
    thread_limits,
)
from mocapdmp.services import train

from ..cli.helpers import run


def test_small_problems_get_one_thread_whatever_the_machine():
    assert choose_threads(WORK_PER_THREAD * 0.5, cores=64, busy=0.0) == 1
    assert choose_threads(WORK_PER_THREAD * 1.9, cores=64, busy=0.0) == 1


def test_big_problems_get_a_thread_per_share_of_work_but_never_more_than_the_free_cores():
    assert choose_threads(WORK_PER_THREAD * 3, cores=8, busy=0.0) == 3
    assert choose_threads(WORK_PER_THREAD * 100, cores=8, busy=0.0) == 8
    assert choose_threads(WORK_PER_THREAD * 100, cores=8, busy=5.2) == 3  # 5 cores busy
    assert choose_threads(WORK_PER_THREAD * 100, cores=2, busy=2.0) == 1  # two busy processes on two cores
    assert choose_threads(WORK_PER_THREAD * 100, cores=2, busy=7.5) == 1  # never fewer than one


def test_a_requested_count_is_kept_up_to_the_cores():
    assert choose_threads(1.0, requested=3, cores=8, busy=8.0) == 3
    assert choose_threads(1.0, requested=16, cores=4) == 4
    with pytest.raises(ConfigError, match="--threads must be at least 1, got 0"):
        choose_threads(1.0, requested=0)


def test_free_cores_and_the_load_reading(tmp_path):
    assert free_cores(cores=4, busy=0.4) == 4
    assert free_cores(cores=4, busy=1.6) == 2
    assert 1 <= free_cores() <= available_cores()
    fake = tmp_path / "loadavg"
    fake.write_text("2.10 1.50 0.80 3/412 12345\n")
    assert _runnable_now(fake) == 2  # three runnable tasks, one of them the caller
    fake.write_text("garbage")
    assert _runnable_now(fake) is None
    assert _runnable_now(tmp_path / "missing") is None


def test_step_work_counts_multiply_adds():
    # 10 frames through 50 -> 60 -> 5: 10 * (3000 + 300) per pass, 3 passes
    assert step_work(10, (50, 60, 5)) == 10 * 3300 * 3


def blas_threads() -> set[int]:
    return {lib["num_threads"] for lib in threadpool_info() if lib["user_api"] == "blas"}


def test_thread_limits_apply_to_torch_and_blas_and_restore():
    before, before_blas = torch.get_num_threads(), blas_threads()
    torch.set_num_threads(2)
    try:
        with thread_limits(1) as n:
            assert n == 1 and torch.get_num_threads() == 1
            assert blas_threads() <= {1}
        assert torch.get_num_threads() == 2
    finally:
        torch.set_num_threads(before)
    assert blas_threads() == before_blas


def test_training_runs_under_the_policy_and_restores_the_previous_setting(walk_120, monkeypatch):
    import mocapdmp.models.training.neural as neural

    seen: list[tuple[int, set[int]]] = []
    chosen: list[int] = []
    real = neural.choose_threads

    def spy(work, requested=None, **kw):
        chosen.append(real(work, requested, **kw))
        return chosen[-1]

    monkeypatch.setattr(neural, "choose_threads", spy)
    before = torch.get_num_threads()
    torch.set_num_threads(2)
    try:
        clip = walk_120.frames(0, 60)
        cfg = TrainConfig(layers=(12, 3), latent=3, steps=3, n_bases=10)
        train([clip], cfg, progress=lambda e: seen.append((torch.get_num_threads(), blas_threads())))
        assert chosen == [1]  # 60 frames: one thread
        assert seen and all(t == 1 and b <= {1} for t, b in seen)
        assert torch.get_num_threads() == 2
        # an explicit count is applied as given (on a machine with at least that many cores)
        seen.clear()
        train([clip], cfg.replace(threads=1), progress=lambda e: seen.append((torch.get_num_threads(), blas_threads())))
        assert all(t == 1 for t, _ in seen) and torch.get_num_threads() == 2
        # the chooser sees the problem's size: 60 frames, 50 channels, 50-12-3 network, three passes
        work = neural.step_work(60, (50, 12, 3))
        assert neural.training_threads(prepare([clip], cfg), cfg) == choose_threads(work)
    finally:
        torch.set_num_threads(before)


def test_train_cli_takes_threads(cmu35, tmp_path):
    amc, asf = cmu35 / "35_01.amc", cmu35 / "35.asf"
    out = tmp_path / "m.h5"
    args = ("train", amc, "--asf", asf, "--fps", 120, "--layers", "12,3", "--latent", 3, "--steps", 5, "--basis", 10)
    r = run(*args, "--threads", 1, "--out", out)
    assert r.exit_code == 0, r.stderr
    from mocapdmp.services import load_model

    assert load_model(out).config.threads == 1
    r = run(*args, "--threads", 0, "--out", tmp_path / "n.h5")
    assert r.exit_code == 2 and "--threads" in r.stderr


def test_the_l_bfgs_solvers_run_on_one_blas_thread_and_restore_the_setting():
    """minimise (constraints, goal poses, latent): one BLAS thread inside the objective, the previous count after."""
    import numpy as np
    from threadpoolctl import threadpool_limits

    from mocapdmp.models.minimise import minimise

    seen = []

    def objective(x):
        seen.append(blas_threads())
        return float(np.sum((x - 1.0) ** 2)), 2.0 * (x - 1.0)

    with threadpool_limits(limits=2, user_api="blas"):
        outside = blas_threads()
        x = minimise(objective, np.zeros(3), 20)
        assert blas_threads() == outside
    np.testing.assert_allclose(x, 1.0, atol=1e-6)
    assert seen and all(s <= {1} for s in seen)
