"""How the sweep command stops on SIGINT / SIGTERM: at once, in one line, exit status 128 + signum.

    from experiments import stopping
    stopping.install()      # the command's first lines, before anything imports jax
    stopping.context.update(out=..., checkpoint_every=..., display=..., created=[...])   # as they become known

Python runs a signal handler in the main thread only, between two bytecodes, so a handler waits for the
call the main thread is in (an import, an XLA compile, a jitted chunk, a hand-model retraining: up to a
minute), and an exception it raises inside a callback (jax's GC hook) is swallowed.  So the handler here
raises nothing.  The C-level handler writes the signal's number into a pipe (``signal.set_wakeup_fd``) the
moment the signal arrives; a watcher thread blocked on that pipe wakes wherever the main thread is, prints
"stopping … " at once, waits for a write in progress (a checkpoint, the record's files: the timing phases
of ``WRITES`` open, ``lppa_jax.timing.open_phases``) for at most ``BUDGET_S`` seconds after the signal, completes the line (where the newest
checkpoint is and how to continue) and ends the process with ``os._exit``.  A checkpoint step is written
into a temporary directory and renamed when complete, so ending during a write loses only the step being
written.  A stop before the first checkpoint removes what this process created (nothing could be resumed
from it), so that the same command can simply be run again.

The watcher needs the GIL to run, which every long call here releases (XLA compiles and executions, file
writes, numpy's large loops).
"""
from __future__ import annotations

import os
import shutil
import signal
import sys
import threading
import time

BUDGET_S = 1.5          # the longest a stop waits for a write in progress, from the signal's arrival
SIGNALS = (signal.SIGINT, signal.SIGTERM)
WRITES = ("boundary/checkpoint", "output/record")     # the phases that write files a stop should not cut short

context: dict = {}      # what the stop line and the clean-up need: out, checkpoint_every, display, created
_started: list[int] = []
_installed: list[bool] = []
_lock = threading.Lock()


def install() -> bool:
    """Handle SIGINT and SIGTERM as above from now on (main thread only; False where it cannot)."""
    if threading.current_thread() is not threading.main_thread():
        return False
    if _installed:
        return True
    _installed.append(True)
    read, write = os.pipe()
    os.set_blocking(write, False)
    for signum in SIGNALS:
        signal.signal(signum, _handler)
    signal.set_wakeup_fd(write, warn_on_full_buffer=False)
    threading.Thread(target=_watch, args=(read,), name="stop watcher", daemon=True).start()
    return True


def _handler(signum, frame) -> None:
    """The Python-level handler: nothing to raise; begins the stop where the watcher has not (it always
    has, unless something replaced the wakeup pipe)."""
    begin(signum)


def _watch(read: int) -> None:
    while True:
        try:
            data = os.read(read, 64)
        except InterruptedError:
            continue
        except OSError:
            return
        for signum in data:
            if signum in SIGNALS:
                begin(signum)


def begin(signum: int) -> None:
    """The stop, once per process (a second signal while stopping changes nothing): the line's first part
    now, the rest and the exit from a thread of its own."""
    arrived = time.monotonic()
    with _lock:
        if _started:
            return
        _started.append(int(signum))
    display = context.get("display")
    prefix = display.stop() if display is not None else ""
    _write(f"{prefix}stopping on {signal.Signals(signum).name} … ")
    threading.Thread(target=finish, args=(int(signum), arrived), name="stop", daemon=True).start()


def finish(signum: int, arrived: float) -> None:
    """Wait for a write in progress (within ``BUDGET_S`` of the signal), complete the line, clean up, exit."""
    timing = sys.modules.get("lppa_jax.timing")
    while timing is not None and set(timing.open_phases()) & set(WRITES) and time.monotonic() - arrived < BUDGET_S:
        time.sleep(0.01)
    out = context.get("out")
    newest = newest_checkpoint(out)
    if newest is None:
        _remove_created()
    _write(rest_of_line(out, newest, context.get("checkpoint_every")) + "\n")
    for stream in (sys.stdout, sys.stderr):
        try:
            stream.flush()
        except Exception:  # noqa: BLE001 - ending regardless
            pass
    os._exit(128 + signum)


def newest_checkpoint(out: str | None) -> int | None:
    """The newest finished checkpoint step in OUT/checkpoints (a step being written has another name)."""
    ckpt = None if out is None else os.path.join(out, "checkpoints")
    steps = sorted(int(n) for n in os.listdir(ckpt) if n.isdigit()) if ckpt and os.path.isdir(ckpt) else []
    return steps[-1] if steps else None


def rest_of_line(out: str | None, newest: int | None, checkpoint_every: int | None) -> str:
    """What follows "stopping on SIG… … ": where the newest checkpoint is and how to continue."""
    if newest is not None:
        ckpt = os.path.join(out, "checkpoints", str(newest))
        return (f"stopped; the newest checkpoint is {ckpt} (t = {newest}): continue with "
                f"python -m experiments.sweep --resume {out}")
    every = f" (one is written every {checkpoint_every} loop steps)" if checkpoint_every else ""
    return f"stopped before the first checkpoint{every}; nothing to resume: run the command again"


def _remove_created() -> None:
    """What this process created, in reverse order (files, then the directories it made, if left empty
    or holding only unfinished checkpoint steps)."""
    for path in reversed(context.get("created", [])):
        try:
            if os.path.isdir(path):
                if os.path.basename(path) == "checkpoints":
                    shutil.rmtree(path, ignore_errors=True)
                else:
                    os.rmdir(path)
            elif os.path.exists(path):
                os.remove(path)
        except OSError:
            pass


def _write(text: str) -> None:
    try:
        sys.stderr.write(text)
        sys.stderr.flush()
    except Exception:  # noqa: BLE001 - a closed stderr must not keep the process alive
        pass
