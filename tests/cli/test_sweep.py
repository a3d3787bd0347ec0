"""``mocapdmp sweep``, ``info SWEEP.h5`` and ``plot sweep``: real (tiny) trainings through the command line.

Six trials of 24 frames, two settings, three folds, trainings of a few
steps (``MOCAPDMP_MAX_STEPS``): what is checked is what the command does
with the cells, not how well they train (that is benchmarks/sweep.py).
The cells run in this process here (worker processes cost a start each):
the guide's sweep (tests/test_docs.py) runs real trainings in two worker
processes, tests/services/test_sweep_ray.py on the Ray engine.
"""

from __future__ import annotations

import json
import socket
import subprocess
import sys

import numpy as np
import pytest

from mocapdmp.io.sweep import SweepRow, add_rows, read_sweep

from ..helpers import ROOT
from ..services.sweep_work import six_trials
from .helpers import run

ARGS = ["--grid", "dmp.basis=5,10", "--folds", "3", "--metric", "rollout", "--metric", "observe:8"]


@pytest.fixture()
def data(cmu35, tmp_path, monkeypatch):  # type: ignore[no-untyped-def]
    monkeypatch.setenv("MOCAPDMP_MAX_STEPS", "5")  # the worker processes inherit it
    return six_trials(cmu35, tmp_path / "six.h5")


def metrics(cells):  # type: ignore[no-untyped-def]
    return np.array([[c["metric"]["rollout"], c["metric"]["observe:8"]] for c in cells])


def test_sweep_runs_every_cell_and_a_rerun_reuses_them(data, tmp_path):
    out = tmp_path / "sweep.h5"
    r = run("sweep", data, *ARGS, "--workers", "0", "--out", out, "--json")
    assert r.exit_code == 0, r.stderr
    cells = json.loads(r.stdout)["cells"]
    assert [(c["params"], c["fold"], c["seed"]) for c in cells] == [({"dmp.basis": b}, f, 0) for b in (5, 10) for f in range(3)]
    assert all(c["error"] is None and c["attempts"] == 1 for c in cells)
    assert "6/6" in r.stderr and "sweep: 6 cells, 0 already in the file" in r.stderr  # the progress bar counted them
    best = json.loads(r.stdout)["best"]["rollout"]
    assert best["validation_folds"] == [0, 1] and best["report_folds"] == [2] and "validation folds 0,1 only" in best["note"]
    # a rerun into the same file reuses every cell: nothing is trained
    again = run("sweep", data, *ARGS, "--workers", "0", "--out", out)
    assert again.exit_code == 0, again.stderr
    assert "6 cells: 6 reused, 0 ran (0 failed)" in again.stdout and "best for rollout: dmp.basis=" in again.stdout
    info = run("info", out, "--json")
    assert info.exit_code == 0 and json.loads(info.stdout)["cells"] == cells
    assert metrics(cells).shape == (6, 2) and np.isfinite(metrics(cells)).all()
    # the bound on training steps travels in the cells (and the protocol), not only in this environment
    assert read_sweep(out).protocol["fixed_settings"]["steps"] == 5
    plot = run("plot", "sweep", out, "--out", tmp_path / "sweep.png")
    assert plot.exit_code == 0, plot.stderr
    assert (tmp_path / "sweep.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"


def test_bad_options_are_one_line_and_change_nothing(data, tmp_path):
    out = tmp_path / "sweep.h5"
    r = run("sweep", data, "--grid", "dmp.bases=5", "--folds", "3", "--out", out)
    assert r.exit_code == 2 and "dmp.basis" in r.stderr  # a usage error that lists the valid keys
    r = run("sweep", data, "--folds", "3", "--address", "auto", "--out", out)
    assert r.exit_code == 2 and "--engine ray" in r.stderr
    r = run("sweep", data, "--folds", "3", "--engine", "ray", "--address", "nonsense", "--out", out)
    assert r.exit_code == 2 and "HOST:PORT" in r.stderr
    with socket.socket() as s:  # a port nothing listens on
        s.bind(("127.0.0.1", 0))
        port = s.getsockname()[1]
    r = run("sweep", data, "--folds", "3", "--engine", "ray", "--address", f"127.0.0.1:{port}", "--out", out)
    assert r.exit_code == 1 and "no Ray cluster answers there" in r.stderr  # at once: Ray itself would wait minutes
    r = run("sweep", data, "--folds", "7", "--out", out)
    assert r.exit_code == 1 and "holds out no trial" in r.stderr and r.stderr.count("\n") == 1
    r = run("sweep", data, "--folds", "3", "--out", data)  # a dataset file is no sweep file: never overwritten
    assert r.exit_code == 1 and "not a sweep file" in r.stderr
    assert not out.exists()
    add_rows(out, {"kind": "sweep", "data": "another", "folds": {}, "metrics": ["rollout"], "fixed_settings": {}},
             [SweepRow(params={}, fold=0, seed=0, metrics={"rollout": 1.0})])  # fmt: skip
    r = run("sweep", data, "--folds", "3", "--out", out)
    assert r.exit_code == 1 and "holds a sweep of other data" in r.stderr
    assert len(read_sweep(out).rows) == 1


PROBE = """
import json, sys
from mocapdmp.cli import main
for args in (['info', sys.argv[1]], ['info', sys.argv[1], '--json']):
    sys.argv = ['mocapdmp', *args]
    try:
        main()
    except SystemExit as e:
        assert not e.code, (args, e.code)
print('MODULES:' + ' '.join(sorted(m for m in ('torch', 'ray', 'matplotlib') if m in sys.modules)))
"""


def test_info_of_a_sweep_file_imports_no_torch_and_no_ray(tmp_path):
    path = tmp_path / "sweep.h5"
    rows = [SweepRow(params={"dmp.basis": b}, fold=f, seed=0, metrics={"rollout": b + f}, seconds=1.0, host="h")
            for b in (5, 10) for f in range(2)]  # fmt: skip
    add_rows(path, {"kind": "sweep", "metrics": ["rollout"], "grid": {"dmp.basis": [5, 10]}, "seeds": [0],
                    "folds": {"spec": "2", "held_out": [["a"], ["b"]]}, "validation": [0]}, rows)  # fmt: skip
    proc = subprocess.run([sys.executable, "-c", PROBE, str(path)], cwd=ROOT, capture_output=True, text=True)
    assert proc.returncode == 0, proc.stderr
    lines = proc.stdout.splitlines()
    assert lines[-1] == "MODULES:"  # neither torch, nor ray, nor matplotlib
    cells = json.loads(lines[-2])["cells"]
    assert [c["metric"] for c in cells] == [5.0, 6.0, 10.0, 11.0]
    assert "best for rollout: dmp.basis=5: 5.000 on the validation folds, 6.000 on the report folds" in proc.stdout
