"""The robot's effect as the learner sees it (thesis §6.2.1, §7.2): what is predicted, compared and scored.

A world reports an effect as (Δposition (3, m), rotation vector r (3, rad) of q_final ⊗ q_initial⁻¹)
(``lppa_jax.outcome``).  The learner keeps Δposition and replaces the rotation by the object's **tilt**:
the minimal rotation that takes the object's initial axis (world ẑ: the cylinder starts upright) to its
final axis R(r)·ẑ, as a rotation vector (axis horizontal, so its z component is 0; angle = the angle
between the two axes, in [0, π]).  Spin about the object's own axis is discarded: for a uniform cylinder
it is invisible and, after a push, unpredictable (docs/design/learner.md, "What an orientation is").
``learner_effect`` is the one mapping (the reach's ``Task.learner_effect``); γ, split scoring, the forward
models' targets, the generalisation error and the bootstrap clustering all see effects only through it.

Units and tolerance (the object's own size, ``object_units``): position in object radii r; tilt in the
angle that moves no point of the object by more than r, 2·asin(r / 2ρ) with ρ = √(r² + (h/2)²) the
centre-to-rim-corner distance.  One scaled unit is the default tolerance (``lppa_jax.effects.is_correct``).
"""
from __future__ import annotations

import math

import jax
import jax.numpy as jnp

from lppa_jax.effects import EffectUnits
from lppa_jax.worlds.robot.config import DEFAULT, WorldConfig

__all__ = ["object_units", "UNITS", "rotate_z", "axis_tilt", "tilt_vector", "learner_effect"]


def object_units(world: WorldConfig = DEFAULT) -> EffectUnits:
    """(object radius, tilt that moves the object's farthest point — a rim corner — by one radius)."""
    r, h = float(world.object_radius), float(world.object_height)
    corner = math.hypot(r, h / 2)
    return EffectUnits(position=r, tilt=2.0 * math.asin(r / (2.0 * corner)))


UNITS = object_units(DEFAULT)  # the default world's units (3.5 cm, 0.51 rad)


def rotate_z(rotvec: jax.Array) -> jax.Array:
    """(..., 3) R(r)·ẑ: where a rotation given as rotation vector r (..., 3) takes the world z axis
    (Rodrigues' formula, with the small-angle series below 1e-4 rad)."""
    r = jnp.asarray(rotvec, jnp.float32)
    angle2 = jnp.sum(r * r, axis=-1, keepdims=True)
    angle = jnp.sqrt(angle2)
    small = angle < 1e-4
    safe = jnp.where(small, 1.0, angle)
    sinc = jnp.where(small, 1.0 - angle2 / 6.0, jnp.sin(safe) / safe)                        # sin θ / θ
    cosc = jnp.where(small, 0.5 - angle2 / 24.0, (1.0 - jnp.cos(safe)) / (safe * safe))      # (1 − cos θ) / θ²
    z = jnp.broadcast_to(jnp.asarray([0.0, 0.0, 1.0], jnp.float32), r.shape)
    r_cross_z = jnp.stack([r[..., 1], -r[..., 0], jnp.zeros_like(r[..., 0])], axis=-1)
    return z + sinc * r_cross_z + cosc * jnp.cross(r, r_cross_z)


def axis_tilt(axis: jax.Array) -> jax.Array:
    """(..., 3) rotation vector of the minimal rotation taking ẑ to the unit vector ``axis`` (..., 3).

    Its axis is ẑ × axis (horizontal), its angle the angle between ẑ and ``axis``; 0 for an upright axis.
    An exactly upside-down axis (no unique minimal rotation) maps to (π, 0, 0).
    """
    a = jnp.asarray(axis, jnp.float32)
    a = a / jnp.maximum(jnp.linalg.norm(a, axis=-1, keepdims=True), 1e-12)
    s = jnp.sqrt(a[..., 0] ** 2 + a[..., 1] ** 2)                                            # sin(tilt)
    tilt = jnp.arctan2(s, a[..., 2])
    tiny = s < 1e-7
    ratio = jnp.where(tiny, 1.0, tilt / jnp.where(tiny, 1.0, s))
    vec = jnp.stack([-a[..., 1], a[..., 0], jnp.zeros_like(s)], axis=-1) * ratio[..., None]
    flipped = jnp.asarray([math.pi, 0.0, 0.0], jnp.float32)
    return jnp.where((tiny & (a[..., 2] < 0))[..., None], flipped, vec)


def tilt_vector(rotvec: jax.Array) -> jax.Array:
    """(..., 3) the tilt part of a rotation vector (..., 3): spin about the object's axis removed."""
    return axis_tilt(rotate_z(rotvec))


def learner_effect(effect: jax.Array) -> jax.Array:
    """(..., 6) (Δposition, tilt vector) of a world effect (..., 6) = (Δposition, rotation vector)."""
    effect = jnp.asarray(effect, jnp.float32)
    return jnp.concatenate([effect[..., :3], tilt_vector(effect[..., 3:])], axis=-1)
