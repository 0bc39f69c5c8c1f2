"""From an action to the joint-space plan the controller follows (§7.1–§7.2).

home → approach position → object centre → final position: IK for the three task-space waypoints, then a
C¹ piecewise cubic Bezier spline in joint space that passes through all four configurations, sampled at
60 waypoints.  Pure JAX, written for one action; vmap at the call site.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from lppa_jax.worlds.robot import kinematics
from lppa_jax.worlds.robot.action import task_waypoints
from lppa_jax.worlds.robot.gripper import FINGER_CLOSED, FINGER_OPEN, N_FINGER_JOINTS, finger_targets  # noqa: F401
from lppa_jax.worlds.robot.config import WorldConfig

# Home configuration (Fig. 6.2): the hand 45 cm in front of the base and 40 cm above the table, palm
# facing the object (+x), elbow up and behind the shoulder, wrist above the hand.  One of the 8 IK
# solutions of that pose; tests check FK(HOME_Q) against it.
HOME_Q = (2.3603, -2.2883, 2.4157, -0.1274, 0.7895, 0.0)
HOME_TOOL_POSITION = (0.45, 0.0, 0.40)

# Further IK seeds tried besides the previous waypoint's configuration: other elbow/wrist branches of
# the home pose.  The reachable solution nearest the previous configuration wins.
IK_SEEDS = (
    HOME_Q,
    (2.3603, -1.9678, 2.7600, 2.3495, -0.7895, 3.1416),
    (0.7813, -3.0929, 2.4157, 0.6773, -0.7895, 0.0),
    (0.7813, -0.8533, -2.4157, -3.0142, -0.7895, 0.0),
)

# The finger pre-shape for the aperture ϑ lives in gripper.py (re-exported here for callers).


class Plan(NamedTuple):
    arm: jax.Array          # (60, 6) joint targets, one per waypoint
    fingers: jax.Array      # (9,) pre-shape finger targets for the aperture ϑ
    knots: jax.Array        # (4, 6) home, approach, centre, final configurations
    ik_error: jax.Array     # (3,) position residual (m) of the approach, centre, final IK
    reachable: jax.Array    # () bool: all three IK targets reached within tolerance


def _solve_from_seeds(q_prev, position, rotation, config: WorldConfig):
    seeds = jnp.concatenate([q_prev[None], jnp.asarray(IK_SEEDS, dtype=q_prev.dtype)], axis=0)
    results = jax.vmap(
        lambda s: kinematics.solve_ik(s, position, rotation, config.ik_iterations, tolerance=config.ik_tolerance)
    )(seeds)
    distance = jnp.linalg.norm(results.q - q_prev, axis=-1)
    # Reachable first, nearest to the previous configuration among those; else the smallest residual.
    score = jnp.where(results.reachable, distance, 1e3 + results.position_error)
    best = jnp.argmin(score)
    return jax.tree.map(lambda x: x[best], results)


def bezier_spline(knots: jax.Array, segment_waypoints: tuple[int, ...]) -> jax.Array:
    """C¹ piecewise cubic Bezier through the four knots home, approach, centre, final (4, D).

    Velocities (per waypoint) at the knots: zero at home and at the final position (the reach starts and
    ends at rest); at the approach knot, pointing at the centre knot, so that the hand arrives at the
    approach position already moving toward the object (a reach, not a swoop over it); at the centre, the
    Catmull-Rom tangent (q_final − q_approach) / (n₂ + n₃), because approach, centre and final lie on one
    line through the object.  Each segment's two inner control points are its end knots moved by a third
    of the segment duration times those velocities, so velocity is continuous at every knot.  Segment s is
    sampled at u = 1/n_s, …, 1: the approach, centre and final configurations are waypoints 19, 39 and 59.
    """
    n = segment_waypoints
    velocity = jnp.stack([
        jnp.zeros_like(knots[0]),
        (knots[2] - knots[1]) / n[1],
        (knots[3] - knots[1]) / (n[1] + n[2]),
        jnp.zeros_like(knots[0]),
    ])
    samples = []
    for s, count in enumerate(segment_waypoints):
        p0, p3 = knots[s], knots[s + 1]
        p1 = p0 + velocity[s] * count / 3.0
        p2 = p3 - velocity[s + 1] * count / 3.0
        u = (jnp.arange(1, count + 1, dtype=knots.dtype) / count)[:, None]
        samples.append((1 - u) ** 3 * p0 + 3 * (1 - u) ** 2 * u * p1 + 3 * (1 - u) * u**2 * p2 + u**3 * p3)
    return jnp.concatenate(samples, axis=0)


def plan_reach(action: jax.Array, config: WorldConfig) -> Plan:
    """One action (5,) → joint plan.  Orientation (θ) is held through all three task waypoints."""
    rotation = kinematics.tool_rotation(action[3])
    targets = task_waypoints(action, config)
    q = jnp.asarray(HOME_Q, dtype=action.dtype)
    knots, errors, ok = [q], [], jnp.asarray(True)
    for j in range(3):
        res = _solve_from_seeds(q, targets[j], rotation, config)
        q = res.q
        knots.append(q)
        errors.append(res.position_error)
        ok = ok & res.reachable
    knots = jnp.stack(knots)
    arm = bezier_spline(knots, config.segment_waypoints)
    return Plan(arm, finger_targets(action[4]), knots, jnp.stack(errors), ok)
