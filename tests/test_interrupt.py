"""Ctrl-C and SIGTERM stop a sweep with one line, exit status 130 / 143, no traceback, and a resumable state."""
import os
import signal
import subprocess
import sys
import time

import pytest

from tests.conftest import SMALL, steps


def _start(out):
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    return subprocess.Popen([sys.executable, "-m", "experiments.sweep", *SMALL, "--no-figures", "--out", out],
                            stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True, env=env)


def _wait_for(cond, proc, timeout=600):
    start = time.time()
    while not cond():
        assert proc.poll() is None, proc.communicate()
        assert time.time() - start < timeout
        time.sleep(0.05)


@pytest.mark.parametrize("sig,code,when", [(signal.SIGINT, 130, "after a checkpoint"),
                                           (signal.SIGTERM, 143, "before any checkpoint")])
def test_a_stopped_sweep_says_one_line_and_resumes(sig, code, when, tmp_path):
    out = str(tmp_path / "run")
    proc = _start(out)
    if when == "after a checkpoint":
        _wait_for(lambda: steps(out), proc)
    else:
        _wait_for(lambda: os.path.isfile(os.path.join(out, "config.json")), proc)
    proc.send_signal(sig)
    _, err = proc.communicate(timeout=300)
    assert proc.returncode == code, err
    assert "Traceback" not in err and "Segmentation" not in err, err
    last = err.strip().splitlines()[-1]
    name = signal.Signals(sig).name
    assert last.startswith(f"stopped by {name}"), last
    assert not os.path.exists(os.path.join(out, "summary.json"))
    if steps(out):
        assert f"--resume {out}" in last and f"t = {steps(out)[-1]}" in last
        # the newest checkpoint is whole: it restores and verifies (that a resume from such a checkpoint ends
        # where the uninterrupted sweep ends is tests/test_sweep_cli.py's kill-and-resume test)
        from lppa_jax.checkpoint import CheckpointStore
        store = CheckpointStore(os.path.join(out, "checkpoints"))
        step, _, meta = store.restore_latest(report=lambda line: pytest.fail(line))
        assert step == steps(out)[-1] and meta["step"] == step
        store.close()
    else:
        assert "before the first checkpoint" in last and "run the command again" in last


def test_a_stop_wrapped_by_an_import_is_still_the_stop(monkeypatch, capsys):
    """A signal that lands inside a C extension's import (tensorstore's, under orbax) surfaces as that import's
    own error ("ImportError: initialization failed"), not as the handler's exception: once a signal came, the
    sweep still ends with the one line and 128 + signum, and an error without a signal still propagates."""
    from experiments import sweep

    def stopped_inside_an_import(argv, where):
        sweep._STOPPED.append(signal.SIGTERM)
        raise ImportError("initialization failed")

    monkeypatch.setattr(sweep, "_main", stopped_inside_an_import)
    assert sweep.main([]) == 143
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [sweep.interrupted_line(None, signal.SIGTERM, None)]

    def broken(argv, where):
        raise ImportError("a real one")

    monkeypatch.setattr(sweep, "_main", broken)
    with pytest.raises(ImportError, match="a real one"):
        sweep.main([])


def test_a_stop_inside_a_callback_is_quiet_and_still_stops(monkeypatch, capsys):
    """A signal handled while Python runs a callback (jax's GC hook) raises there, where Python can only report
    it ("Exception ignored in …" and a traceback on stderr): during a sweep that report is silenced for the
    stop alone, the stop is still acted on, and any other exception raised in a callback is reported as usual."""
    import gc

    from experiments import sweep

    def stopped_inside_a_gc_callback(argv, where):
        def hook(phase, info):
            sweep._interrupt(signal.SIGTERM, None)
        gc.callbacks.append(hook)
        try:
            gc.collect()
        finally:
            gc.callbacks.remove(hook)
        sweep._check_stopped()          # the next chunk boundary
        return 0

    monkeypatch.setattr(sweep, "_main", stopped_inside_a_gc_callback)
    assert sweep.main([]) == 143
    err = capsys.readouterr().err
    assert err.strip().splitlines() == [sweep.interrupted_line(None, signal.SIGTERM, None)]
    assert sys.unraisablehook is not sweep._quiet_stop          # put back after the sweep

    def broken_inside_a_gc_callback(argv, where):
        def hook(phase, info):
            raise RuntimeError("a real one")
        gc.callbacks.append(hook)
        try:
            gc.collect()
        finally:
            gc.callbacks.remove(hook)
        return 0

    monkeypatch.setattr(sweep, "_main", broken_inside_a_gc_callback)
    assert sweep.main([]) == 0
    assert "a real one" in capsys.readouterr().err
