"""The online mode from the command line: ``mocapdmp stream`` through real pipes, and ``reconstruct --online``.

A DMP per joint (rhythmic) trained on the walk 35_02 at 30 fps; the stream
is the walk 35_07, which it never saw, with the right leg declared missing.
"""

from __future__ import annotations

import json
import os
import queue
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

from mocapdmp.cli import app
from mocapdmp.core.channels import resolve_channels
from mocapdmp.io import read_amc
from mocapdmp.models import TrainConfig
from mocapdmp.services import train
from mocapdmp.services.models import save_model

from ..helpers import ROOT, as_from_a_terminal
from .helpers import run, runner

TIMEOUT = 30.0  # seconds a filled line may take to come back: a stream that waits for more input never answers


@pytest.fixture(scope="module")
def setup(cmu35, cmu35_skeleton, tmp_path_factory):  # type: ignore[no-untyped-def]
    folder = tmp_path_factory.mktemp("stream")
    walk = read_amc(cmu35 / "30fps" / "35_02.amc", cmu35_skeleton, fps=30, label="walk")
    model = train([walk], TrainConfig(model="dmp", n_bases=10, dmp_type="rhythmic"))
    path = save_model(model, folder / "walk.h5")
    unseen = read_amc(cmu35 / "30fps" / "35_07.amc", cmu35_skeleton, fps=30, label="walk")
    frames = unseen.select(model.source_channels).values
    leg = [model.source_channels.index(c) for c in resolve_channels(["right-leg"], cmu35_skeleton) if c in model.source_channels]
    return {"model": path, "channels": model.source_channels, "frames": frames, "leg": leg, "folder": folder,
            "amc": cmu35 / "30fps" / "35_07.amc", "asf": cmu35 / "35.asf"}  # fmt: skip


class Stream:
    """``mocapdmp stream ARGS`` as a child process with pipes, and its output read line by line with a timeout."""

    def __init__(self, *args: object) -> None:
        code = ("import atexit, sys\nsys.argv = ['mocapdmp', 'stream', *sys.argv[1:]]\n"
                "atexit.register(lambda: sys.stderr.write(f'torch imported: {\"torch\" in sys.modules}\\n'))\n"
                "from mocapdmp.cli import main\nmain()\n")  # fmt: skip
        self.proc = subprocess.Popen(
            [sys.executable, "-c", code, *map(str, args)], cwd=ROOT, stdin=subprocess.PIPE, stdout=subprocess.PIPE,
            stderr=subprocess.PIPE, text=True, bufsize=1, env={**os.environ, "COLUMNS": "200"},
            preexec_fn=as_from_a_terminal,
        )  # fmt: skip
        self.lines: queue.Queue[str] = queue.Queue()
        threading.Thread(target=self._read, daemon=True).start()

    def _read(self) -> None:
        assert self.proc.stdout is not None
        for line in self.proc.stdout:
            self.lines.put(line)

    def send(self, line: str) -> None:
        assert self.proc.stdin is not None
        self.proc.stdin.write(line + "\n")
        self.proc.stdin.flush()

    def answer(self) -> str:
        """The next line written to stdout (fails if none comes: the stream held it back)."""
        try:
            return self.lines.get(timeout=TIMEOUT).rstrip("\n")
        except queue.Empty:
            self.proc.kill()
            raise AssertionError(f"no output line within {TIMEOUT:g} s of the input line") from None

    def finish(self) -> tuple[int, str]:
        """Close stdin; the exit code and stderr."""
        assert self.proc.stdin is not None
        self.proc.stdin.close()
        self.proc.wait(timeout=TIMEOUT)
        assert self.proc.stderr is not None
        return self.proc.returncode, self.proc.stderr.read()


def text(row: np.ndarray) -> str:
    return " ".join("nan" if not np.isfinite(v) else f"{v:.4f}" for v in row)


def sent(row: np.ndarray) -> np.ndarray:
    """The values a line carries (four decimals, as :func:`text` writes them)."""
    return np.array([float(f"{v:.4f}") for v in row])


def test_each_frame_comes_back_filled_before_the_next_is_sent(setup):  # type: ignore[no-untyped-def]
    frames, leg, channels = setup["frames"], setup["leg"], setup["channels"]
    s = Stream(setup["model"], "--missing", "right-leg")
    kept = [i for i in range(len(channels)) if i not in leg]
    for k in range(12):
        row = frames[k]
        if k % 3 == 0:  # a JSON list, with a gap
            values: list[float | None] = list(sent(row))
            values[kept[0]] = None
            s.send(json.dumps(values))
            out = np.array(json.loads(s.answer()), dtype=float)
            assert np.isfinite(out[kept[0]])
            check = [i for i in kept if i != kept[0]]
        elif k % 3 == 1:  # a JSON object naming all but one channel
            s.send(json.dumps(dict(zip(channels[1:], sent(row)[1:]))))
            obj = json.loads(s.answer())
            assert list(obj) == list(channels)
            out = np.array([obj[c] for c in channels])
            check = [i for i in kept if i != 0]
        else:
            s.send(text(row))
            out = np.array(s.answer().split(), dtype=float)
            check = kept
        assert out.shape == (len(channels),) and np.isfinite(out).all()
        np.testing.assert_allclose(out[check], sent(row)[check], atol=1e-9)  # observed: as they came
        assert np.abs(out[leg] - row[leg]).max() > 1e-3  # the declared-missing leg: filled, not echoed
    s.send("")  # blank lines and comments are no frames
    s.send("# a comment")
    s.send("1 2 three")
    out = s.answer().split()  # a malformed line: its frame counts as missing, and still has its line
    assert len(out) == len(channels)
    code, err = s.finish()
    assert code == 0, err
    assert err.strip().splitlines() == [
        f"warning: line 15: expected {len(channels)} numbers (the model's channels; nan where missing), got 3 "
        "(skipped: the frame counts as missing)",
        "torch imported: False",  # a trained model runs in numpy
    ]
    assert s.lines.empty()


def test_a_malformed_line_stops_the_stream_when_asked(setup):  # type: ignore[no-untyped-def]
    lines = [text(setup["frames"][0]), text(setup["frames"][1]), '{"rtibia.rx": "bent"}', text(setup["frames"][2])]
    r = runner.invoke(app, ["stream", str(setup["model"]), "--bad-line", "stop"], input="\n".join(lines) + "\n",
                      catch_exceptions=False)  # fmt: skip
    assert r.exit_code == 1
    assert len(r.stdout.splitlines()) == 2  # the frames before it were written
    assert r.stderr.strip().splitlines() == ["error: line 3: value 'rtibia.rx' is str, not a number or null"]


def test_ctrl_c_ends_the_stream_with_one_line(setup):  # type: ignore[no-untyped-def]
    s = Stream(setup["model"])
    s.send(text(setup["frames"][0]))
    s.answer()  # the stream is running, waiting for the next line
    s.proc.send_signal(signal.SIGINT)
    s.proc.wait(timeout=TIMEOUT)
    assert s.proc.stderr is not None
    err = s.proc.stderr.read()
    assert s.proc.returncode == 130
    assert err.strip().splitlines() == ["error: interrupted; no file was changed", "torch imported: False"]


def test_the_channels_of_a_frame_and_usage_errors(setup):  # type: ignore[no-untyped-def]
    r = run("stream", setup["model"], "--show-channels")
    assert r.exit_code == 0 and r.stdout.split() == list(setup["channels"])
    r = run("stream", setup["model"], "--bad-line", "ignore")
    assert r.exit_code == 2 and "'ignore' is not one of skip, stop" in r.stderr


def test_reconstruct_online_never_lets_a_later_frame_change_an_earlier_one(setup, cmu35_skeleton):  # type: ignore[no-untyped-def]
    folder, asf = setup["folder"], setup["asf"]
    common = ["--asf", asf, "--fps", 30, "--label", "walk", "--missing", "right-leg", "--span", "30:", "--online"]
    r = run("reconstruct", setup["model"], setup["amc"], *common, "--out", folder / "a.amc")
    assert r.exit_code == 0, r.stderr
    assert "online: each frame filled from the frames up to it" in r.stderr
    motion = read_amc(setup["amc"], cmu35_skeleton, fps=30)
    values = motion.values.copy()
    values[51:] += 15.0  # every frame after 50 changed
    from mocapdmp.io import write_amc

    write_amc(motion.replace(values=values), folder / "changed.amc")
    r = run("reconstruct", setup["model"], folder / "changed.amc", *common, "--out", folder / "b.amc")
    assert r.exit_code == 0, r.stderr
    a = read_amc(folder / "a.amc", cmu35_skeleton, fps=30).values
    b = read_amc(folder / "b.amc", cmu35_skeleton, fps=30).values
    np.testing.assert_array_equal(a[:51], b[:51])
    assert not np.allclose(a[51:], b[51:])


def test_reconstruct_online_refuses_the_contacts_post_process(setup):  # type: ignore[no-untyped-def]
    r = run("reconstruct", setup["model"], setup["amc"], "--asf", setup["asf"], "--fps", 30, "--missing", "rtibia",
            "--online", "--contacts", "on", "--out", setup["folder"] / "c.amc")  # fmt: skip
    assert r.exit_code == 2 and "cannot run --online" in r.stderr
    assert not (setup["folder"] / "c.amc").exists()
