"""The control law and the outcome read-out, written once for both engines (thesis §7.1–§7.2).

Functions take an array namespace ``xp`` (numpy for the C engine, jax.numpy for MJX) so that the two
engines run literally the same arithmetic.  Control is updated once per waypoint period (``substeps``
physics steps); the grasp reflex is evaluated at those same instants, on the touches seen at any physics
step of the period before (each engine or-s its contacts over the period's steps).
"""
from __future__ import annotations

import numpy as np

from typing import NamedTuple

from lppa_jax.worlds.robot.gripper import FINGER_CLOSED, FINGER_OPEN

CLOSED_FINGERS = np.tile(np.asarray(FINGER_CLOSED, dtype=np.float64), 3)
OPEN_FINGERS = np.tile(np.asarray(FINGER_OPEN, dtype=np.float64), 3)

# An interaction whose state leaves these bounds is flagged unstable (valid=False).
MAX_QVEL = 200.0           # rad/s or m/s
MAX_OBJECT_DISTANCE = 2.0  # m from where it started


def contact_matrices(model, gripper_geoms, robot_geoms, object_geom="object"):
    """(ngeom, ngeom) bool lookups: does a contact between geoms (i, j) count as gripper / robot touch."""
    obj = model.geom(object_geom).id
    grip = np.zeros((model.ngeom, model.ngeom), dtype=bool)
    robot = np.zeros_like(grip)
    for names, table in ((gripper_geoms, grip), (robot_geoms, robot)):
        for n in names:
            g = model.geom(n).id
            table[obj, g] = table[g, obj] = True
    return grip, robot


def touching(xp, table, geom, dist):
    """Any active contact (dist < 0) whose geom pair is marked in ``table``; geom (ncon, 2), dist (ncon,)."""
    return xp.any(table[geom[:, 0], geom[:, 1]] & (dist < 0))


def finger_command(xp, finger_cmd, pre_shape, reflex, max_delta):
    """Move finger targets toward the pre-shape, or toward fully closed once the reflex fired, at a
    bounded rate (the gripper's closing speed)."""
    goal = xp.where(reflex[..., None], xp.asarray(CLOSED_FINGERS, dtype=finger_cmd.dtype), pre_shape)
    return finger_cmd + xp.clip(goal - finger_cmd, -max_delta, max_delta)


class PeriodState(NamedTuple):
    """Controller memory carried from one control period to the next (scalars per interaction)."""
    fingers: object        # (9,) current finger targets
    reflex: object         # bool: the grasp reflex has fired
    pause_left: object     # int: control periods of reflex pause still to hold
    next_waypoint: object  # int: index of the next waypoint to command
    contact: object        # bool: any robot–object contact seen so far
    contact_time: object   # int: control period of the first contact, −1 before


class ControlParams(NamedTuple):
    """The control law's per-world constants: scalars for one world, or (B,) arrays for a batch whose rows
    belong to different worlds (the C engine running several candidate worlds in one call)."""
    pause_periods: object  # int: control periods the arm holds still after the reflex fires
    max_delta: object      # rad: the most a finger target moves in one control period (closing speed)


def control_params(config) -> ControlParams:
    return ControlParams(config.reflex_pause_periods, config.finger_close_speed * config.substeps * config.timestep)


def initial_period_state(xp, dtype=np.float64) -> PeriodState:
    return PeriodState(xp.asarray(OPEN_FINGERS, dtype=dtype), xp.asarray(False), xp.asarray(0),
                       xp.asarray(0), xp.asarray(False), xp.asarray(-1))


def period_control(xp, i, state: PeriodState, arm, pre_shape, grip_touch, robot_touch, params: ControlParams):
    """One control update at the start of period ``i`` (thesis §7.1), for one interaction (MJX, vmapped) or a
    batch (the C engine: state fields, touches and ``record`` with a leading batch axis, arm (B, 60, 6);
    ``params`` scalars, or per-row arrays with ``max_delta`` of shape (B, 1)).

    The reflex fires at the first control instant after a gripper–object contact at any physics step
    (``grip_touch``: touched during the last period; latency ≤ one period): the fingers then
    close at the gripper's speed and the arm holds its last target for ``params.pause_periods`` before
    moving on through the remaining waypoints to the final position.  Returns the new state, the arm
    target (6,), and the waypoint index whose measured tool position is recorded after this period
    (−1 for none: paused or past the last waypoint).
    """
    n_wp = arm.shape[-2]
    first_contact = robot_touch & ~state.contact
    contact_time = xp.where(first_contact, i, state.contact_time)
    fire = grip_touch & ~state.reflex
    reflex = state.reflex | grip_touch
    pause_left = xp.where(fire, params.pause_periods, state.pause_left)
    paused = pause_left > 0
    fingers = finger_command(xp, state.fingers, pre_shape, reflex, params.max_delta)
    w = state.next_waypoint
    held = xp.clip(w - 1, 0, n_wp - 1)   # a reflex after the last waypoint holds the last one
    index = xp.where(paused, held, xp.minimum(w, n_wp - 1))
    record = xp.where(paused | (w >= n_wp), -1, w)
    new = PeriodState(
        fingers=fingers,
        reflex=reflex,
        pause_left=xp.where(paused, pause_left - 1, pause_left),
        next_waypoint=xp.where(paused, w, w + 1),
        contact=state.contact | robot_touch,
        contact_time=contact_time,
    )
    target = xp.take_along_axis(arm, xp.asarray(index)[..., None, None], axis=-2)[..., 0, :]
    return new, target, record


# An object is at rest when every velocity of its free joint is below these (WorldConfig.interaction_end "rest").
REST_SPEED = 1e-3          # m/s
REST_SPIN = 1e-3           # rad/s


def settled(state: PeriodState, n_waypoints: int, settle_periods: int):
    """Whether an interaction has held its last waypoint for ``settle_periods`` control periods (no reflex
    pause running)."""
    return (state.next_waypoint >= n_waypoints + settle_periods) & (state.pause_left == 0)


def finished(xp, end: str, state: PeriodState, n_waypoints: int, settle_periods: int, object_qvel, robot_touch):
    """Whether an interaction's physics stops at this control instant (``WorldConfig.interaction_end``): never
    for "fixed" (it runs n_periods); once settled for "settle"; once settled with its object at rest
    (``object_qvel`` (…, 6): linear then angular) and no robot contact in the last period for "rest"."""
    if end == "fixed":
        return xp.zeros(xp.shape(state.next_waypoint), bool)
    done = settled(state, n_waypoints, settle_periods)
    if end == "rest":
        still = (xp.max(xp.abs(object_qvel[..., :3]), axis=-1) < REST_SPEED) & (
            xp.max(xp.abs(object_qvel[..., 3:]), axis=-1) < REST_SPIN)
        done = done & still & ~robot_touch
    return done


def quat_conj(xp, q):
    return q * xp.asarray([1.0, -1.0, -1.0, -1.0], dtype=q.dtype)


def quat_mul(xp, a, b):
    aw, ax, ay, az = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bw, bx, by, bz = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    return xp.stack([
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    ], axis=-1)


def rotation_vector(xp, q):
    """Unit quaternion (w, x, y, z) → rotation vector (axis × angle, angle in [0, π])."""
    q = xp.where(q[..., :1] < 0, -q, q)
    vec = q[..., 1:]
    s = xp.linalg.norm(vec, axis=-1, keepdims=True)
    angle = 2.0 * xp.arctan2(s, q[..., :1])
    scale = xp.where(s > 1e-9, angle / xp.maximum(s, 1e-12), 2.0)
    return vec * scale


def object_effect(xp, object_qpos0, object_qpos):
    """Δposition (3) and Δorientation as a world-frame rotation vector (3) of q_final ⊗ q_initial⁻¹."""
    dpos = object_qpos[..., :3] - object_qpos0[..., :3]
    q0 = object_qpos0[..., 3:7] / xp.linalg.norm(object_qpos0[..., 3:7], axis=-1, keepdims=True)
    q1 = object_qpos[..., 3:7] / xp.linalg.norm(object_qpos[..., 3:7], axis=-1, keepdims=True)
    drot = rotation_vector(xp, quat_mul(xp, q1, quat_conj(xp, q0)))
    return xp.concatenate([dpos, drot], axis=-1)


def stable(xp, qpos, qvel, object_qpos0, object_slice):
    """False for NaN/inf, runaway velocities, or an object flung far away."""
    finite = xp.all(xp.isfinite(qpos), axis=-1) & xp.all(xp.isfinite(qvel), axis=-1)
    calm = xp.max(xp.abs(xp.where(xp.isfinite(qvel), qvel, 0.0)), axis=-1) < MAX_QVEL
    disp = qpos[..., object_slice][..., :3] - object_qpos0[..., :3]
    near = xp.linalg.norm(xp.where(xp.isfinite(disp), disp, 1e9), axis=-1) < MAX_OBJECT_DISTANCE
    return finite & calm & near
