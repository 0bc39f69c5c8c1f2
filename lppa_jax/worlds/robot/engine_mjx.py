"""MJX: the same interaction as pure JAX (``jit`` + ``vmap``), the GPU path for wide batches.

``make_simulate(config)`` returns a pure function of one interaction's plan; vmapping it over a batch
and jitting is left to the caller (``batched_simulate`` does it for ``execute``).
"""
from __future__ import annotations

import functools

import jax
import jax.numpy as jnp
import mujoco
from mujoco import mjx

from lppa_jax.worlds.robot import control
from lppa_jax.worlds.robot.collide import use_exact_capsule_cylinder
from lppa_jax.worlds.robot.config import WorldConfig
from lppa_jax.worlds.robot.scene import REFLEX_GEOMS, ROBOT_GEOMS, build_scene


def _contacts(d, world):
    """``(geom (n, 2), dist (n,))`` of world ``world``'s contacts, others' at ``dist = inf``.

    The JAX backend keeps each world's contacts in its own Data.  Warp keeps one buffer for the whole
    vmapped batch (``naconmax`` rows, the first ``nacon`` filled, each tagged with its ``worldid``, the
    batch index), which every world of the vmap sees whole: a world reads the rows tagged with its index.
    """
    impl = getattr(d, "_impl", None)
    if hasattr(impl, "contact__worldid"):
        rows = jnp.arange(impl.contact__worldid.shape[0])
        mine = (rows < jnp.reshape(impl.nacon, (-1,))[0]) & (impl.contact__worldid == world)
        return impl.contact__geom, jnp.where(mine, impl.contact__dist, jnp.inf)
    contact = getattr(impl, "contact", None) if impl is not None else None
    contact = contact if contact is not None else d.contact
    return contact.geom, contact.dist


def _solver_niter(d):
    n = getattr(getattr(d, "_impl", None), "solver_niter", None)
    return jnp.full((), -1, jnp.int32) if n is None else jnp.max(jnp.asarray(n)).astype(jnp.int32)


# Warp allocates contacts for all worlds of a vmapped batch at once (``naconmax`` is a total) and
# constraint rows per world; the JAX backend's fixed sizes for this scene are 31 contacts and 139 rows.
CONTACTS_PER_WORLD = 32
CONSTRAINTS_PER_WORLD = 140


@functools.lru_cache(maxsize=16)
def make_simulate(config: WorldConfig, impl: str | None = None, batch: int = 1, graph_mode: str | None = None):
    """Pure ``simulate(arm (60, 6), pre_shape (9,), world=0) -> dict`` for one interaction on MJX.

    ``batch``: the vmapped width the function will run at (Warp sizes its contact buffer by it).
    ``graph_mode``: Warp's CUDA graph capture, a name of ``warp.JaxCallableGraphMode`` (``"WARP"``, MJX's
    default on a GPU: Warp captures each call's kernels once and replays the graph; ``"NONE"``: every
    kernel launched anew; ``"WARP_STAGED"``, ``"WARP_STAGED_EX"``); None: MJX's default.  Warp only.
    ``world``: the interaction's index in that batch; Warp tags each contact with it (``_contacts``), so a
    vmapped call passes ``jnp.arange(batch)``; the JAX backend ignores it.
    The output's ``solver_niter`` is the most constraint-solver iterations any physics step used
    (compare with the model's iteration limit to see whether the solver hit it); −1 where the backend
    does not report it (MJX's JAX backend counts iterations internally but never writes them to Data).
    """
    if impl == "warp" and config.interaction_end != "fixed":
        # Holding a finished interaction selects old against new over the whole Data; Warp's contact buffer is
        # one for the batch, so the selection would give every world its own copy of it (wrong and large).
        raise ValueError(f"interaction_end={config.interaction_end!r} is not supported on MJX's Warp backend "
                         "(only 'fixed', the reference engine's)")
    scene = build_scene(config)
    # Every robot–object pair is capsule–cylinder: MJX's JAX backend gets the exact collider (collide.py).
    use_exact_capsule_cylinder()
    if graph_mode is not None and impl != "warp":
        raise ValueError(f"graph_mode={graph_mode!r} is a Warp option (impl={impl!r})")
    if graph_mode is None:
        mx = mjx.put_model(scene.model, impl=impl)
    else:
        import warp

        mx = mjx.put_model(scene.model, impl=impl, graph_mode=getattr(warp.JaxCallableGraphMode, graph_mode))
    grip_np, robot_np = control.contact_matrices(scene.model, REFLEX_GEOMS[config.reflex_trigger], ROBOT_GEOMS)
    grip_table, robot_table = jnp.asarray(grip_np), jnp.asarray(robot_np)
    data = mujoco.MjData(scene.model)
    data.qpos[:] = scene.qpos0
    # The initial state's derived quantities come from the C engine (≈ 20 ms); an un-jitted mjx.forward
    # here ran op by op for ≈ 75 s on a 2-core CPU.  Every mjx.step recomputes them from qpos/qvel anyway.
    mujoco.mj_forward(scene.model, data)
    sizes = {} if impl != "warp" else {"naconmax": CONTACTS_PER_WORLD * batch, "njmax": CONSTRAINTS_PER_WORLD}
    d0 = mjx.put_data(scene.model, data, impl=impl, **sizes)
    n_wp, tool = config.n_waypoints, scene.tool_site
    params = control.control_params(config)

    def simulate(arm: jax.Array, pre_shape: jax.Array, world: jax.Array | int = 0) -> dict[str, jax.Array]:
        dtype = d0.qpos.dtype
        arm = arm.astype(dtype)
        pre_shape = pre_shape.astype(dtype)
        state = control.initial_period_state(jnp, dtype)
        d = d0.replace(ctrl=d0.ctrl.at[:6].set(arm[0]))

        def touches(d):
            geom, dist = _contacts(d, world)
            return (control.touching(jnp, grip_table, geom, dist),
                    control.touching(jnp, robot_table, geom, dist))

        def substep(_, carry):
            # The reflex sees every physics step: touches are or-ed over the period (as the C engine's
            # per-step contact sensors) and read at the next control instant.
            d, niter, grip, robot = carry
            d = mjx.step(mx, d)
            g, r = touches(d)
            niter = jnp.maximum(niter, _solver_niter(d)) if impl == "warp" else niter
            return d, niter, grip | g, robot | r

        def period(carry, i):
            d, state, hand, niter, grip, robot = carry
            state, target, record = control.period_control(jnp, i, state, arm, pre_shape, grip, robot, params)
            d = d.replace(ctrl=jnp.concatenate([target, state.fingers]))
            no = jnp.zeros((), bool)
            d, niter, grip, robot = jax.lax.fori_loop(0, config.substeps, substep, (d, niter, no, no))
            slot = jnp.maximum(record, 0)
            hand = hand.at[slot].set(jnp.where(record >= 0, d.site_xpos[tool], hand[slot]))
            return (d, state, hand, niter, grip, robot), None

        dof = scene.model.jnt_dofadr[scene.model.joint("object").id]

        def period_or_hold(carry, i):
            # A finished interaction (``interaction_end``) keeps its carry: the C engine steps it no more.
            new, _ = period(carry, i)
            d, state, robot = carry[0], carry[1], carry[5]
            done = control.finished(jnp, config.interaction_end, state, n_wp, config.settle_periods,
                                    d.qvel[dof:dof + 6], robot)
            return jax.tree.map(lambda old, x: jnp.where(done, old, x), carry, new), None

        hand0 = jnp.zeros((n_wp, 3), dtype)
        grip0, robot0 = touches(d)
        carry = (d, state, hand0, jnp.full((), -1, jnp.int32), grip0, robot0)
        step = period if config.interaction_end == "fixed" else period_or_hold
        (d, state, hand, niter, _, _), _ = jax.lax.scan(step, carry, jnp.arange(config.n_periods))
        obj0 = jnp.asarray(scene.qpos0[scene.object_qpos], dtype)
        ok = control.stable(jnp, d.qpos, d.qvel, obj0, scene.object_qpos)
        return {
            "object_qpos": d.qpos[scene.object_qpos],
            "hand": hand,
            "contact": state.contact,
            "reflex": state.reflex,
            "contact_time": state.contact_time.astype(jnp.int32),
            "stable": ok,
            "solver_niter": niter,
        }

    return simulate


@functools.lru_cache(maxsize=16)
def batched_simulate(config: WorldConfig, impl: str | None = None, batch: int = 1, graph_mode: str | None = None):
    """jit(vmap(simulate)) over a batch of ``batch`` plans: ``(arm (b, 60, 6), pre_shape (b, 9)) -> dict``."""
    return jax.jit(vmapped(make_simulate(config, impl, batch, graph_mode)))


def vmapped(simulate):
    """``simulate`` over a batch of plans, each told its index in the batch (``make_simulate``'s ``world``)."""
    def run(arm: jax.Array, pre_shape: jax.Array) -> dict[str, jax.Array]:
        return jax.vmap(simulate)(arm, pre_shape, jnp.arange(arm.shape[0], dtype=jnp.int32))
    return run
