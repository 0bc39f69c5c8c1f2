"""The robot world as one pure JAX function: IK plan → MJX rollout → ``finalize(jnp)`` → ``Outcome``.

    world = robot_world(config, width)                   # a driver.worlds.JaxWorld
    outcome = jax.jit(world.execute)(key, actions)       # actions (n ≤ width, 5); pure: jit/scan-able

The host paths (``execute.execute``) plan on the host's JAX device, hand the plans to an engine (the C
engine, or MJX's ``batched_simulate``) and finalize the raw output, each a call of its own.  Here the same
three pieces are traced into one program, so the sweep's pure driver (``driver.step.make_scan_chunk``)
runs the robot world inside its ``lax.scan`` with no host round trip:

* the plan is ``trajectory.plan_reach`` vmapped over the batch, on the planner's own config
  (``execute.PLAN_FIELDS``) and at the host planner's width (``execute.PLAN_CHUNK``, chunks of
  ``PLAN_CHUNK``), as the host path's ``plan_batch`` computes it;
* the rollout is ``engine_mjx.make_simulate`` vmapped: the control law and the reflex already in ``lax``
  form (a ``scan`` over control periods of ``fori_loop(mjx.step)``), the exact capsule–cylinder collider
  included;
* ``execute.finalize`` with ``xp = jnp``: the same arithmetic as both host paths.  An action the IK cannot
  reach, an action outside the §7.2 space (the host path raises on one; inside a program it cannot, so it
  is flagged instead), a NaN, a runaway velocity or an object flung away gives ``valid = False`` with zero
  effect and hand — a diverged simulation is flagged, never averaged in.

The physics is deterministic: the key is accepted (the ``JaxWorld`` signature) and unused.

``width`` is the number of interactions per call the world is built for: the loop's R·K inside the scan.
The sweep's set-up calls (test set, bootstraps) go through the same compiled function in chunks of
``width`` (``JaxWorld.setup_width``), so a sweep compiles the MJX interaction twice (once standalone for
the set-up, once inside the scan chunk) instead of once per set-up size.  MJX's Warp backend sizes its
contact buffer by ``width`` (``engine_mjx.CONTACTS_PER_WORLD``); a call may be narrower, never wider.
"""
from __future__ import annotations

import functools

import jax
import jax.numpy as jnp

from lppa_jax.outcome import Outcome
from lppa_jax.protocols import pad_rows, typed_outcome
from lppa_jax.world import trajectory
from lppa_jax.world.action import in_action_space
from lppa_jax.world.config import DEFAULT, WorldConfig


@functools.lru_cache(maxsize=8)
def fused_execute(config: WorldConfig, width: int, impl: str | None = None):
    """The pure ``execute(key, actions (n, 5)) -> Outcome``, n ≤ ``width``; ``impl``: MJX's backend (None:
    JAX, ``"warp"``).  Not jitted: jit it at the call site (the scan driver traces it into its chunk).  Cached
    per (config, width, impl), so every ``jax.jit`` of it shares one compiled executable per input shape
    (``jax.jit(f)`` caches on ``f``; a ``jax.jit`` of an already jitted function would compile anew)."""
    from lppa_jax.world.engine_mjx import make_simulate, vmapped
    from lppa_jax.world.execute import PLAN_CHUNK, finalize, planner_config

    if width < 1:
        raise ValueError(f"width={width} must be ≥ 1 (interactions per world call)")
    simulate = vmapped(make_simulate(config, impl, width))
    plan_one = jax.vmap(functools.partial(trajectory.plan_reach, config=planner_config(config)))

    def plan(actions):
        # At the host path's width (execute.plan_batch): padded with copies of the first action to
        # a multiple of PLAN_CHUNK, in chunks of it.  XLA's arithmetic depends on the width (planned at
        # width 1 instead of 16, arm targets differ by ≈ 1e-6 rad, and contact dynamics amplify that to
        # centimetres), so planning at the same widths keeps the plans equal to the host path's.
        n = actions.shape[0]
        w = PLAN_CHUNK
        chunks = -(-n // w)
        padded = pad_rows(actions, chunks * w)
        if chunks == 1:
            plans = plan_one(padded)
        else:
            plans = jax.lax.map(plan_one, padded.reshape(chunks, w, -1))
            plans = jax.tree.map(lambda x: x.reshape((chunks * w,) + x.shape[2:]), plans)
        return jax.tree.map(lambda x: x[:n], plans)

    def execute(key: jax.Array, actions: jax.Array) -> Outcome:
        del key                                              # deterministic physics
        if impl == "warp" and actions.shape[0] > width:
            raise ValueError(f"{actions.shape[0]} actions in one call of a world built for width={width} "
                             f"(MJX Warp sizes its contact buffer by the width)")
        actions = jnp.asarray(actions, jnp.float32)
        plans = plan(actions)
        raw = simulate(plans.arm, plans.fingers)
        reachable = plans.reachable & in_action_space(actions, config, xp=jnp)
        return typed_outcome(finalize(jnp, raw, reachable, config))

    return execute


def default_impl() -> str | None:
    """MJX's backend as the host MJX path chooses it: Warp where it is installed and JAX runs on a GPU."""
    from lppa_jax.world.execute import mjx_backend

    return None if mjx_backend() == "jax" else "warp"


def robot_world(config: WorldConfig = DEFAULT, width: int = 1, impl: str | None = "auto"):
    """The robot world as a ``driver.worlds.JaxWorld`` for calls of ``width`` interactions (the sweep's
    R·K); set-up calls are run in chunks of ``width`` through the same compiled function.  ``impl``: MJX's
    backend, ``"auto"`` (``default_impl``), None (JAX) or ``"warp"``."""
    from lppa_jax.protocols import JaxWorld

    impl = default_impl() if impl == "auto" else impl
    return JaxWorld(fused_execute(config, width, impl), setup_width=width)
