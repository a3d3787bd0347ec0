"""Phase-aligned rhythmic DMPs: align_phases, fit_demos with phases and periods, limit_cycle, phase_of_state."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core.errors import FileFormatError
from mocapdmp.dmp import RhythmicDMP, align_phases, dmp_from_state, dmp_state, phase_of_state
from mocapdmp.dmp.fit import derivatives

TWO_PI = 2.0 * np.pi
DT = 1.0 / 30.0
# a three-channel cycle of three harmonics: amplitude and phase offset per channel and harmonic
AMPS = np.array([[20.0, 5.0, 2.0], [15.0, 3.0, 1.0], [8.0, 4.0, 0.5]])
OFFS = np.array([[0.0, 0.3, 1.2], [np.pi, 2.0, 0.4], [1.0, -0.7, 2.2]])


def cycle(phi: np.ndarray, offset=(10.0, -5.0, 3.0)) -> np.ndarray:
    k = np.arange(1, 4)
    return np.asarray(offset) + np.stack([(AMPS[c] * np.cos(np.outer(phi, k) + OFFS[c])).sum(axis=1) for c in range(3)], 1)


def demo(n_frames: int, period: float, phase: float, offset=(10.0, -5.0, 3.0)) -> np.ndarray:
    return cycle(phase + TWO_PI * np.arange(n_frames) * DT / period, offset)


def circular_deg(a, b) -> np.ndarray:
    return np.abs(np.degrees(np.angle(np.exp(1j * (np.asarray(a) - np.asarray(b))))))


PHASES = np.array([0.0, 1.0, 2.5, 4.0, 5.5, 3.3])
PERIODS = np.array([1.10, 1.05, 1.15, 1.12, 1.08, 1.10])
LENGTHS = [95, 100, 110, 90, 105, 120]


@pytest.fixture(scope="module")
def noisy_demos():
    rng = np.random.default_rng(0)
    return [
        demo(T, P, p, offset=(10 + rng.normal(), -5.0, 3.0)) + rng.normal(scale=0.5, size=(T, 3))
        for T, P, p in zip(LENGTHS, PERIODS, PHASES)
    ]


def test_align_phases_recovers_known_phases_within_one_degree(noisy_demos):
    # six demonstrations of different lengths, periods, offsets, with noise (0.5 against a 20-degree swing)
    est = align_phases(noisy_demos, DT, PERIODS)
    assert est[0] == 0.0  # default gauge: demonstration 0 starts at phase 0
    assert circular_deg(est, PHASES - PHASES[0]).max() < 1.0


def test_align_phases_gauge_is_where_a_channel_peaks(noisy_demos):
    # channel 0's fundamental is 20 cos(phi + 0): it peaks at phi = 0, so the gauge's phases are the true ones
    est = align_phases(noisy_demos, DT, PERIODS, gauge=0)
    assert circular_deg(est, PHASES + OFFS[0, 0]).max() < 1.0
    # channel 1's fundamental peaks at phi = -pi: every phase moves by pi
    est1 = align_phases(noisy_demos, DT, PERIODS, gauge=1)
    assert circular_deg(est1, PHASES + OFFS[1, 0]).max() < 1.0


def rollout_of(dmp: RhythmicDMP, y: np.ndarray, phase: float, period: float) -> np.ndarray:
    yd, _ = derivatives(y, DT)
    return dmp.rollout(n_frames=len(y), y0=y[0], yd0=yd[0], phase=phase, tau=period / dmp.period_)


def rms(a: np.ndarray, b: np.ndarray) -> float:
    return float(np.sqrt(np.mean((a - b) ** 2)))


def test_fit_demos_reproduces_one_demonstration_that_starts_mid_cycle():
    y = demo(100, 1.1, 2.0)  # starts at phase 2 rad; swing of about +-25 degrees
    dmp = RhythmicDMP(n_bases=20).fit_demos([y], DT, phases=[2.0], periods=[1.1])
    assert dmp.period_ == pytest.approx(1.1) and dmp.demo_phases_[0] == pytest.approx(2.0)
    assert rms(rollout_of(dmp, y, 2.0, 1.1), y) < 0.05  # degrees (measured 0.017)
    # its limit cycle at phase 2 + w t is the demonstration's cycle
    cyc, _ = dmp.limit_cycle(360)
    j = np.round(np.mod(2.0 + TWO_PI * np.arange(100) * DT / 1.1, TWO_PI) / TWO_PI * 360).astype(int) % 360
    assert rms(cyc[j][40:], y[40:]) < 0.1  # past the start transient (the grid alone is 0.5 degree of phase)


def test_fit_demos_with_phases_and_periods_fits_each_demonstration():
    ys = [demo(100, 1.1, 2.0), demo(90, 1.0, 4.5)]
    aligned = RhythmicDMP(n_bases=20).fit_demos(ys, DT, phases=[2.0, 4.5], periods=[1.1, 1.0])
    for y, p, P in zip(ys, (2.0, 4.5), (1.1, 1.0)):
        assert rms(rollout_of(aligned, y, p, P), y) < 0.05  # degrees (measured 0.02-0.03)
    assert aligned.period_ == pytest.approx(1.05)
    assert aligned.demo_weights_.shape == (2, 20, 3) and aligned.noise_cov_.shape == (3, 3)
    # the same demonstrations all taken to start at phase 0 cannot be fitted by one cycle
    same = RhythmicDMP(n_bases=20).fit_demos(ys, DT, phases=[0.0, 0.0], periods=[1.1, 1.0])
    assert min(rms(rollout_of(same, y, 0.0, P), y) for y, P in zip(ys, (1.1, 1.0))) > 5.0


def test_phase_of_state_inverts_limit_cycle():
    dmp = RhythmicDMP(n_bases=20).fit_demos([demo(100, 1.1, 2.0)], DT, phases=[2.0], periods=[1.1])
    cyc, _ = dmp.limit_cycle(360)
    fine, _ = dmp.limit_cycle(3600)
    for j in range(0, 3600, 37):
        found = phase_of_state(cyc, fine[j])
        assert circular_deg(found, TWO_PI * j / 3600) < 1.0  # the grid's resolution (measured <= 0.44)


def test_phase_aligned_state_round_trip_and_older_state():
    ys = [demo(100, 1.1, 2.0), demo(90, 1.0, 4.5)]
    dmp = RhythmicDMP(n_bases=12).fit_demos(ys, DT, phases=[2.0, 4.5], periods=[1.1, 1.0])
    arrays, attrs = dmp_state(dmp)
    again = dmp_from_state(arrays, attrs)
    for key in ("weights_", "anchor_", "demo_phases_", "demo_periods_", "demo_weights_", "demo_anchors_", "noise_cov_"):
        np.testing.assert_array_equal(getattr(again, key), getattr(dmp, key))
    np.testing.assert_array_equal(again.rollout(n_frames=50, phase=1.0), dmp.rollout(n_frames=50, phase=1.0))
    # a state written before the per-demonstration fits were kept: no demos, phase 0 rollouts as before
    old = {k: v for k, v in arrays.items() if not k.startswith("demo_") and k != "noise_cov"}
    older = dmp_from_state(old, {k: v for k, v in attrs.items() if k != "demo_regularization"})
    assert not older.has_demos
    np.testing.assert_array_equal(older.rollout(n_frames=50), dmp.rollout(n_frames=50))
    with pytest.raises(FileFormatError, match="lacks 'demo_periods'"):
        dmp_from_state({k: v for k, v in arrays.items() if k != "demo_periods"}, attrs)
