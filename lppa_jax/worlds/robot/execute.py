"""``execute(actions, backend=...)``: one interface over the two physics engines."""
from __future__ import annotations

import dataclasses
import functools
import importlib.util
import json
import os
from pathlib import Path

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.outcome import Outcome
from lppa_jax.protocols import pad_rows, typed_outcome
from lppa_jax.timing import phase
from lppa_jax.worlds.robot import control, trajectory
from lppa_jax.worlds.robot.action import ACTION_DIM, in_action_space
from lppa_jax.worlds.robot.config import DEFAULT, WorldConfig
from lppa_jax.worlds.robot.scene import build_scene

BACKENDS = ("auto", "mjx", "mujoco")
# Where `python -m experiments.bench world --calibrate` stores the measured MJX/C-engine crossover.
CALIBRATION_FILE = Path(os.environ.get("LPPA_CACHE", Path.home() / ".cache" / "lppa_jax")) / "engine_crossover.json"
# Used when no calibration exists for this machine: the batch width from which MJX beats the host's C
# engine.  Warp: 1024, where it ran at 1.75 × the host's 16-thread C engine on an H100 host (0.08 × at 30;
# docs/results/gpu/2026-12-22-warp-h100; the crossover between is not located).  JAX backend: never up to 4096 on an
# H100 with 16 host cores (0.65 M against 0.94 M env-steps/s at 4096 with this scene's solver settings;
# docs/results/gpu/).
DEFAULT_CROSSOVER = {"warp": 1024, "jax": 1 << 30}


# The WorldConfig fields a joint plan depends on; worlds that differ only elsewhere (contacts, gains,
# gripper, sampling) share one compiled planner.
PLAN_FIELDS = ("object_xy", "object_height", "final_rise", "segment_waypoints", "ik_iterations", "ik_tolerance")


def planner_config(config: WorldConfig) -> WorldConfig:
    """The config a joint plan is computed with: ``config``'s planning fields (``PLAN_FIELDS``) on ``DEFAULT``,
    so that worlds that differ elsewhere share one compiled planner."""
    return dataclasses.replace(DEFAULT, **{f: getattr(config, f) for f in PLAN_FIELDS})


def _plan_jit(config: WorldConfig):
    return _plan_jit_for(planner_config(config))


@functools.lru_cache(maxsize=8)
def _plan_jit_for(config: WorldConfig):
    return jax.jit(jax.vmap(lambda a: trajectory.plan_reach(a, config)))


# The width every jitted plan call has, whatever the batch (wider batches go in chunks, the last one padded).
# XLA's arithmetic for a row depends on the width of the call it is in (on a 2-core CPU, widths 16–128 agree
# to the bit and 60, 192 and 256 move arm targets by ≈ 3e-6 rad, which contact dynamics amplify to
# centimetres), so one fixed width makes a reach's plan a function of its action alone: a run's outcomes do
# not depend on how many other runs share its world calls (a three-strategy sweep's LPPA runs equal an
# LPPA-only sweep's, on the robot world).  One width is also one compile.
PLAN_CHUNK = 32


def plan_batch(actions, config: WorldConfig = DEFAULT, device: jax.Device | None = None) -> trajectory.Plan:
    """``vmap(plan_reach)`` over ``actions`` (n, 5) in chunks jitted at ``PLAN_CHUNK`` rows; rows are
    independent, so the padding of the last chunk (copies of its first action) changes nothing and is cut.
    ``device``: where the plans are computed (default: JAX's default device, where a sweep always plans:
    on a GPU host a plan took 2.5 ms there against 14 ms on the 16 host cores at width 32, and 2.6 against
    88 ms at width 256; the device is fixed rather than timed, so that a run's plans do not depend on a
    timing race)."""
    a = np.asarray(actions, np.float32)
    n, w, plan = a.shape[0], PLAN_CHUNK, _plan_jit(config)
    pieces = []
    for start in range(0, max(n, 1), w):
        part = a[start:start + w] if n else np.zeros((1, a.shape[1]), np.float32)
        k = part.shape[0] if n else 0
        padded = pad_rows(part, w)
        if device is not None:
            padded = jax.device_put(padded, device)
        pieces.append(jax.tree.map(lambda x: x[:k], plan(padded)))
    return pieces[0] if len(pieces) == 1 else jax.tree.map(lambda *xs: jnp.concatenate(xs), *pieces)


@functools.lru_cache(maxsize=8)
def _c_engine(config: WorldConfig):
    from lppa_jax.worlds.robot.engine_mujoco import CEngine

    return CEngine(config)


def machine_key() -> str:
    dev = jax.devices()[0]
    return f"{dev.platform}:{getattr(dev, 'device_kind', '?')}:cpus={os.cpu_count()}"


def mjx_backend() -> str:
    """MJX's backend on this machine, as every MJX path picks it: ``"warp"`` where warp-lang is installed and
    JAX runs on a GPU, else ``"jax"`` (config.json records it: Warp's physics is not the JAX backend's)."""
    return "warp" if importlib.util.find_spec("warp") is not None and jax.default_backend() == "gpu" else "jax"


def mjx_crossover() -> int:
    """Smallest batch width at which MJX is faster than the C engine on this machine."""
    impl = mjx_backend()
    try:
        table = json.loads(CALIBRATION_FILE.read_text())
        return int(table[machine_key()][impl])
    except (OSError, ValueError, KeyError, TypeError):
        return DEFAULT_CROSSOVER[impl]


def auto_mjx_from() -> int | None:
    """The batch width from which ``auto`` runs MJX on this machine, None for never: never on a CPU-only
    machine (MJX there is ≈ 25× slower), else the calibrated crossover (``mjx_crossover``)."""
    if jax.default_backend() == "cpu":
        return None
    crossover = mjx_crossover()
    return None if crossover >= DEFAULT_CROSSOVER["jax"] else crossover


def choose_backend(batch: int, backend: str = "auto", mjx_from: int | None | str = "machine") -> str:
    """Resolve ``auto`` for a batch of ``batch`` actions: MJX from width ``mjx_from`` on (None: never), the C
    engine below.  ``mjx_from="machine"`` reads it from this machine (``auto_mjx_from``); a sweep resolves it
    once, records it in its config.json and passes it, so that a resumed or repeated sweep runs the same
    engines whatever a later calibration says."""
    if backend not in BACKENDS:
        raise ValueError(f"backend={backend!r} unknown; choose one of {', '.join(BACKENDS)}")
    if backend != "auto":
        return backend
    if mjx_from == "machine":
        mjx_from = auto_mjx_from()
    return "mjx" if mjx_from is not None and batch >= mjx_from else "mujoco"


def check_actions(actions, config: WorldConfig = DEFAULT) -> np.ndarray:
    a = np.asarray(actions, dtype=np.float32)
    if a.ndim != 2 or a.shape[1] != ACTION_DIM:
        raise ValueError(f"actions must have shape (n, {ACTION_DIM}) = (x, y, z, θ, ϑ); got {a.shape}")
    if not np.all(np.isfinite(a)):
        raise ValueError("actions contain NaN or inf")
    inside = in_action_space(a, config, xp=np)
    if not bool(np.all(inside)):
        bad = int(np.argmin(inside))
        raise ValueError(f"action {bad} = {a[bad].tolist()} lies outside the §7.2 action space "
                         f"(approach radius {config.approach_radius} m, height band, θ ∈ [−π, π], ϑ ∈ [0, 5])")
    return a


def finalize(xp, raw: dict, reachable, config: WorldConfig) -> Outcome:
    """Engine output → Outcome (same arithmetic for both engines)."""
    scene = build_scene(config)
    obj0 = xp.asarray(scene.qpos0[scene.object_qpos], dtype=raw["object_qpos"].dtype)
    effect = control.object_effect(xp, obj0, raw["object_qpos"])
    valid = raw["stable"] & reachable & xp.all(xp.isfinite(effect), axis=-1)
    effect = xp.where(valid[..., None], effect, 0.0)
    hand = xp.where(valid[..., None, None], raw["hand"], 0.0)
    lifted = xp.where(valid, raw["object_qpos"][..., 2] - obj0[2], 0.0)
    return Outcome(effect=effect, hand=hand, contact=raw["contact"], contact_time=raw["contact_time"],
                   valid=valid, lifted=lifted)


def execute(actions, backend: str = "auto", config: WorldConfig = DEFAULT, mjx_from: int | None | str = "machine") -> Outcome:
    """Execute a batch of reach actions (n, 5) in the simulated world and return their Outcome.

    backend: ``"mujoco"`` (C engine, host threads), ``"mjx"`` (JAX, jit + vmap), or ``"auto"`` (by the
    batch width: ``choose_backend`` with ``mjx_from``).  Arrays come back as float32 / bool / int32 JAX
    arrays with the batch axis first.
    """
    return execute_with_plans(actions, backend, config, mjx_from)[0]


def execute_with_plans(actions, backend: str = "auto", config: WorldConfig = DEFAULT,
                       mjx_from: int | None | str = "machine"):
    """``execute`` that also returns the joint plans (IK residuals, reachability) it ran."""
    with phase("world/check"):
        a = check_actions(actions, config)
        engine = choose_backend(a.shape[0], backend, mjx_from)
    with phase("world/plan"):
        plans = jax.block_until_ready(plan_batch(a, config))
    with phase("world/physics"):
        if engine == "mujoco":
            raw = _c_engine(config).run(np.asarray(plans.arm), np.asarray(plans.fingers))
            out = finalize(np, raw, np.asarray(plans.reachable), config)
        else:
            from lppa_jax.worlds.robot.engine_mjx import batched_simulate

            impl = None if mjx_backend() == "jax" else "warp"
            raw = batched_simulate(config, impl, a.shape[0])(plans.arm, plans.fingers)
            out = jax.block_until_ready(finalize(jnp, raw, plans.reachable, config))
    return typed_outcome(out), plans


def ik_statistics(plans) -> dict:
    err = np.asarray(plans.ik_error)
    return {
        "reachable_fraction": float(np.mean(np.asarray(plans.reachable))),
        "residual_m": {name: {"median": float(np.median(err[:, j])), "p99": float(np.percentile(err[:, j], 99)),
                              "max": float(err[:, j].max())}
                       for j, name in enumerate(("approach", "centre", "final"))},
    }
