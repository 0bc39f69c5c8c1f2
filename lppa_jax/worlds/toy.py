"""An analytic stand-in for the robot world, over the same reach-action space (thesis §7.2), pure JAX.

It exists so that the learner can be developed and tested in seconds.  It is not a physics model; it has
the structure the thesis describes (§8.2.1):

* **grasp-like family** (about a third of the actions): approaches high enough with a wide enough
  aperture.  The object is carried to the final waypoint: Δposition = (x, y, z) + (0, 0, rise) — linear in
  the action — minus a sag of 6 cm for marginal grasps (the object slides down a barely-enclosing hand: a
  smooth step in the grasp margin, i.e. along the family-boundary direction), a lateral
  slip of at most ``slip`` that depends on the palm angle, and 2 mm / 0.02 rad of noise.  One linear model
  over the family is often out of tolerance near the boundary; a few local ones are not: learnable.
* **push-like family** (about two thirds): the object slides along the approach direction by a distance
  that depends non-linearly on aperture and palm angle, with 6 mm of noise per axis, and topples (π/2
  about the horizontal axis normal to the push, extra roll) with a probability that rises with the
  contact height.  Harder: a linear model is often outside tolerance; local models help slowly.
* **misses** (≈ 1 %): very high approach with an almost closed hand passes over the object.
* **invalid** (``invalid_rate``, default 1 %): ``valid=False`` with NaN effect, like an IK failure.

The hand trajectory is a smooth curve through home → approach → centre → final (60 points), slightly
deflected after contact in pushes, so hand-model code can train on it.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.protocols import HostWorld
from lppa_jax.outcome import N_WAYPOINTS, Outcome
from lppa_jax.worlds.robot.action import APERTURE_MAX, task_waypoints
from lppa_jax.worlds.robot.config import LITERAL, WorldConfig


@dataclasses.dataclass(frozen=True)
class ToyConfig:
    world: WorldConfig = LITERAL   # the action space, θ uniform as §7.2 draws it
    grasp_threshold: float = 0.62   # grasp iff 0.55·height_frac + 0.45·openness > this (≈ 1/3 of actions)
    slip: float = 0.012             # m, grasp: palm-angle dependent lateral slip amplitude
    marginal_sag: float = 0.06      # m, grasp: a barely-enclosing grasp holds the object this much lower
    marginal_width: float = 0.12    # grasp-score margin below which a grasp is marginal (smooth step)
    grasp_pos_noise: float = 0.002  # m
    grasp_rot_noise: float = 0.02   # rad
    push_pos_noise: float = 0.006   # m per horizontal axis
    push_rot_noise: float = 0.08    # rad, yaw jitter of an upright push
    topple_height: float = 0.075    # m: contact height with 50 % topple probability
    topple_width: float = 0.008     # m: logistic width of the topple probability
    invalid_rate: float = 0.01
    home: tuple[float, float, float] = (0.35, 0.0, 0.55)  # m, tool point at home (toy only)


TOY_DEFAULT = ToyConfig()


def _smoothstep(s: jax.Array) -> jax.Array:
    return s * s * (3.0 - 2.0 * s)


def hand_path(action: jax.Array, home, world: WorldConfig, deflection: jax.Array) -> jax.Array:
    """(60, 3) tool-point positions: eased straight segments home→approach→centre→final, the last one
    bowed by ``deflection`` (3,) (the analytic worlds' hand trajectory)."""
    points = jnp.concatenate([jnp.asarray(home, jnp.float32)[None], task_waypoints(action, world)], 0)
    n_seg = N_WAYPOINTS // 3
    s = _smoothstep((jnp.arange(n_seg, dtype=jnp.float32) + 1.0) / n_seg)  # (20,), ends at 1
    segs = [points[i][None] + s[:, None] * (points[i + 1] - points[i])[None] for i in range(3)]
    path = jnp.concatenate(segs, 0)
    bump = jnp.sin(jnp.pi * s)  # 0 at both ends of the last segment
    return path.at[2 * n_seg:].add(bump[:, None] * deflection[None])


def analytic_outcome(effect: jax.Array, hand: jax.Array, touched: jax.Array, valid: jax.Array,
                     world: WorldConfig) -> Outcome:
    """One interaction's Outcome of an analytic world: NaN where invalid, contact at the waypoint where the
    tool point reaches the object's surface (+1 cm) on its way to the centre, ``lifted`` = Δz."""
    contact_at = N_WAYPOINTS // 3 + int(round((N_WAYPOINTS // 3) * (1 - (world.object_radius + 0.01) / world.approach_radius)))
    nan = jnp.float32(jnp.nan)
    return Outcome(
        effect=jnp.where(valid, effect, nan).astype(jnp.float32),
        hand=jnp.where(valid, hand, nan).astype(jnp.float32),
        contact=valid & touched,
        contact_time=jnp.where(valid & touched, contact_at, -1).astype(jnp.int32),
        valid=valid,
        lifted=jnp.where(valid, effect[2], nan).astype(jnp.float32),
    )


def _execute_one(key: jax.Array, action: jax.Array, config: ToyConfig) -> Outcome:
    k_noise_p, k_noise_r, k_topple, k_roll, k_invalid = jax.random.split(key, 5)
    vec = action[:3]
    theta, aperture = action[3], action[4]
    u = vec[:2] / jnp.maximum(jnp.linalg.norm(vec[:2]), 1e-6)           # horizontal push direction
    u3 = jnp.concatenate([u, jnp.zeros(1)])
    n3 = jnp.stack([-u[1], u[0], 0.0])                                    # horizontal normal to it
    phi = jnp.arctan2(u[1], u[0])
    height = config.world.object_center[2] - vec[2]                       # approach height above table
    wcfg = config.world
    height_frac = (height - wcfg.approach_band_bottom) / wcfg.approach_band_height
    openness = 1.0 - aperture / APERTURE_MAX
    rel = theta - phi

    is_grasp = 0.55 * height_frac + 0.45 * openness > config.grasp_threshold
    is_miss = (~is_grasp) & (height_frac > 0.9) & (openness < 0.1)

    # grasp: carried to the final waypoint
    margin = 0.55 * height_frac + 0.45 * openness - config.grasp_threshold
    sag = config.marginal_sag * jax.nn.sigmoid((config.marginal_width - margin) / 0.01)  # marginal: held low
    g_pos = vec + jnp.asarray([0.0, 0.0, wcfg.final_rise]) + config.slip * jnp.sin(rel) * n3
    g_pos = g_pos.at[2].add(-sag)
    g_pos = g_pos + config.grasp_pos_noise * jax.random.normal(k_noise_p, (3,))
    g_rot = 0.1 * jnp.sin(rel) * u3 + config.grasp_rot_noise * jax.random.normal(k_noise_r, (3,))

    # push: slide along u, maybe topple and roll
    p_topple = jax.nn.sigmoid((height - config.topple_height) / config.topple_width)
    toppled = jax.random.uniform(k_topple) < p_topple
    dist = 0.05 + 0.03 * aperture / APERTURE_MAX + 0.01 * jnp.cos(rel)
    dist = dist + jnp.where(toppled, 0.05 * jax.random.uniform(k_roll), 0.0)
    noise_xy = config.push_pos_noise * jax.random.normal(k_noise_p, (2,))
    drop = -(wcfg.object_height / 2 - wcfg.object_radius)
    p_pos = dist * u3 + 0.02 * jnp.sin(rel) * n3 + jnp.concatenate([noise_xy, jnp.zeros(1)])
    p_pos = p_pos.at[2].set(jnp.where(toppled, drop, 0.0))
    yaw = config.push_rot_noise * jax.random.normal(k_noise_r, ())
    p_rot = jnp.where(toppled, (jnp.pi / 2) * n3, jnp.stack([0.0, 0.0, yaw]))

    effect = jnp.where(is_grasp, jnp.concatenate([g_pos, g_rot]), jnp.concatenate([p_pos, p_rot]))
    effect = jnp.where(is_miss, 0.0, effect)
    deflection = jnp.where(is_grasp | is_miss, 0.0, 0.01) * jnp.sin(rel) * n3
    hand = hand_path(action, config.home, config.world, deflection)
    valid = jax.random.uniform(k_invalid) >= config.invalid_rate
    return analytic_outcome(effect, hand, ~is_miss, valid, wcfg)


def execute(key: jax.Array, actions: jax.Array, config: ToyConfig = TOY_DEFAULT) -> Outcome:
    """Outcomes of a batch of actions (n, 5): pure, jit/vmap-able; one independent key per action."""
    keys = jax.random.split(key, actions.shape[0])
    return jax.vmap(lambda k, a: _execute_one(k, a, config))(keys, actions)


def host_world(key: jax.Array, config: ToyConfig = TOY_DEFAULT) -> HostWorld:
    """The toy world as a host world, ``execute(call, actions (n, 5) numpy) -> Outcome`` (numpy).

    Call i uses ``fold_in(key, i)``, the key a pure world gets at call i, so that on it the two drivers of
    ``lppa_jax.experiment`` give identical results (build it with ``experiment.world_key(cfg)``).
    """
    jitted = jax.jit(lambda k, a: execute(k, a, config))

    def execute_call(call: int, actions) -> Outcome:
        out = jitted(jax.random.fold_in(key, call), jnp.asarray(actions, jnp.float32))
        return jax.tree.map(np.asarray, out)

    return HostWorld(execute_call)
