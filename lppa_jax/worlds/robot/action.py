"""The parameterised reach action a = (x, y, z, θ, ϑ) (thesis §7.1–§7.2).

(x, y, z) is the approach vector: the approach position is P = object_centre − (x, y, z).
θ ∈ [−π, π] is the wrist rotation about the table normal, ϑ ∈ [0, 5] the aperture (0 open, 5 closed).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.worlds.robot.config import DEFAULT, WorldConfig

ACTION_DIM = 5
APERTURE_MAX = 5.0
FEATURE_DIM = 6  # (x, y, z, cos θ, sin θ, ϑ): the linear-model representation of an action


def sample_actions(key: jax.Array, n: int, config: WorldConfig = DEFAULT) -> jax.Array:
    """n actions (n, 5) per §7.2: P uniform on the lateral surface of the approach cylinder, ϑ uniform
    in [0, 5], θ uniform in [−π, π] (``config.theta_concentration`` = 0) or drawn around facing the
    motion (> 0, see ``palm_offset``)."""
    key_az, key_h, key_theta, key_ap = jax.random.split(key, 4)
    azimuth = jax.random.uniform(key_az, (n,), minval=-jnp.pi, maxval=jnp.pi)
    height = config.approach_band_bottom + config.approach_band_height * jax.random.uniform(key_h, (n,))
    cx, cy, cz = config.object_center
    approach = jnp.stack(
        [cx + config.approach_radius * jnp.cos(azimuth), cy + config.approach_radius * jnp.sin(azimuth), height],
        axis=-1,
    )
    vector = jnp.asarray([cx, cy, cz]) - approach
    theta = wrap_angle(jnp.arctan2(vector[:, 1], vector[:, 0])
                       + palm_offset(key_theta, n, config.theta_concentration))[:, None]
    aperture = jax.random.uniform(key_ap, (n, 1), minval=0.0, maxval=APERTURE_MAX)
    return jnp.concatenate([vector, theta, aperture], axis=-1).astype(jnp.float32)


def wrap_angle(angle: jax.Array) -> jax.Array:
    """Angle(s) wrapped into [−π, π)."""
    return (angle + jnp.pi) % (2 * jnp.pi) - jnp.pi


def palm_offset(key: jax.Array, n: int, concentration) -> jax.Array:
    """n angles of the palm normal to the direction of motion, from a wrapped Cauchy distribution of
    concentration ρ (inverse-CDF, closed form): density (1 − ρ²) / (2π (1 + ρ² − 2ρ cos φ)) on the whole
    circle.  ρ = 0 is uniform, so θ = heading + offset is uniform in [−π, π] as in §7.2, bit for bit
    in distribution; ρ → 1 concentrates the palm on facing the motion."""
    u = jax.random.uniform(key, (n,), minval=-0.5, maxval=0.5)
    rho = jnp.asarray(concentration, jnp.float32)
    return 2.0 * jnp.arctan((1.0 - rho) / (1.0 + rho) * jnp.tan(jnp.pi * u))


def approach_position(action: jax.Array, config: WorldConfig = DEFAULT) -> jax.Array:
    """P = object_centre − (x, y, z); batch axes in front."""
    return jnp.asarray(config.object_center, dtype=action.dtype) - action[..., :3]


def task_waypoints(action: jax.Array, config: WorldConfig = DEFAULT) -> jax.Array:
    """(..., 3, 3): approach position, object centre, final position (approach mirrored, raised)."""
    centre = jnp.broadcast_to(jnp.asarray(config.object_center, dtype=action.dtype), action[..., :3].shape)
    approach = centre - action[..., :3]
    final = centre + action[..., :3] + jnp.asarray([0.0, 0.0, config.final_rise], dtype=action.dtype)
    return jnp.stack([approach, centre, final], axis=-2)


def action_features(action: jax.Array) -> jax.Array:
    """(..., 6) linear-model features: θ enters as (cos θ, sin θ) because it is circular."""
    theta = action[..., 3:4]
    return jnp.concatenate([action[..., :3], jnp.cos(theta), jnp.sin(theta), action[..., 4:5]], axis=-1)


def action_features_np(actions: np.ndarray) -> np.ndarray:
    """(N, 6) float64 ``action_features`` of host actions (N, 5), computed in numpy (the bootstrap's)."""
    th = actions[:, 3:4]
    return np.concatenate([actions[:, :3], np.cos(th), np.sin(th), actions[:, 4:5]], axis=1).astype(np.float64)


def in_action_space(action: jax.Array, config: WorldConfig = DEFAULT, tol: float = 1e-4, xp=jnp) -> jax.Array:
    """True where an action lies in the §7.2 sampling domain (radius, height band, θ and ϑ ranges).
    ``xp=np`` checks host arrays without a device round trip."""
    radius = xp.linalg.norm(action[..., :2], axis=-1)
    height = config.object_center[2] - action[..., 2]
    return (
        (xp.abs(radius - config.approach_radius) < tol + 1e-3)
        & (height >= config.approach_band_bottom - tol)
        & (height <= config.approach_band_bottom + config.approach_band_height + tol)
        & (xp.abs(action[..., 3]) <= np.pi + tol)
        & (action[..., 4] >= -tol)
        & (action[..., 4] <= APERTURE_MAX + tol)
    )
