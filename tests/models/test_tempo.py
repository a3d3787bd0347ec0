"""A model that follows tempo: generate at another cadence, a trial's length sets its tempo, samples carry theirs."""

from __future__ import annotations

import numpy as np
import pytest

from mocapdmp.core import ConfigError
from mocapdmp.core.motion import resample_values
from mocapdmp.models import TrainConfig
from mocapdmp.models.evaluation import reproduce
from mocapdmp.models.generation import generate
from mocapdmp.models.inference import trial_phases
from mocapdmp.services import load_model, save_model, train

WALKS = (1, 2, 3, 4, 5, 6)


@pytest.fixture(scope="module")
def model(cmu35_30fps):
    return train([cmu35_30fps[n] for n in WALKS], TrainConfig(model="dmp", n_bases=15))


def cadence(model, motion) -> float:  # type: ignore[no-untyped-def]
    """Cycles per second of a motion, from its frames' phases on the walk's limit cycle."""
    ph = trial_phases(model, model.values_of(motion), "walk")
    return float((ph[-1] - ph[0]) / (2 * np.pi) / ((motion.n_frames - 1) / motion.fps))


def test_the_walk_keeps_a_tempo_model_through_its_checkpoint(model, tmp_path):
    mv = model.movement("walk")
    assert mv.tempo is not None and mv.tempo.loading.shape == (mv.distribution.rank,)
    back = load_model(save_model(model, tmp_path / "m.h5")).movement("walk").tempo
    np.testing.assert_array_equal(back.loading, mv.tempo.loading)
    assert back.log_cycles == mv.tempo.log_cycles


@pytest.mark.parametrize("factor", [0.8, 1.2])
def test_generate_at_a_tempo_walks_at_that_cadence(model, factor):
    base = 1.0 / model.movement("walk").dmp.period_
    out = generate(model, "walk", frames=240, tempo=factor).motion
    assert cadence(model, out) == pytest.approx(factor * base, rel=0.05)


def test_tempo_and_tau_are_one_choice(model):
    with pytest.raises(ConfigError, match="--tempo or --tau"):
        generate(model, "walk", tempo=1.1, tau=2.0)
    with pytest.raises(ConfigError, match="positive factor"):
        generate(model, "walk", tempo=0.0)


def test_a_slowed_trial_given_its_length_is_rolled_out_at_its_tempo(model, cmu35_30fps):
    trial = cmu35_30fps[8]  # not a training walk
    n = int(round((trial.n_frames - 1) * 1.25)) + 1
    slow = trial.replace(values=resample_values(trial.values, n))  # 1.25x as long at the same rate: slower
    rep = reproduce(model, slow, tempo_from="length")
    tempo = model.movement("walk").tempo
    period = tempo.period_for_length(slow.n_frames, 1 / 30)
    assert any("from its length" in n for n in rep.notes)
    out = model.map.complete(rep.modelled, model.movement("walk").fill, name="r", fps=30)
    assert cadence(model, out) == pytest.approx(1 / period, rel=0.05)
    free = reproduce(model, slow)  # without the length: the movement's own tempo
    assert cadence(model, model.map.complete(free.modelled, model.movement("walk").fill, name="f", fps=30)) == \
        pytest.approx(1 / model.movement("walk").dmp.period_, rel=0.05)


def test_a_slowed_trial_s_first_frames_move_its_tempo_towards_theirs_where_asked(model, cmu35_30fps):
    trial = cmu35_30fps[8]  # not a training walk
    n = int(round((trial.n_frames - 1) * 1.25)) + 1
    slow = trial.replace(values=resample_values(trial.values, n))
    fill = model.movement("walk").fill
    own = 1 / model.movement("walk").dmp.period_
    by_frames = reproduce(model, slow, observe=40, tempo_from="frames")
    as_trained = reproduce(model, slow, observe=40)  # the default: the movement's own period
    got = cadence(model, model.map.complete(by_frames.modelled, fill, name="f", fps=30))
    assert cadence(model, model.map.complete(as_trained.modelled, fill, name="m", fps=30)) == pytest.approx(own, rel=0.1)
    # slower than the trained cadence, not all the way: the prior is the training walks' spread of period, narrow
    assert own / 1.25 < got < 0.97 * own
    with pytest.raises(ConfigError, match="--observe"):
        reproduce(model, slow, tempo_from="frames")


def test_the_commands_take_a_tempo(model, cmu35, tmp_path):
    import json

    from ..cli.helpers import run

    path = save_model(model, tmp_path / "m.h5")
    out = tmp_path / "slow.amc"
    r = run("generate", path, "--movement", "walk", "--tempo", 0.8, "--cycles", 3, "--out", out, "--json")
    assert r.exit_code == 0, r.stderr
    assert json.loads(r.stdout)["frames"] > 3 * model.movement("walk").dmp.period_ / 0.8 * 30 - 2
    bad = run("generate", path, "--movement", "walk", "--tempo", 0, "--out", tmp_path / "x.amc")
    assert bad.exit_code == 2 and not (tmp_path / "x.amc").exists()
    amc = cmu35 / "30fps" / "35_08.amc"
    e = run("evaluate", path, amc, "--asf", cmu35 / "35.asf", "--fps", 30, "--label", "walk", "--tempo-from", "length",
            "--json")  # fmt: skip
    assert e.exit_code == 0, e.stderr
    assert np.isfinite(json.loads(e.stdout)["mean_rmse_deg"])
    assert run("evaluate", path, amc, "--asf", cmu35 / "35.asf", "--fps", 30, "--tempo-from", "pace").exit_code == 2
