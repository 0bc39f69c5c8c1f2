"""Processes for tests/test_interrupt.py, each ``python tests/stop_helpers.py NAME ARGS…``:

* ``held-write SECONDS SWEEP-ARGS…``: the sweep command, with every checkpoint save after the first held for
  SECONDS inside its write (``OUT/checkpoints/HOLDING`` appears as the hold begins), so that a test can stop
  it while a checkpoint is being written;
* ``gc-callback``: stop handling installed, then the main thread forever inside a GC callback (where a
  raised exception would be swallowed), printing "ready" first;
* ``blocked``: stop handling installed, then the main thread blocked in one C call that never returns.
"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

from experiments import stopping  # noqa: E402

stopping.install()


def held_write(seconds: float, argv: list[str]) -> None:
    import runpy
    import time

    from lppa_jax.checkpoint import CheckpointStore

    real = CheckpointStore.save

    def save(self, step, arrays, meta):
        if self.steps():                                   # a checkpoint exists already: hold this one
            open(os.path.join(self.directory, "HOLDING"), "w").close()
            time.sleep(seconds)
        real(self, step, arrays, meta)

    CheckpointStore.save = save
    sys.argv = ["experiments.sweep", *argv]
    runpy.run_module("experiments.sweep", run_name="__main__", alter_sys=True)


def gc_callback() -> None:
    import gc
    import time

    def slow(phase, info):
        time.sleep(0.05)

    gc.callbacks.append(slow)
    print("ready", flush=True)
    while True:
        gc.collect()


def blocked() -> None:
    read, _ = os.pipe()
    print("ready", flush=True)
    os.read(read, 1)


if __name__ == "__main__":
    name = sys.argv[1]
    if name == "held-write":
        held_write(float(sys.argv[2]), sys.argv[3:])
    elif name == "gc-callback":
        gc_callback()
    else:
        blocked()
