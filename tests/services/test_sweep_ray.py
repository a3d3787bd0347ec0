"""The sweep's Ray engine, for real: a local cluster of 2 CPUs on the loopback interface, started once.

Everything that needs the cluster is in this one test, so that the suite
starts Ray once whichever worker runs it: the ``sweep`` command joining the
cluster from another process (``--engine ray --address``) gives the
figures of the same cells trained in this process; and a cell whose Ray
worker is killed with SIGKILL runs once more.
"""

from __future__ import annotations

import json
import os
import signal
import subprocess
import sys
import threading
import time
from pathlib import Path

import numpy as np

from mocapdmp.io.sweep import read_sweep
from mocapdmp.services.sweep import Cell, run_cells, sweep
from mocapdmp.services.sweep.engines import start_local_cluster

from . import sweep_work
from .sweep_work import killed_once, six_trials

ARGS = ["--grid", "dmp.basis=5,10", "--folds", "3", "--metric", "rollout", "--metric", "observe:8"]


def kill_when_started(folder: Path, found: list[int]) -> None:
    marker = folder / "fold1.pid"
    deadline = time.monotonic() + 600  # a hang guard: the loop leaves as soon as the cell starts
    while time.monotonic() < deadline and not (marker.exists() and marker.read_text().endswith("\n")):
        time.sleep(0.02)
    found.append(int(marker.read_text()))
    os.kill(found[0], signal.SIGKILL)


def test_the_ray_engine_gives_the_figures_of_the_local_one_and_retries_a_killed_worker_once(cmu35, tmp_path, monkeypatch):
    monkeypatch.setenv("MOCAPDMP_MAX_STEPS", "5")  # inherited by the command and the cluster's workers
    data = six_trials(cmu35, tmp_path / "six.h5")
    ray = start_local_cluster(2)
    try:
        address = ray.get_runtime_context().gcs_address
        assert address.startswith("127.0.0.1:"), address  # the cluster listens on the loopback interface only
        # the command, from another process, joins this cluster
        out = tmp_path / "ray.h5"
        exe = Path(sys.executable).parent / "mocapdmp"
        proc = subprocess.run([str(exe), "sweep", str(data), *ARGS, "--engine", "ray", "--address", address, "--out",
                               str(out), "--json"], capture_output=True, text=True, timeout=1800)  # fmt: skip  (a hang guard only)
        assert proc.returncode == 0, proc.stderr[-3000:]
        on_ray = json.loads(proc.stdout)["cells"]
        assert "Ray tasks on the cluster at" in proc.stderr and "6/6" in proc.stderr
        # the same cells in this process
        here = sweep(data, tmp_path / "here.h5", folds=3, grid=["dmp.basis=5,10"], metrics=["rollout", "observe:8"], workers=0)
        assert [(c["params"], c["fold"]) for c in on_ray] == [(r.params, r.fold) for r in here.cells.rows]
        got = np.array([[c["metric"]["rollout"], c["metric"]["observe:8"]] for c in on_ray])
        want = np.array([[r.metrics["rollout"], r.metrics["observe:8"]] for r in here.cells.rows])
        np.testing.assert_allclose(got, want, rtol=1e-6)
        # a Ray worker killed mid-cell: the cell runs again in another worker, the others once
        ray.cloudpickle.register_pickle_by_value(sweep_work)  # the cluster's workers cannot import the tests
        found: list[int] = []
        killer = threading.Thread(target=kill_when_started, args=(tmp_path, found), daemon=True)
        killer.start()
        cells = [Cell(params={}, fold=f, seed=0) for f in range(4)]
        result = run_cells(cells, killed_once, (str(tmp_path), False), engine="ray", out=tmp_path / "killed.h5")
        killer.join(10)
        assert found and [r.ok for r in result.rows] == [True] * 4
        assert [r.attempts for r in result.rows] == [1, 2, 1, 1]
        assert len(read_sweep(tmp_path / "killed.h5").rows) == 4
    finally:
        ray.shutdown()
