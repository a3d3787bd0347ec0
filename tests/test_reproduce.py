"""benchmarks/reproduce.py: every verdict can come out each way, and the quick run covers every experiment.

The verdict functions are tested on constructed numbers that must confirm, contradict,
or leave the claim open; the quick run (a few training steps, two seeds, few trials)
runs every experiment's code path and writes a complete report.
"""

from __future__ import annotations

import importlib.util
import re
import sys

import pytest

from .helpers import ROOT


def _load():  # type: ignore[no-untyped-def]
    name = "mocapdmp_benchmarks_reproduce"
    if name not in sys.modules:
        spec = importlib.util.spec_from_file_location(name, ROOT / "benchmarks" / "reproduce.py")
        assert spec is not None and spec.loader is not None
        module = importlib.util.module_from_spec(spec)
        sys.modules[name] = module
        spec.loader.exec_module(module)
    return sys.modules[name]


rp = _load()
C, X, I, P = rp.CONFIRMED, rp.CONTRADICTED, rp.INCONCLUSIVE, rp.PARTLY
REF, DEEP, SHALLOW = (60, 42, 25, 5), (60, 42, 36, 20, 12, 5), (50, 5)


# -- the building blocks -----------------------------------------------------------------------------


def test_half_width_is_the_t_interval():
    # three values 1, 2, 3: sd 1, t(0.975, 2) = 4.3027
    assert rp.half_width([1.0, 2.0, 3.0]) == pytest.approx(4.302653 / 3**0.5, rel=1e-5)
    assert rp.half_width([5.0]) == float("inf")


def test_lower_goes_each_way():
    assert rp.lower("c", [1.0, 1.01, 0.99], [2.0, 2.02, 1.98]).outcome == C
    assert rp.lower("c", [2.0, 2.02, 1.98], [1.0, 1.01, 0.99]).outcome == X
    equal = rp.lower("c", [1.0, 1.0, 1.0], [1.001, 1.002, 1.0015])
    assert equal.outcome == X and "equal within the tolerance" in equal.detail
    assert rp.lower("c", [1.0, 1.0, 1.0], [1.5, 0.8, 1.9]).outcome == I  # seeds disagree
    assert rp.lower("c", [1.0], [2.0]).outcome == I  # one seed: no spread, nothing counts


def test_one_seed_or_a_difference_inside_the_tolerance_settles_nothing():
    # the old experiment 1: one seed, 0.224 against 0.236 degrees
    assert rp.lower("c", [0.224], [0.236]).outcome == I
    # 0.010 degrees, every seed alike: inside the tolerance (5% of 0.234 = 0.0117)
    part = rp.lower("c", [0.224, 0.224, 0.224], [0.234, 0.234, 0.234])
    assert part.outcome == X and "margin 0.012" in part.detail


def test_not_higher_small_and_large_go_each_way():
    assert rp.not_higher("c", [1.0, 1.0, 1.0], [1.0, 1.01, 0.99], tol=0.1).outcome == C
    assert rp.not_higher("c", [2.0, 2.0, 2.01], [1.0, 1.0, 1.0], tol=0.1).outcome == X
    assert rp.not_higher("c", [1.0, 1.5, 0.8], [1.0, 1.0, 1.0], tol=0.1).outcome == I
    assert rp.small("c", [0.1, 0.2, 0.15], ok=1, bad=2).outcome == C
    assert rp.small("c", [5.0, 5.1, 4.9], ok=1, bad=2).outcome == X
    assert rp.small("c", [0.5, 2.5, 1.5], ok=1, bad=2).outcome == I
    assert rp.large("c", [5.0, 5.1, 4.9], ok=1, bad=0.5).outcome == C
    assert rp.large("c", [0.1, 0.2, 0.15], ok=1, bad=0.5).outcome == X
    assert rp.large("c", [0.1, 3.0, 0.5], ok=1, bad=0.5).outcome == I


@pytest.mark.parametrize(
    ("parts", "expected"),
    [([C, C], C), ([X, X], X), ([X, I], X), ([C, X], P), ([C, X, I], P), ([C, I], I), ([I, I], I)],
)
def test_combine(parts, expected):
    assert rp.combine(parts) == expected


# -- each experiment's verdict, each way --------------------------------------------------------------

GOOD, BAD = [1.0, 1.01, 0.99], [2.0, 2.02, 1.98]  # clearly lower / clearly higher errors
NOISY, NOISY2 = [1.0, 2.5, 0.2], [2.0, 0.5, 1.5]  # seeds that disagree


def test_depth_verdict():
    fast, slow = [5.0, 5.1, 4.9], [8.0, 8.2, 7.9]
    f = rp.verdict_depth
    assert f({REF: GOOD, SHALLOW: BAD, DEEP: BAD}, {REF: fast, DEEP: slow}, DEEP).outcome == C
    assert f({REF: BAD, SHALLOW: GOOD, DEEP: GOOD}, {REF: slow, DEEP: fast}, DEEP).outcome == X
    assert f({REF: GOOD, SHALLOW: NOISY, DEEP: NOISY2}, {REF: fast, DEEP: [3.0, 9.0, 6.0]}, DEEP).outcome == I
    assert f({REF: GOOD, SHALLOW: BAD, DEEP: BAD}, {REF: slow, DEEP: fast}, DEEP).outcome == P
    v = f({REF: [0.2241, 0.2242, 0.2243], SHALLOW: BAD, DEEP: BAD}, {REF: fast, DEEP: slow}, DEEP)
    assert "0.224" in v.evidence and "[50,5]" in v.evidence  # the evidence is written from the numbers


def test_resample_verdict():
    f = rp.verdict_resample
    assert f({(REF, 100): GOOD, (REF, 358): BAD}, 358, 100).outcome == C
    assert f({(REF, 100): BAD, (REF, 358): GOOD}, 358, 100).outcome == X
    assert f({(REF, 100): NOISY, (REF, 358): GOOD}, 358, 100).outcome == I
    assert f({(REF, 100): GOOD, (REF, 358): BAD, ((36, 20, 5), 100): BAD, ((36, 20, 5), 358): GOOD}, 358, 100).outcome == P


def test_denoise_cost_verdict():
    assert rp.verdict_denoise_cost(GOOD, BAD).outcome == C
    assert rp.verdict_denoise_cost(BAD, GOOD).outcome == X
    assert rp.verdict_denoise_cost(GOOD, NOISY).outcome == I


def test_basic_dmp_verdict():
    f = rp.verdict_basic_dmp
    assert f({("rollout", 40): 2.5, ("lwr", 40): 3.0, ("rollout", 400): 0.1}, 358).outcome == C
    v = f({("rollout", 40): 0.67, ("lwr", 40): 1.79}, 358)
    assert v.outcome == X and "0.67" in v.evidence
    assert f({("rollout", 40): 1.5, ("lwr", 40): 1.8}, 358).outcome == I


def test_integrated_verdict():
    def rollout(integrated, observer, observer_noisy):  # type: ignore[no-untyped-def]
        return {(REF, None, "aedmp"): integrated, (REF, "masking", "aedmp"): integrated,
                (REF, None, "aedmp-observer"): observer, (REF, "masking", "aedmp-observer"): observer_noisy}  # fmt: skip

    f = rp.verdict_integrated
    assert f(rollout([0.3] * 3, [0.6, 0.61, 0.62], [4.2, 4.21, 4.22]), 4.21).outcome == C
    v = f(rollout([4.2, 4.21, 4.22], [0.6, 0.61, 0.62], [0.3, 0.31, 0.29]), 4.21)
    assert v.outcome == X
    assert f(rollout(NOISY, NOISY2, [1.5, 2.0, 0.1]), 4.21).outcome == I
    v = f(rollout([0.3] * 3, [0.6, 0.61, 0.62], [4.2, 4.21, 4.22]), 4.21)
    assert "outputs about the mean pose" in v.evidence
    assert "outputs about the mean pose" not in f(rollout([0.3] * 3, [0.6] * 3, [2.0, 2.01, 2.02]), 4.21).evidence


def test_missing_verdict():
    f = rp.verdict_missing
    mean = [18.0, 18.0, 18.0]
    assert f({"rtibia": ([5.0, 5.2, 4.9], mean), "rradius": ([2.0, 2.1, 2.2], [5.0] * 3)}).outcome == C
    assert f({"rtibia": ([25.0, 25.2, 24.9], mean)}).outcome == X
    assert f({"rtibia": ([5.0, 30.0, 15.0], mean)}).outcome == I
    assert f({"rtibia": ([5.0, 5.2, 4.9], mean), "rradius": ([9.0, 9.1, 9.2], [5.0] * 3)}).outcome == P


def test_goal_verdict():
    f = rp.verdict_goal
    tiny = [0.01, 0.02, 0.01]
    # encoded goal does nothing, latent shift works, solving does not deliver: the research's claim, confirmed
    assert f([1.1, 1.2, 1.0], [3.5, 3.6, 3.4], [1.0, 1.5, 0.5], tiny).outcome == C
    # encoded goal moves the knee, a latent shift does nothing, solving delivers: contradicted throughout
    assert f([15.0, 15.5, 14.5], [0.1, 0.12, 0.11], [18.0, 18.2, 17.9], tiny).outcome == X
    assert f([7.0, 7.5, 6.5], [0.6, 0.7, 0.5], [7.0, 8.0, 6.0], tiny).outcome == I
    # the earlier finding: no effect in joint space, a latent shift works, solving gives it a clear meaning
    v = f([1.1, 1.2, 1.0], [3.5, 3.6, 3.4], [15.2, 15.0, 15.4], tiny)
    assert v.outcome == P and "+15.20" in v.evidence
    # a solved goal that moves the knee but misses the requested pose does not contradict "unclear meaning"
    assert f([1.1, 1.2, 1.0], [3.5, 3.6, 3.4], [15.2, 15.0, 15.4], [3.0, 3.1, 2.9]).outcome == I


def test_generalisation_verdict_is_not_a_triangle_inequality():
    f = rp.verdict_generalisation
    near, far = {"walk": [6.0, 6.1, 6.2], "run": [7.0] * 3}, {"walk": [5.0, 5.1, 4.9], "run": [6.0] * 3}
    # closer than a demonstration and as close as the demonstrations' mean: confirmed
    assert f({"walk": [4.0, 4.1, 3.9], "run": [4.0, 4.2, 4.1]}, near, {"walk": [4.5] * 3, "run": [4.6] * 3}).outcome == C
    # closer than a demonstration, but farther than their mean (what any mean-predictor achieves): partly
    assert f({"walk": [5.5, 5.6, 5.4]}, {"walk": [6.0, 6.1, 6.2]}, {"walk": [4.0] * 3}).outcome == P
    # farther from new trials than a demonstration and than their mean: contradicted
    assert f({"walk": [9.0, 9.1, 8.9]}, {"walk": [6.0, 6.1, 6.2]}, far).outcome == X
    assert f({"walk": [4.0, 9.0, 6.0]}, {"walk": [6.0, 6.1, 6.2]}, {"walk": [5.0, 9.0, 6.0]}).outcome == I
    # a run that learned nothing beside a walk that did: partly confirmed
    assert f({"walk": [4.0, 4.1, 3.9], "run": [9.0, 9.1, 8.9]}, near, {"walk": [4.5] * 3, "run": [6.0] * 3}).outcome == P


def test_attraction_verdict():
    f = rp.verdict_attraction
    head, tail = [21.0, 21.5, 20.5], [0.01, 0.02, 0.0]
    assert f(head, tail, [14.0, 14.1, 13.9], [15.0, 15.1, 14.9]).outcome == C
    assert f(tail, head, [28.0, 28.1, 27.9], [15.0, 15.1, 14.9]).outcome == X
    assert f([5.0, 1.0, 9.0], [4.0, 6.0, 2.0], [15.0, 25.0, 10.0], [15.0, 15.1, 14.9]).outcome == I
    assert f(head, tail, [28.0, 28.1, 27.9], [15.0, 15.1, 14.9]).outcome == P


def test_sparsity_verdict():
    f = rp.verdict_sparsity
    dense = [[5, 5], [5, 5], [5, 5]]
    one = [[1, 1], [1, 1], [1, 1]]
    rmse = {0.0: [2.2, 2.2, 2.3], 1.0: [3.0, 3.1, 2.9]}
    mean_pose = [9.0] * 3
    held = {0.0: [2.0, 2.0, 2.0], 1.0: [1.5, 1.6, 1.4]}
    shrunk = {0.0: [2.0, 2.0, 2.0], 1.0: [0.05, 0.06, 0.04]}
    assert f({0.0: dense, 1.0: one}, rmse, mean_pose, held).outcome == C
    # one unit, but the model no longer moves: one part confirmed, the other (it suffices) contradicted
    assert f({0.0: dense, 1.0: one}, {0.0: rmse[0.0], 1.0: [9.5, 9.6, 9.4]}, mean_pose, held).outcome == P
    assert f({0.0: dense, 1.0: [[3, 4], [2, 3], [4, 4]]}, rmse, mean_pose, held).outcome == X
    # units stay on but the code shrank: the L1 was met by shrinking, the test had no power
    v = f({0.0: dense, 1.0: dense}, rmse, mean_pose, shrunk)
    assert v.outcome == I and "shrank" in v.evidence
    assert f({0.0: dense, 1.0: [[1, 1], [3, 3], [1, 2]]}, rmse, mean_pose, held).outcome == I


# -- the quick run ---------------------------------------------------------------------------------------------


@pytest.fixture()
def one_thread():  # type: ignore[no-untyped-def]
    """What the script's main() does: one torch thread (tiny networks, a shared machine)."""
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(1)
    yield
    torch.set_num_threads(before)


def test_quick_run_covers_every_experiment(cmu35, tmp_path, one_thread):
    path = rp.run(rp.QUICK, tmp_path, quick=True)
    text = path.read_text()
    assert re.findall(r"^## (\d+)\. ", text, flags=re.M) == [str(i) for i in range(1, 11)]
    outcomes = "|".join(re.escape(o) for o in rp.OUTCOMES)
    in_sections = re.findall(rf"\*\*Verdict: ({outcomes})\.\*\*", text)
    assert len(in_sections) == 10
    summary = re.search(r"## Verdicts\n\n(.*?)\n\n", text, flags=re.S)
    assert summary is not None
    rows = [line.split(" | ") for line in summary.group(1).splitlines()[2:]]
    assert [row[1] for row in rows] == in_sections
    assert "Quick mode" in text and f"seeds {', '.join(map(str, rp.QUICK.seeds))}" in text
    assert f"{rp.QUICK.steps} training steps per model" in text
    for name in ("exp5-loss.png", "exp6-reconstruction.png", "exp8-joints.png", "exp9-latent.png", "exp9-walk-to-run.png"):
        assert (tmp_path / "reproduction" / name).read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
        assert f"(reproduction/{name})" in text
    # the sparsity rows: both decoders, every mu of the quick run
    assert "| 1 | unit-norm |" in text and "| 1 | free |" in text
