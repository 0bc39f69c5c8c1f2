"""The positive-control world: the thesis's world as its text describes it, built so that the answer is known.

Why it exists (docs/DESIGN.md, "The positive control"): LPPA's own findings (Fig. 8.2, 8.7a/b) do not emerge
on the robot worlds nor on the toy world.  Before concluding anything about the thesis from that, the
implementation must be run where, by construction, the effect structure the thesis reports holds exactly:

* **the approach height decides the effect** (§8.1.2: "z position was found to have a high weight in LDA
  computation, well-separable regions in the LD space"): an approach in the top third of the approach band
  grasps, every other pushes.  Uniform actions (§7.2) then give one grasp per two pushes (§8.1.1, Fig. 7.2),
  and one latent axis (z) separates the two effects, so each initial box is (almost) pure;
* **grasp is linear and quickly learnt** (§8.2.1: "It is easier for the forward model to predict the
  outcomes of the grasping actions because the object will be in the hand of the robot"): the object is
  carried to the final waypoint, Δposition = (x, y, z) + (0, 0, rise) exactly, 2 mm of noise, the tilt
  only noise (0.02 rad).  A linear model of the 7 action features fits it from about ten samples and is
  then right every time (within the object-size tolerance): its accuracy saturates;
* **push is learnable slowly**: the object slides along the approach direction by a distance that varies
  with the palm angle relative to the motion (± 4 cm, a sin 2(θ − φ) term) and the aperture, with 1 cm of
  noise per horizontal axis.  One linear model is right only part of the time; local models (splits)
  help, with more data;
* no misses, 1 % invalid interactions (as in the toy world).

Pure JAX, the same signature as ``worlds.toy.execute``, so it runs in the scan path (``--world control``).
It is a test world: it never stands in for the robot.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp

from lppa_jax.outcome import Outcome
from lppa_jax.worlds.toy import analytic_outcome, hand_path
from lppa_jax.worlds.robot.action import APERTURE_MAX
from lppa_jax.worlds.robot.config import LITERAL, WorldConfig


@dataclasses.dataclass(frozen=True)
class ControlConfig:
    world: WorldConfig = LITERAL    # the action space, θ uniform as §7.2 draws it
    grasp_height_frac: float = 2 / 3   # grasp iff the approach lies in the band's top third: P = 1/3
    grasp_pos_noise: float = 0.002  # m per axis
    grasp_rot_noise: float = 0.02   # rad per axis (tilt)
    push_base: float = 0.08         # m: slide distance at the mean palm angle and aperture
    push_palm: float = 0.04         # m: amplitude of the sin 2(θ − φ) term (beyond one linear model)
    push_aperture: float = 0.02     # m: extra slide with a closed hand (ϑ = 5)
    push_lateral: float = 0.02      # m: sideways drift ∝ sin(θ − φ)
    push_pos_noise: float = 0.01    # m per horizontal axis
    push_rot_noise: float = 0.05    # rad per horizontal tilt axis
    invalid_rate: float = 0.01
    home: tuple[float, float, float] = (0.35, 0.0, 0.55)  # m, tool point at home (for the hand trajectory)


CONTROL_DEFAULT = ControlConfig()


def _execute_one(key: jax.Array, action: jax.Array, config: ControlConfig) -> Outcome:
    k_grasp, k_push_p, k_push_r, k_invalid = jax.random.split(key, 4)
    wcfg = config.world
    vec = action[:3]
    theta, aperture = action[3], action[4]
    u = vec[:2] / jnp.maximum(jnp.linalg.norm(vec[:2]), 1e-6)            # horizontal direction of motion
    u3 = jnp.concatenate([u, jnp.zeros(1)])
    n3 = jnp.stack([-u[1], u[0], 0.0])
    rel = theta - jnp.arctan2(u[1], u[0])                                  # palm angle to the motion
    height = wcfg.object_center[2] - vec[2]                               # approach height above the table
    height_frac = (height - wcfg.approach_band_bottom) / wcfg.approach_band_height
    is_grasp = height_frac > config.grasp_height_frac

    g_noise = jax.random.normal(k_grasp, (6,))
    g_pos = vec + jnp.asarray([0.0, 0.0, wcfg.final_rise]) + config.grasp_pos_noise * g_noise[:3]
    g_rot = config.grasp_rot_noise * g_noise[3:] * jnp.asarray([1.0, 1.0, 0.0])

    dist = (config.push_base + config.push_palm * jnp.sin(2.0 * rel)
            + config.push_aperture * aperture / APERTURE_MAX)
    p_noise = jax.random.normal(k_push_p, (2,))
    p_pos = dist * u3 + config.push_lateral * jnp.sin(rel) * n3
    p_pos = p_pos + config.push_pos_noise * jnp.concatenate([p_noise, jnp.zeros(1)])
    p_rot = config.push_rot_noise * jnp.concatenate([jax.random.normal(k_push_r, (2,)), jnp.zeros(1)])

    effect = jnp.where(is_grasp, jnp.concatenate([g_pos, g_rot]), jnp.concatenate([p_pos, p_rot]))
    deflection = jnp.where(is_grasp, 0.0, 0.01) * jnp.sin(rel) * n3
    hand = hand_path(action, config.home, wcfg, deflection)
    valid = jax.random.uniform(k_invalid) >= config.invalid_rate
    return analytic_outcome(effect, hand, jnp.ones((), bool), valid, wcfg)


def execute(key: jax.Array, actions: jax.Array, config: ControlConfig = CONTROL_DEFAULT) -> Outcome:
    """Outcomes of a batch of actions (n, 5): pure, jit/vmap-able; one independent key per action."""
    keys = jax.random.split(key, actions.shape[0])
    return jax.vmap(lambda k, a: _execute_one(k, a, config))(keys, actions)


def is_grasp(actions: jax.Array, config: ControlConfig = CONTROL_DEFAULT) -> jax.Array:
    """(...,) bool: the actions whose outcome is a grasp (the world's ground truth, for tests and tables);
    ``config``: any analytic world's with ``world`` and ``grasp_height_frac`` (the learning-curve control's too)."""
    wcfg = config.world
    height = wcfg.object_center[2] - actions[..., 2]
    return (height - wcfg.approach_band_bottom) / wcfg.approach_band_height > config.grasp_height_frac

