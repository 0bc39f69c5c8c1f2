"""What one interaction returns, shared by every world (robot, toy, real, or a task's own).

All fields carry the batch axes of the actions in front.  The orientation part of the effect is
the *rotation vector* (axis × angle, radians, world frame) of the object's relative rotation
``q_final ⊗ q_initial⁻¹``; it is zero for no rotation and ≈ π/2 in magnitude for a toppled cylinder.
The learner's ``tell`` reads only ``effect`` and ``valid``; the robot's extras (hand, contact,
contact_time, lifted: the hand models, ``categorize``) may be None in a world that is not the robot
(``lppa_jax.task``).  Keyword-only.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from lppa_jax.labels import Category

__all__ = ["N_WAYPOINTS", "Outcome", "GRASP_LIFT_M", "MOVE_EPS_M", "ROTATE_EPS_RAD", "categorize"]

N_WAYPOINTS = 60  # §7.2: 60 points sampled from the joint-space spline


@struct.dataclass(kw_only=True)
class Outcome:
    effect: jax.Array                      # (..., E) float32; the robot's 6: Δposition (m), rotation vector (rad)
    hand: jax.Array | None = None          # (..., 60, 3) float32: tool-point position at each waypoint (m)
    contact: jax.Array | None = None       # (...,) bool: the gripper or arm touched the object
    contact_time: jax.Array | None = None  # (...,) int32: waypoint index of first contact, -1 when none
    valid: jax.Array                       # (...,) bool: False for IK failure, NaN or unstable physics
    lifted: jax.Array | None = None        # (...,) float32: final object height minus initial height (m)


# An object counts as grasped when it ends held at least this far above where it started.  The final
# waypoint is 15 cm above the object's centre, so a held object rises ≈ 15 cm; a toppled one sinks.
GRASP_LIFT_M = 0.05
# Below these the object did not move: a miss (unless a contact was seen).
MOVE_EPS_M = 0.005
ROTATE_EPS_RAD = 0.05


def categorize(outcome: Outcome) -> jax.Array:
    """Physical category per interaction, a ``labels.Category`` (world ground truth, not the learner's
    region families): MISS / PUSH / GRASP / INVALID, int32 of the batch shape."""
    moved = (jnp.linalg.norm(outcome.effect[..., :3], axis=-1) > MOVE_EPS_M) | (
        jnp.linalg.norm(outcome.effect[..., 3:], axis=-1) > ROTATE_EPS_RAD
    )
    touched = outcome.contact | moved
    cat = jnp.where(outcome.lifted > GRASP_LIFT_M, Category.GRASP, jnp.where(touched, Category.PUSH, Category.MISS))
    return jnp.where(outcome.valid, cat, Category.INVALID).astype(jnp.int32)
