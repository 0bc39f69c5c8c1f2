"""Ctrl-C and SIGTERM stop a sweep at once wherever it is: "stopping …" as the signal arrives, the process
gone within 2 s, one line, exit status 130 / 143, no traceback, the newest complete checkpoint kept, and a
resume ends exactly as an uninterrupted run (experiments/stopping.py).  Each stop is a real process stopped by
a real signal; the time from the signal to the process's end is measured."""
import json
import os
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from tests.conftest import SMALL, steps

LIMIT_S = 2.0           # the bound on a stop: a behaviour, measured per stop


class Sweep:
    """A sweep command in a subprocess whose stderr lines are collected as they come."""

    def __init__(self, out, *extra, helper=None):
        env = dict(os.environ, PYTHONPATH=os.getcwd())
        argv = [*SMALL, "--no-figures", "--out", out, *extra]
        cmd = [sys.executable, "-m", "experiments.sweep", *argv] if helper is None else \
            [sys.executable, os.path.join("tests", "stop_helpers.py"), *helper, *argv]
        self.out, self.lines = out, []
        self.proc = subprocess.Popen(cmd, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True, env=env)
        self.reader = threading.Thread(target=self._read, daemon=True)
        self.reader.start()

    def _read(self):
        for line in self.proc.stderr:
            self.lines.append(line.rstrip("\n"))

    def wait_for(self, cond, timeout=600):
        start = time.time()
        while not cond():
            assert self.proc.poll() is None, "\n".join(self.lines)
            assert time.time() - start < timeout, "\n".join(self.lines)
            time.sleep(0.01)

    def seen(self, text):
        return any(text in line for line in self.lines)

    def stop(self, sig=signal.SIGINT):
        """Send ``sig``; (seconds until the process ended, its stderr lines)."""
        sent = time.monotonic()
        self.proc.send_signal(sig)
        self.proc.wait(timeout=120)
        took = time.monotonic() - sent
        self.reader.join(timeout=10)
        return took, self.lines


def _assert_one_stop_line(sweep, took, lines, sig, code):
    name = signal.Signals(sig).name
    err = "\n".join(lines)
    assert sweep.proc.returncode == code, err
    assert took <= LIMIT_S, f"the stop took {took:.2f} s\n{err}"
    assert "Traceback" not in err and "Exception ignored" not in err and "Segmentation" not in err, err
    stop = [line for line in lines if "stopping on" in line]
    assert len(stop) == 1 and lines[-1] == stop[0], err
    assert lines[-1].startswith(f"stopping on {name} … stopped"), lines[-1]
    return lines[-1]


def _load(out):
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    summary.pop("timing")
    with np.load(os.path.join(out, "runs.npz")) as z:
        return summary, {k: z[k] for k in z.files}


def _assert_identical(a, b):
    (sa, ra), (sb, rb) = _load(a), _load(b)
    assert sa == sb and set(ra) == set(rb)
    for k in ra:
        assert ra[k].dtype == rb[k].dtype and ra[k].shape == rb[k].shape, k
        assert np.array_equal(ra[k], rb[k], equal_nan=ra[k].dtype.kind == "f"), k


def _finish(out, *argv):
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    done = subprocess.run([sys.executable, "-m", "experiments.sweep", *argv], capture_output=True, text=True,
                          env=env, timeout=900)
    assert done.returncode == 0, done.stderr
    return done


@pytest.fixture(scope="module")
def uninterrupted(tmp_path_factory):
    """The sweep stopped mid-bootstrap, then its own command run again into the same --out (what the stop's
    line says to do): the uninterrupted run every resume below is compared with."""
    out = str(tmp_path_factory.mktemp("stops") / "whole")
    sweep = Sweep(out)
    sweep.wait_for(lambda: sweep.seen("the test set of"))           # the bootstraps are running
    took, lines = sweep.stop(signal.SIGINT)
    last = _assert_one_stop_line(sweep, took, lines, signal.SIGINT, 130)
    assert "before the first checkpoint" in last and "run the command again" in last
    assert not os.path.exists(out)                                  # nothing left: the command runs again
    _finish(out, *SMALL, "--no-figures", "--out", out)
    return out


@pytest.mark.parametrize("after_s", [0.5, 1.0, 5.0])
def test_a_stop_at_a_fixed_time_from_the_start(after_s, tmp_path):
    """Imports (0.5 s, 1 s: jax is not yet imported) and set-up (5 s): one line, 130, and nothing left behind."""
    out = str(tmp_path / "run")
    sweep = Sweep(out)
    time.sleep(after_s)
    took, lines = sweep.stop(signal.SIGINT)
    last = _assert_one_stop_line(sweep, took, lines, signal.SIGINT, 130)
    assert "before the first checkpoint" in last and "run the command again" in last
    assert not os.path.exists(out) or os.listdir(out) == [], os.listdir(out)


@pytest.mark.parametrize("where, sig", [("training the hand models", signal.SIGTERM),
                                        ("compiling the loop", signal.SIGINT)])
def test_a_stop_inside_one_long_call(where, sig, tmp_path):
    """Inside one long XLA call (the first hand-model training; the loop's compile), where Python's own
    handler would wait for the call to return: the process still ends within the bound, and its newest
    checkpoint (where there is one) restores and verifies."""
    out = str(tmp_path / "run")
    sweep = Sweep(out)
    sweep.wait_for(lambda: sweep.seen(where))
    took, lines = sweep.stop(sig)
    last = _assert_one_stop_line(sweep, took, lines, sig, 128 + sig)
    assert not os.path.exists(os.path.join(out, "summary.json"))
    if steps(out):
        assert f"--resume {out}" in last and f"t = {steps(out)[-1]}" in last
        from lppa_jax.checkpoint import CheckpointStore
        store = CheckpointStore(os.path.join(out, "checkpoints"))
        step, _, meta = store.restore_latest(report=lambda line: pytest.fail(line))
        assert step == steps(out)[-1] and meta["step"] == step
        store.close()
    else:
        assert "before the first checkpoint" in last


def test_a_stop_mid_chunk_resumes_to_the_uninterrupted_result(uninterrupted, tmp_path):
    out = str(tmp_path / "run")
    sweep = Sweep(out)
    sweep.wait_for(lambda: sweep.seen("t = 140/200"))               # the chunk to t = 160 is running
    took, lines = sweep.stop(signal.SIGINT)
    last = _assert_one_stop_line(sweep, took, lines, signal.SIGINT, 130)
    assert f"t = {steps(out)[-1]}" in last and f"continue with python -m experiments.sweep --resume {out}" in last
    _finish(out, "--resume", out, "--no-figures")
    _assert_identical(uninterrupted, out)


@pytest.mark.parametrize("hold_s, kept", [(30.0, "the previous"), (0.3, "the one being written")])
def test_a_stop_during_a_checkpoint_write(hold_s, kept, uninterrupted, tmp_path):
    """A write that would outlast the stop's budget is cut short (the previous checkpoint stays the newest,
    whole); one that finishes within it is waited for (it becomes the newest).  Either resumes to the
    uninterrupted result."""
    out = str(tmp_path / "run")
    sweep = Sweep(out, helper=["held-write", str(hold_s)])
    holding = os.path.join(out, "checkpoints", "HOLDING")
    sweep.wait_for(lambda: os.path.exists(holding))
    before = steps(out)
    took, lines = sweep.stop(signal.SIGINT)
    last = _assert_one_stop_line(sweep, took, lines, signal.SIGINT, 130)
    after = steps(out)
    if kept == "the previous":
        assert after == before
    else:
        assert after[-1] > before[-1] and len(after) == len(before) + 1
    assert f"t = {after[-1]}" in last
    os.remove(holding)
    _finish(out, "--resume", out, "--no-figures")
    _assert_identical(uninterrupted, out)


@pytest.mark.parametrize("helper", ["gc-callback", "blocked"])
def test_a_signal_cannot_be_swallowed(helper):
    """A signal handled inside a GC callback (where a raised exception is swallowed, "Exception ignored in …")
    and one that arrives while the main thread is blocked in a C call both end the process, one line, 130."""
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    proc = subprocess.Popen([sys.executable, os.path.join("tests", "stop_helpers.py"), helper],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)
    assert proc.stdout.readline().strip() == "ready"
    time.sleep(0.2)
    sent = time.monotonic()
    proc.send_signal(signal.SIGINT)
    _, err = proc.communicate(timeout=60)
    took = time.monotonic() - sent
    assert proc.returncode == 130 and took <= LIMIT_S, (took, err)
    assert err.strip().splitlines() == ["stopping on SIGINT … stopped before the first checkpoint; nothing to "
                                        "resume: run the command again"], err


def test_a_second_signal_while_stopping_changes_nothing(tmp_path):
    out = str(tmp_path / "run")
    sweep = Sweep(out)
    sweep.wait_for(lambda: sweep.seen("the test set of"))
    sweep.proc.send_signal(signal.SIGTERM)
    time.sleep(0.05)                        # delivered first (two pending signals arrive lowest number first)
    if sweep.proc.poll() is None:
        try:
            sweep.proc.send_signal(signal.SIGINT)
        except ProcessLookupError:
            pass
    took, lines = sweep.stop(signal.SIGTERM)
    _assert_one_stop_line(sweep, took, lines, signal.SIGTERM, 143)
