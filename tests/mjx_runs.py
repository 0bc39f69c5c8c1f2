"""Every MJX program the suite runs, in one process: the engine parity of tests/test_world_engines.py and the
fused robot world (lppa_jax/world/fused.py) of tests/test_world_fused.py.

    python tests/mjx_runs.py OUT_DIR

Run in its own process so that XLA compiles MJX at optimisation level 2 (the suite compiles at level 0,
tests/conftest.py, under which one MJX interaction runs for minutes on a CPU; at XLA's default, level 3, it
runs ≈ 7× slower than at level 2 on the 2-core CPU).  Everything runs at one width, the tiny sweep's 2 runs ×
1 interaction per step, so that MJX compiles three times: the host path's ``batched_simulate`` (shared by the
engine parity, the host side of the fused parity and the host sweep), the fused world's standalone function
(shared by the fused parity calls and the fused sweep's set-up calls) and the fused sweep's scan chunk.  The
loop with K > 1 interactions per run per step is the same driver code at another width: it is tested on the
toy world's scan path (tests/test_experiment.py), and the fused world's width R·K without MJX
(tests/test_world_fused.py).  Writes

- OUT_DIR/engines.npz: ten actions through the C engine and through MJX (the plan, each engine's raw
  output, then ``finalize``, so that their reflex flags can be compared too);
- OUT_DIR/parity.npz: three actions through the fused world and the host MJX path, and a NaN action
  through the fused world;
- OUT_DIR/fused/: a tiny sweep, ``--backend mjx-fused``, through the command line;
- OUT_DIR/fused_resumed/: that sweep resumed from its first checkpoint;
- OUT_DIR/host_runs.npz: the same sweep on the host driver with the host MJX path;
- OUT_DIR/timing.json.
"""
import contextlib
import io
import json
import os
import shutil
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from lppa_jax.driver.worlds import call_world  # noqa: E402
from lppa_jax.protocols import in_chunks  # noqa: E402
from lppa_jax.outcome import categorize  # noqa: E402
from lppa_jax.world import DEFAULT, execute, sample_actions  # noqa: E402
from lppa_jax.world.engine_mjx import batched_simulate  # noqa: E402
from lppa_jax.world.engine_mujoco import CEngine  # noqa: E402
from lppa_jax.world.execute import finalize, plan_batch  # noqa: E402
from lppa_jax.world.fused import robot_world  # noqa: E402
from test_world_apparatus import BRIEF_CONTACT_ACTION  # noqa: E402
from test_world_engines import aligned_actions  # noqa: E402

WIDTH = 2    # interactions per world call everywhere below: the tiny sweep's R·K (2 runs, K = 1)


def tiny_sweep(k):
    """The tiny sweep's arguments: 2 runs (seed 0; lppa and random), so that every world call is WIDTH rows
    wide at k = 1; 1 test + 10 bootstrap interactions, then 2 loop steps of k interactions per run, one step
    per chunk and a checkpoint after each."""
    return ["--world", "robot", "--seeds", "1", "--strategies", "lppa,random", "--interactions", str(10 + 2 * k),
            "--bootstrap", "10", "--test", "1", "--batch", str(k), "--chunk", str(k), "--hand-interval", "0",
            "--checkpoint-every", "1", "--no-figures"]


out_dir = sys.argv[1]
timing = {}


def timed(name, fn):
    t = time.perf_counter()
    value = fn()
    timing[name] = time.perf_counter() - t
    return value


def outcome_arrays(name, o):
    """The Outcome ``o``'s fields and categories as npz entries ``name_field``."""
    arrays = {f"{name}_{f}": np.asarray(getattr(o, f))
              for f in ("effect", "hand", "contact", "contact_time", "valid", "lifted")}
    arrays[f"{name}_category"] = np.asarray(categorize(jax.tree.map(jnp.asarray, o)))
    return arrays


world = robot_world(DEFAULT, WIDTH, None)


def fused_rows(a):   # the fused sweep's set-up call itself: its compiled executable is the one the sweep reuses
    return call_world(world, jax.random.key(0), 0, a)


def host_rows(a, width=WIDTH):   # the host MJX path in calls of `width` rows (it compiles MJX once per width)
    return in_chunks(lambda x: execute(x, backend="mjx", config=DEFAULT), width, a)


# A grasp (palm aligned, open hand), a push (pre-closed hand) and an action the IK cannot reach (the first
# unreachable one of a uniform sample: plans only, no physics); for the fused world also a NaN action, which
# the host path refuses (check_actions) and a program cannot refuse: it must come back flagged.
probe = sample_actions(jax.random.key(3), 256)
unreachable = probe[int(np.argmin(np.asarray(plan_batch(probe, DEFAULT).reachable)))]
assert not bool(plan_batch(unreachable[None], DEFAULT).reachable[0]), "no unreachable action in the probe"
actions = jnp.concatenate([aligned_actions([-1.5]), aligned_actions([2.0], aperture=5.0), unreachable[None]])
with_nan = jnp.concatenate([actions, actions[:1].at[0, 0].set(jnp.nan)])
fused = timed("fused world: compile + 4 interactions", lambda: fused_rows(with_nan))
host = timed("host MJX: compile + 3 interactions", lambda: host_rows(actions))
np.savez(os.path.join(out_dir, "parity.npz"), **outcome_arrays("fused", fused), **outcome_arrays("host", host))


def engine_parity():
    """Three palm-aligned reaches, six uniform actions and one whose contact falls between control instants,
    through both engines from the same plans; MJX in calls of WIDTH rows (rows are independent)."""
    a = jnp.concatenate([aligned_actions([-1.5, 2.0, 0.5]), sample_actions(jax.random.key(11), 6),
                         jnp.asarray([BRIEF_CONTACT_ACTION], jnp.float32)])
    plans = plan_batch(a, DEFAULT)
    arm, fingers = np.asarray(plans.arm), np.asarray(plans.fingers)
    raws = {"c": CEngine(DEFAULT).run(arm, fingers),
            "m": in_chunks(batched_simulate(DEFAULT, None, WIDTH), WIDTH, arm, fingers)}
    out = {}
    for name, raw in raws.items():
        o = finalize(np, {k: np.asarray(v) for k, v in raw.items()}, np.asarray(plans.reachable), DEFAULT)
        out |= outcome_arrays(name, o) | {f"{name}_reflex": np.asarray(raw["reflex"])}
    return out


np.savez(os.path.join(out_dir, "engines.npz"), **timed("engine parity: C engine and MJX, 10 interactions",
                                                       engine_parity))

from experiments import sweep  # noqa: E402
from experiments import options
from lppa_jax.driver import build
from lppa_jax import experiment  # noqa: E402


def fused_sweep_and_resume(name, k):
    """The tiny fused sweep through the command line, end to end, into OUT_DIR/name; then its resume: a copy
    of its directory as a kill right after its first checkpoint leaves it (the later checkpoints and the
    outputs gone), resumed through the command line.  The resume runs the second loop step with the same
    compiled scan chunk (the run's compilation cache) and must end where the sweep ended."""
    fused_dir, resumed_dir = os.path.join(out_dir, name), os.path.join(out_dir, name + "_resumed")
    stderr = io.StringIO()
    with contextlib.redirect_stderr(stderr):   # kept in OUT_DIR/name/stderr.txt (the note on MJX on a CPU)
        code = timed(f"sweep --backend mjx-fused --batch {k}",
                     lambda: sweep.main([*tiny_sweep(k), "--backend", "mjx-fused", "--out", fused_dir]))
    assert code == 0, f"sweep --backend mjx-fused --batch {k} exited {code}: {stderr.getvalue()[-2000:]}"
    with open(os.path.join(fused_dir, "stderr.txt"), "w") as f:
        f.write(stderr.getvalue())
    shutil.copytree(fused_dir, resumed_dir)
    ckpt = os.path.join(resumed_dir, "checkpoints")
    steps = sorted(int(n) for n in os.listdir(ckpt) if n.isdigit())
    assert len(steps) >= 2, f"the tiny fused sweep wrote checkpoints {steps}, not one per loop step"
    for step in steps[1:]:
        shutil.rmtree(os.path.join(ckpt, str(step)))
    for f in ("summary.json", "runs.npz"):
        os.remove(os.path.join(resumed_dir, f))
    code = timed(f"sweep --resume (fused, --batch {k})",
                 lambda: sweep.main(["--resume", resumed_dir, "--no-figures"]))
    assert code == 0, f"sweep --resume of the fused sweep at --batch {k} exited {code}"


def host_sweep(name, k):
    """The same sweep on the host driver with the host MJX path, in calls of R·K rows (rows are independent),
    into OUT_DIR/name.npz."""
    args, _ = options.resolve_args([*tiny_sweep(k), "--backend", "mjx"])
    cfg = build.experiment_config(args, options.validate(args))
    width = cfg.n_runs * cfg.batch
    result = timed(f"host driver, host MJX, --batch {k}", lambda: experiment.run_experiment(
        cfg, lambda a: host_rows(a, width), report=lambda line: None))
    np.savez(os.path.join(out_dir, f"{name}.npz"), **experiment.run_arrays(result))


fused_sweep_and_resume("fused", 1)       # K = 1, the thesis's loop
host_sweep("host_runs", 1)
with open(os.path.join(out_dir, "timing.json"), "w") as f:
    json.dump(timing, f, indent=1)
print(json.dumps(timing, indent=1))
