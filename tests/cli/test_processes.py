"""Real processes: concurrent writers, Ctrl-C at every stage of a command, the lock's timeout.

Ctrl-C is delivered at a chosen stage deterministically: the child process
runs the console script's entry point with an import hook (start-up) or a
wrapped library function (the HDF5 write) that sends SIGINT to itself at
that point.
"""

from __future__ import annotations

import os
import signal
import subprocess
import sys
import textwrap
from pathlib import Path

import pytest

from mocapdmp.io import read_dataset
from mocapdmp.io.atomic import writer_lock

from ..helpers import ROOT, as_from_a_terminal


def big_amc(cmu35: Path, path: Path, copies: int) -> Path:
    """35_01 repeated and renumbered (as benchmarks/amc_parse.py makes its input)."""
    lines = (cmu35 / "35_01.amc").read_text().splitlines()
    header = [ln for ln in lines if ln.startswith((":", "#"))]
    frames: list[list[str]] = []
    for ln in lines[len(header) :]:
        if ln.strip().isdigit():
            frames.append([])
        else:
            frames[-1].append(ln)
    out, k = list(header), 1
    for _ in range(copies):
        for frame in frames:
            out += [str(k), *frame]
            k += 1
    path.write_text("\n".join(out) + "\n")
    return path


def cli(args: list[object], *, before: str = "", env: dict[str, str] | None = None) -> subprocess.Popen:
    """``mocapdmp ARGS`` in a child process, after the Python code ``before``."""
    code = textwrap.dedent(before) + "\nimport sys\nsys.argv = ['mocapdmp', *sys.argv[1:]]\nfrom mocapdmp.cli import main\nmain()\n"
    return subprocess.Popen(
        [sys.executable, "-c", code, *map(str, args)], cwd=ROOT, stdout=subprocess.PIPE, stderr=subprocess.PIPE,
        text=True, env={**os.environ, **(env or {})}, preexec_fn=as_from_a_terminal,
    )  # fmt: skip


def python_catches_sigint(proc: subprocess.Popen) -> None:
    """Wait until the child's interpreter has installed its SIGINT handler (Linux: /proc SigCgt).

    Before that, Ctrl-C kills any Python process (exit -2), whatever the
    program does; on a loaded machine interpreter start-up can outlast a
    fixed delay. Elsewhere this returns at once.
    """
    import time

    status = Path(f"/proc/{proc.pid}/status")
    while proc.poll() is None and status.exists():
        try:
            line = next(x for x in status.read_text().splitlines() if x.startswith("SigCgt:"))
        except (OSError, StopIteration):
            return
        if int(line.split()[1], 16) & (1 << (signal.SIGINT - 1)):
            return
        time.sleep(0.005)


def finish(proc: subprocess.Popen) -> tuple[int, str, str]:
    out, err = proc.communicate()
    return proc.returncode, out, err


def test_concurrent_imports_keep_every_motion(cmu35, tmp_path):
    asf = cmu35 / "35.asf"
    a = big_amc(cmu35, tmp_path / "a.amc", 12)
    b = big_amc(cmu35, tmp_path / "b.amc", 12)
    h5 = tmp_path / "d.h5"
    for round_ in range(3):
        procs = [cli(["import-amc", f, "--asf", asf, "--fps", 120, "--out", h5, "--name", f"{f.stem}{round_}"]) for f in (a, b)]
        results = [finish(p) for p in procs]
        assert [r[0] for r in results] == [0, 0], results
    assert sorted(read_dataset(h5).names) == sorted(f"{s}{r}" for s in "ab" for r in range(3))
    assert sorted(p.name for p in tmp_path.iterdir()) == ["a.amc", "b.amc", "d.h5"]  # no lock or temporary file left


def test_lock_timeout_is_one_line_and_changes_nothing(tiny_asf, tiny_amc, tmp_path):
    h5 = tmp_path / "d.h5"
    assert finish(cli(["import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", h5]))[0] == 0
    before = h5.read_bytes()
    with writer_lock(h5):
        code, _, err = finish(cli(["import-amc", tiny_amc, "--asf", tiny_asf, "--fps", 30, "--out", h5, "--name", "x"],
                                  env={"MOCAPDMP_LOCK_TIMEOUT": "0.3"}))  # fmt: skip
    assert code == 1 and err.count("\n") == 1, err
    assert "another process is writing this file (waited 0.3 s for its lock .d.h5.lock)" in err
    assert h5.read_bytes() == before


HOOK = """
import os, signal, sys
class _Interrupt:
    def find_spec(self, name, path=None, target=None):
        if name == {module!r}:
            sys.meta_path.remove(self)
            os.kill(os.getpid(), signal.SIGINT)
        return None
sys.meta_path.insert(0, _Interrupt())
"""

WRAP = """
import os, signal
import {module} as _m
_original = _m.{name}
def _wrapped(*args, **kwargs):
    for _ in range({times}):
        os.kill(os.getpid(), signal.SIGINT)
    {swallow}
    return _original(*args, **kwargs)
_m.{name} = _wrapped
"""
SWALLOW = "try:\n        return _original(*args, **kwargs)\n    except KeyboardInterrupt:\n        pass  # as h5py's callbacks do"


@pytest.mark.parametrize(
    ("stage", "before"),
    [
        ("start-up: importing typer", HOOK.format(module="typer")),
        ("start-up: importing numpy", HOOK.format(module="numpy")),
        ("typer parsing the options", WRAP.format(module="typer._click.core", name="Parameter.process_value", times=1, swallow="")),
        ("the command: importing h5py", HOOK.format(module="h5py")),
        ("the command: parsing the AMC", WRAP.format(module="mocapdmp.io.amc", name="_parse_block", times=1, swallow="")),
        ("the HDF5 write", WRAP.format(module="mocapdmp.io.hdf5", name="write_motion", times=1, swallow="")),
        ("the HDF5 write, swallowed", WRAP.format(module="mocapdmp.io.hdf5", name="write_motion", times=1, swallow=SWALLOW)),
        ("the HDF5 write, twice", WRAP.format(module="mocapdmp.io.hdf5", name="write_motion", times=2, swallow="")),
    ],
)
def test_ctrl_c_at_every_stage(cmu35, tmp_path, stage, before):
    asf = cmu35 / "35.asf"
    h5 = tmp_path / "d.h5"
    assert finish(cli(["import-amc", cmu35 / "30fps" / "35_02.amc", "--asf", asf, "--fps", 30, "--out", h5]))[0] == 0
    kept = h5.read_bytes()
    code, out, err = finish(cli(["import-amc", cmu35 / "35_01.amc", "--asf", asf, "--fps", 120, "--out", h5], before=before))
    assert code == 130, (stage, code, out, err)
    assert err == "error: interrupted; no file was changed\n", (stage, err)
    assert h5.read_bytes() == kept
    assert sorted(p.name for p in tmp_path.iterdir()) == ["d.h5"]


def test_ctrl_c_twice_while_a_checkpoint_is_written_keeps_it(cmu35, tmp_path):
    """The second Ctrl-C of a training run arrives while its checkpoint is written: it is finished."""
    out = tmp_path / "m.h5"
    before = WRAP.format(module="mocapdmp.io.checkpoint", name="write_skeleton", times=2, swallow="")
    code, _, err = finish(cli(["train", cmu35 / "30fps" / "35_17.amc", "--asf", cmu35 / "35.asf", "--fps", 30,
                               "--label", "run", "--model", "dmp", "--basis", 5, "--out", out], before=before))  # fmt: skip
    assert code == 130 and err.count("\n") == 1 and f"{out} was written in full" in err, err
    from mocapdmp.io import read_checkpoint

    assert read_checkpoint(out).kind == "dmp"


def test_ctrl_c_in_training_saves_and_says_how_to_resume(cmu35, tmp_path):
    """Ctrl-C during training: the checkpoint so far is written, the last word says so and how to go on, exit 130."""
    out = tmp_path / "m.h5"
    amc, asf = cmu35 / "30fps" / "35_02.amc", cmu35 / "35.asf"
    # SIGINT at the third training step the progress bar sees
    before = """
import os, signal
import mocapdmp.cli.models_cmds as _m
_original, _seen = _m.TrainingBar.__call__, []
def _wrapped(self, event):
    _seen.append(event)
    if len(_seen) == 3:
        os.kill(os.getpid(), signal.SIGINT)
    return _original(self, event)
_m.TrainingBar.__call__ = _wrapped
"""
    code, stdout, err = finish(cli(["train", amc, "--asf", asf, "--fps", 30, "--label", "walk", "--layers", "12,3",
                                    "--latent", 3, "--steps", 500, "--out", out], before=before))  # fmt: skip
    assert code == 130, (code, stdout, err)
    assert "error" not in err, err  # a saved, resumable checkpoint is no error
    assert f"stopped by Ctrl-C after 3 of 500 steps: {out} is a valid checkpoint of the model trained so far" in err
    assert f"--asf {asf} --fps 30 --label walk --resume {out} --steps 497 --out MORE.h5" in err
    assert f"wrote {out}" in stdout
    from mocapdmp.services import load_model

    assert load_model(out).training.steps_done == 3


def test_sigint_from_outside_leaves_files_whole(cmu35, tmp_path):
    """Ctrl-C from the terminal at several moments: each run ends in 0 or 130, one line, the file whole.

    The moments are spread over the command's own run time, measured on one
    uninterrupted run first (fixed delays of up to 2.5 s mostly arrived after
    the import had finished, since it takes under a second).
    """
    asf = cmu35 / "35.asf"
    big = big_amc(cmu35, tmp_path / "big.amc", 30)
    h5 = tmp_path / "d.h5"
    assert finish(cli(["import-amc", cmu35 / "30fps" / "35_02.amc", "--asf", asf, "--fps", 30, "--out", h5]))[0] == 0
    import time

    def start(name: str) -> tuple[subprocess.Popen, float]:
        proc = cli(["import-amc", big, "--asf", asf, "--fps", 120, "--out", h5, "--name", name])
        python_catches_sigint(proc)
        return proc, time.monotonic()

    proc, t0 = start("whole")
    assert finish(proc)[0] == 0
    duration = time.monotonic() - t0
    codes = []
    for k, fraction in enumerate((0.2, 0.5, 0.8, 0.9, 1.0)):  # the last ones about when it writes and ends
        kept = h5.read_bytes()
        proc, t0 = start(f"m{k}")
        time.sleep(max(0.0, fraction * duration - (time.monotonic() - t0)))
        proc.send_signal(signal.SIGINT)
        code, _, err = finish(proc)
        codes.append(code)
        assert "Traceback" not in err and err.count("\n") <= 1, err
        names = read_dataset(h5).names
        # Ctrl-C came after the file was replaced whole: during the replacement (io.atomic says it was
        # "written in full first") or after it (the command lists what it had "already written")
        if code == 130 and ("already written" in err or "was written in full first" in err):
            assert err.startswith("error: interrupted") and f"m{k}" in names
        elif code == 130:
            assert err.startswith("error: interrupted") and h5.read_bytes() == kept
        else:
            assert code == 0 and f"m{k}" in names, (code, err)
    assert sorted(p.name for p in tmp_path.iterdir()) == ["big.amc", "d.h5"]
    assert 130 in codes


def test_ctrl_c_inside_a_finaliser_is_delivered_again():
    """Python only reports a KeyboardInterrupt raised in a finaliser or weakref callback ("Exception ignored in");
    the command line delivers it again, where the command can stop in one line."""
    code = textwrap.dedent(
        """
        import sys, time
        import mocapdmp.cli

        class Finaliser:
            def __del__(self):
                raise KeyboardInterrupt

        try:
            Finaliser()
            for _ in range(1000):
                time.sleep(0.001)
        except KeyboardInterrupt:
            print("delivered")
        """
    )
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)  # a hang guard only
    assert proc.returncode == 0 and proc.stdout.strip() == "delivered", proc.stderr
    assert "Exception ignored" not in proc.stderr
