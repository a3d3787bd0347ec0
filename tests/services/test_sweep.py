"""The sweep service: its plan (grid, folds, metrics, seeds), its file, its engines and how they survive failures.

The engine tests run cheap work functions (tests/services/sweep_work.py, a
module the worker processes import quickly), so that what they check (every cell
once, a failing cell's error, a killed worker's cell retried once, Ctrl-C
keeping finished cells) takes no training. The sweep of real trainings is
tests/cli/test_sweep.py's, the Ray engine tests/services/test_sweep_ray.py's.
"""

from __future__ import annotations

import json
import math
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np
import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from mocapdmp.core.errors import ConfigError, MocapDmpError, OutputExistsError, UnknownNameError
from mocapdmp.core.motion import Motion
from mocapdmp.io.sweep import SweepRow, add_rows, existing_rows, is_sweep_file, read_sweep
from mocapdmp.services.sweep import Cell, choose, make_folds, parse_grid, parse_metric, parse_seeds, run_cells
from mocapdmp.services.sweep.engines import ATTEMPTS, LocalEngine
from mocapdmp.services.sweep.spec import parse_metrics, parse_validation, style_of

from ..helpers import ROOT, as_from_a_terminal
from .sweep_work import arithmetic, diverges, killed_once, slow

def cells_of(values, folds=3, seeds=(0,)):  # type: ignore[no-untyped-def]
    return [Cell(params={"x": v}, fold=f, seed=s) for v in values for s in seeds for f in range(folds)]


# --- the plan -------------------------------------------------------------------------------------


def test_grid_values_are_typed_and_checked_as_train_set_checks_them():
    grid = parse_grid(["dmp.basis=10,20", "network.latent=3", "network.layers=60,42,25,5;36,20,5", "noise.kind=none,limbs"])
    assert grid == {"dmp.basis": (10, 20), "network.latent": (3,), "network.layers": ([60, 42, 25, 5], [36, 20, 5]),
                    "noise.kind": (None, "limbs")}  # fmt: skip
    with pytest.raises(UnknownNameError, match="dmp.basis"):  # the error lists the valid keys
        parse_grid(["dmp.bases=10"])
    with pytest.raises(ConfigError, match="whole number"):
        parse_grid(["dmp.basis=10,twenty"])
    with pytest.raises(ConfigError, match="--seeds"):
        parse_grid(["runtime.seed=1,2"])
    with pytest.raises(ConfigError, match="twice"):
        parse_grid(["dmp.basis=10,10"])


def test_metrics_and_seeds_parse_and_refuse_what_they_do_not_know():
    assert [m.name for m in parse_metrics([])] == ["rollout"]
    m = parse_metric("reconstruct:right-leg:dae")
    assert (m.kind, m.missing, m.method) == ("reconstruct", "right-leg", "dae")
    assert parse_metric("observe:10").observe == 10
    for bad in ("observe:0", "observe:x", "rollout:3", "reconstruct:"):
        with pytest.raises(ConfigError):
            parse_metric(bad)
    with pytest.raises(UnknownNameError, match="observe:K"):
        parse_metric("speed")
    with pytest.raises(ConfigError, match="twice"):
        parse_metrics(["rollout", "rollout"])
    assert parse_seeds("0,2-4") == (0, 2, 3, 4) and parse_seeds(None) == (0,)
    with pytest.raises(ConfigError):
        parse_seeds("1,1")
    assert parse_validation(None, 5) == (0, 1, 2) and parse_validation("3,1", 5) == (1, 3)
    with pytest.raises(ConfigError):
        parse_validation("5", 5)


def motions(tiny_skeleton, names_labels):  # type: ignore[no-untyped-def]
    channels = tiny_skeleton.channels
    return [Motion(values=np.zeros((3, len(channels))), channels=channels, fps=30.0, skeleton=tiny_skeleton, name=n,
                   label=lab) for n, lab in names_labels]  # fmt: skip


def test_k_folds_are_stratified_by_label_in_file_order(tiny_skeleton):
    ms = motions(tiny_skeleton, [("w1", "walk"), ("r1", "run"), ("w2", "walk"), ("w3", "walk"), ("r2", "run"),
                                 ("w4", "walk"), ("r3", "run")])  # fmt: skip
    assert make_folds(ms, 3) == (("w1", "r1", "w4"), ("w2", "r2"), ("w3", "r3"))
    assert make_folds(ms, "loo") == tuple((m.name,) for m in ms)
    with pytest.raises(ConfigError, match="fold 4 holds out no trial"):
        make_folds(ms, 8)
    with pytest.raises(ConfigError, match="holds out every 'run' trial"):
        make_folds(ms[:3], "loo")  # one run only
    with pytest.raises(ConfigError, match="at least 2"):
        make_folds(ms, 1)
    with pytest.raises(UnknownNameError):
        make_folds(ms, "halves")


def test_style_folds_hold_out_every_trial_of_a_style(tiny_skeleton):
    ms = motions(tiny_skeleton, [("walk_happy_001", "walk"), ("walk_happy_002", "walk"), ("walk_sad_001", "walk"),
                                 ("run_happy_001", "run"), ("run_sad_001", "run")])  # fmt: skip
    assert style_of(ms[0]) == "happy"
    assert make_folds(ms, "by-style") == (("walk_happy_001", "walk_happy_002", "run_happy_001"),
                                          ("walk_sad_001", "run_sad_001"))  # fmt: skip
    with pytest.raises(ConfigError, match="no style"):
        make_folds(motions(tiny_skeleton, [("35_01", "walk"), ("35_02", "walk")]), "by-style")


def row(x, fold, value, seed=0, error=""):  # type: ignore[no-untyped-def]
    return SweepRow(params={"x": x}, fold=fold, seed=seed, metrics={} if error else {"m": value}, error=error)


def test_the_best_setting_is_chosen_on_the_validation_folds_only():
    # x=1 is best on folds 0 and 1 (validation), x=2 on fold 2 (report): the report fold must not decide
    rows = [row(1, 0, 1.0), row(1, 1, 1.0), row(1, 2, 9.0), row(2, 0, 2.0), row(2, 1, 2.0), row(2, 2, 0.5)]
    c = choose(rows, "m", validation=(0, 1), n_folds=3, seeds=(0,))
    assert c.params == {"x": 1} and c.validation_mean == 1.0 and c.report_mean == 9.0
    assert c.report_folds == (2,) and "validation folds 0,1 only" in c.note
    # a setting with a failed validation cell is not a candidate, however good its other cells
    rows[3] = row(2, 0, 0.0, error="diverged")
    rows[0] = row(1, 0, 5.0)
    c = choose(rows, "m", validation=(0, 1), n_folds=3, seeds=(0,))
    assert c.params == {"x": 1} and (c.candidates, c.incomplete) == (1, 1)
    every = choose(rows, "m", validation=(0, 1, 2), n_folds=3, seeds=(0,))
    assert every.report_mean is None and "no fold is left" in every.note


# --- the file -----------------------------------------------------------------------------------

text = st.text(st.characters(blacklist_categories=("Cs",), blacklist_characters="\x00"), max_size=12)
finite = st.floats(allow_nan=False, allow_infinity=False, width=64)
rows_strategy = st.lists(
    st.builds(
        SweepRow,
        params=st.dictionaries(st.sampled_from(["dmp.basis", "network.latent", "noise.kind"]),
                               st.one_of(st.integers(-5, 500), finite, text, st.none(), st.lists(st.integers(1, 99), max_size=4)),
                               max_size=3),  # fmt: skip
        fold=st.integers(0, 40), seed=st.integers(0, 2**31), metrics=st.dictionaries(st.sampled_from(["rollout", "observe:10"]), finite),
        seconds=st.floats(0, 1e5), host=text, error=text.map(lambda s: " ".join(s.split())), attempts=st.integers(1, 2),
    ),
    min_size=1, max_size=6, unique_by=lambda r: r.key,
)  # fmt: skip


@settings(max_examples=15, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture])
@given(rows=rows_strategy)
def test_sweep_rows_round_trip(tmp_path, rows):
    path = tmp_path / "s.h5"
    add_rows(path, {"kind": "test", "data": "d"}, rows, replace=True)
    back = read_sweep(path)
    assert back.protocol == {"kind": "test", "data": "d"}
    assert back.rows == tuple(rows)
    assert is_sweep_file(path)


def test_adding_rows_replaces_a_cell_and_refuses_another_protocol(tmp_path):
    path = tmp_path / "s.h5"
    add_rows(path, {"data": "a"}, [row(1, 0, 1.0), row(1, 1, 2.0, error="boom")], same=("data",))
    add_rows(path, {"data": "a"}, [row(1, 1, 3.0)], same=("data",))
    assert [(r.fold, r.metrics, r.error) for r in read_sweep(path).rows] == [(0, {"m": 1.0}, ""), (1, {"m": 3.0}, "")]
    with pytest.raises(OutputExistsError, match="other data"):
        add_rows(path, {"data": "b"}, [row(1, 2, 1.0)], same=("data",))
    with pytest.raises(OutputExistsError, match="other data"):
        existing_rows(path, {"data": "b"}, same=("data",))
    assert len(read_sweep(path).rows) == 2  # the refused rows changed nothing
    other = tmp_path / "not-a-sweep.h5"
    other.write_bytes(b"not hdf5")
    with pytest.raises(OutputExistsError, match="not a sweep file"):
        existing_rows(other, {})


APPEND = """
import sys
from mocapdmp.io.sweep import SweepRow, add_rows
for i in range(6):
    add_rows(sys.argv[1], {"data": "a"}, [SweepRow(params={"x": sys.argv[2]}, fold=i, seed=0, metrics={"m": i})], same=("data",))
"""


def test_two_processes_adding_to_one_sweep_file_lose_no_row(tmp_path):
    path = tmp_path / "s.h5"
    procs = [subprocess.Popen([sys.executable, "-c", APPEND, str(path), name]) for name in ("a", "b")]
    assert [p.wait(60) for p in procs] == [0, 0]
    got = {(r.params["x"], r.fold) for r in read_sweep(path).rows}
    assert got == {(name, i) for name in ("a", "b") for i in range(6)}


# --- the engines -----------------------------------------------------------------------------------


def test_two_worker_processes_give_the_rows_of_one_process_and_resume_reuses_them(tmp_path):
    cells = cells_of([1, 2, 3])
    events = []
    two = run_cells(cells, arithmetic, 10.0, workers=2, out=tmp_path / "s.h5", protocol={"data": "a"}, same=("data",),
                    progress=events.append)  # fmt: skip
    here = run_cells(cells, arithmetic, 10.0, workers=0)
    assert [r.metrics["m"] for r in two.rows] == [r.metrics["m"] for r in here.rows] == [10 * x + f for x in (1, 2, 3) for f in range(3)]
    assert len({r.metrics["pid"] for r in two.rows}) == 2 and os.getpid() not in {r.metrics["pid"] for r in two.rows}
    assert [e.done for e in events] == list(range(10)) and events[-1].total == 9 and events[0].row is None
    assert (two.ran, two.reused) == (9, 0)
    again = run_cells([*cells, *cells_of([4])], arithmetic, 10.0, workers=0, out=tmp_path / "s.h5", protocol={"data": "a"},
                      same=("data",))  # fmt: skip
    assert (again.reused, again.ran) == (9, 3)
    assert again.rows[:9] == two.rows  # reused exactly as stored
    assert len(read_sweep(tmp_path / "s.h5").rows) == 12


def test_a_failing_cell_records_its_error_and_the_others_go_on(tmp_path):
    cells = cells_of([1, "boom", 2], folds=2)
    result = run_cells(cells, arithmetic, 1.0, workers=0, out=tmp_path / "s.h5")
    errors = [r.error for r in result.rows]
    assert errors == ["", "", "ValueError: this setting cannot be trained", "ValueError: this setting cannot be trained", "", ""]
    assert result.failed == 2 and [r.metrics.get("m") for r in result.rows if r.ok] == [1.0, 2.0, 2.0, 3.0]
    # a rerun runs the failed cells again and reuses the rest
    again = run_cells(cells, arithmetic, 1.0, workers=0, out=tmp_path / "s.h5")
    assert (again.reused, again.ran, again.failed) == (4, 2, 2)
    # a metric that is not a number (a diverged training) fails its cell, and the file stays readable
    nan = run_cells([Cell(params={}, fold=f, seed=0) for f in range(2)], diverges, None, workers=0, out=tmp_path / "n.h5")
    assert [r.error for r in nan.rows] == ["rollout is nan (not a finite number: did the training diverge?)", ""]
    assert [r.metrics for r in read_sweep(tmp_path / "n.h5").rows] == [{"observe:10": 2.0}, {"rollout": 1.0, "observe:10": 2.0}]


def test_kill_9_of_a_worker_loses_only_that_cells_progress(tmp_path):
    """A worker killed with SIGKILL mid-cell: that cell runs once more, in a fresh worker, and the other cells
    are untouched; a cell whose worker dies every time is an error after its second attempt, and the rest go on."""
    path = tmp_path / "s.h5"
    found: list[int] = []

    def kill_when_started() -> None:
        marker = tmp_path / "fold1.pid"
        deadline = time.monotonic() + 600  # a hang guard: the loop leaves as soon as the cell starts
        while time.monotonic() < deadline and not (marker.exists() and marker.read_text().endswith("\n")):
            time.sleep(0.01)
        found.append(int(marker.read_text()))
        os.kill(found[0], signal.SIGKILL)

    killer = threading.Thread(target=kill_when_started, daemon=True)
    killer.start()
    cells = [Cell(params={}, fold=f, seed=0) for f in range(5)]
    result = run_cells(cells, killed_once, (str(tmp_path), True), workers=2, out=path)
    killer.join(10)
    assert found, "the worker of fold 1 never started"
    assert [r.ok for r in result.rows] == [True, True, True, False, True]
    assert [r.attempts for r in result.rows] == [1, 2, 1, ATTEMPTS, 1]
    assert [r.metrics.get("m") for r in result.rows] == [0.0, 1.0, 2.0, None, 4.0]
    assert result.rows[3].error == "its worker was killed (SIGKILL) twice"
    assert int((tmp_path / "fold1.pid").read_text()) != found[0]  # the retry ran in a fresh worker
    assert sorted(read_sweep(path).rows, key=lambda r: r.fold) == list(result.rows)  # every row in the file, as returned


def test_work_that_cannot_reach_the_workers_is_one_error():
    with pytest.raises(ConfigError, match="module-level function"):
        run_cells(cells_of([1]), lambda shared, cell: {}, None, workers=1)  # a lambda cannot be pickled by name
    assert LocalEngine(4, None).threads >= 1 and LocalEngine(1, 3).threads == 3


INTERRUPTED = """
import sys
sys.path.insert(0, sys.argv[2])
from mocapdmp.services.sweep import Cell, run_cells
from tests.services.sweep_work import held_from_fold_2
cells = [Cell(params={}, fold=f, seed=0) for f in range(40)]
run_cells(cells, held_from_fold_2, 0.05, workers=1, out=sys.argv[1])
"""


def test_ctrl_c_keeps_the_finished_cells_and_a_rerun_reuses_them(tmp_path):
    path = tmp_path / "s.h5"
    proc = subprocess.Popen([sys.executable, "-c", INTERRUPTED, str(path), str(ROOT)], stderr=subprocess.PIPE, text=True,
                            preexec_fn=as_from_a_terminal)  # fmt: skip
    deadline = time.monotonic() + 600  # a hang guard: the loop leaves as soon as two cells are written
    done = 0
    while time.monotonic() < deadline and proc.poll() is None:
        if path.exists():
            try:
                done = len(read_sweep(path).rows)
            except MocapDmpError:
                done = 0  # the file is replaced atomically: a read never sees half of it, but may race the rename
            if done >= 2:
                break
        time.sleep(0.02)
    assert done >= 2 and proc.poll() is None, proc.stderr.read() if proc.stderr else ""
    proc.send_signal(signal.SIGINT)
    _, stderr = proc.communicate(timeout=600)  # a hang guard, not a speed limit: it returns as soon as the sweep stops
    assert proc.returncode != 0 and "KeyboardInterrupt" in stderr
    kept = read_sweep(path).rows
    assert len(kept) == 2 and all(r.ok for r in kept)
    assert [r.fold for r in kept] == list(range(len(kept)))
    again = run_cells([Cell(params={}, fold=f, seed=0) for f in range(40)], slow, 0.0, workers=0, out=path)
    assert again.reused == len(kept) and again.ran == 40 - len(kept)
    assert not list(tmp_path.glob(".s.h5.*"))  # no temporary file or lock left behind
    assert all(math.isfinite(r.seconds) for r in again.rows)
    json.dumps([r.metrics for r in again.rows])
