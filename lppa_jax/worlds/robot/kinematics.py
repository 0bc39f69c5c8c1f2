"""UR10 forward and inverse kinematics as pure JAX functions.

The thesis used KDL; ours is damped least squares on the DH chain, written for one target and vmapped
at the call site.  Every solve reports its residual, and a target whose residual stays above the
tolerance is flagged unreachable rather than silently approximated.
"""
from __future__ import annotations

from typing import NamedTuple

import jax
import jax.numpy as jnp

from lppa_jax.linalg import small_matmul, spd_solve

# Published UR10 DH parameters (m, rad).
DH_D = (0.1273, 0.0, 0.0, 0.163941, 0.1157, 0.0922)
DH_A = (0.0, -0.612, -0.5723, 0.0, 0.0, 0.0)
DH_ALPHA = (jnp.pi / 2, 0.0, 0.0, jnp.pi / 2, -jnp.pi / 2, 0.0)
# Tool point (grasp centre) along the flange z axis; matches site "tool" in assets/scene.xml.
TOOL_OFFSET = 0.125


def _dh(theta, d, a, alpha):
    ct, st, ca, sa = jnp.cos(theta), jnp.sin(theta), jnp.cos(alpha), jnp.sin(alpha)
    return jnp.array(
        [
            [ct, -st * ca, st * sa, a * ct],
            [st, ct * ca, -ct * sa, a * st],
            [0.0, sa, ca, d],
            [0.0, 0.0, 0.0, 1.0],
        ]
    )


def flange_pose(q: jax.Array) -> jax.Array:
    """(6,) DH joint angles -> (4, 4) flange pose in the robot base frame."""
    pose = jnp.eye(4, dtype=q.dtype)
    for i in range(6):
        pose = small_matmul(pose, _dh(q[i], DH_D[i], DH_A[i], DH_ALPHA[i]).astype(q.dtype))
    return pose


def tool_pose(q: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(6,) joint angles -> tool-point position (3,) and tool rotation (3, 3) (columns x, y, z)."""
    flange = flange_pose(q)
    rotation = flange[:3, :3]
    return flange[:3, 3] + TOOL_OFFSET * rotation[:, 2], rotation


def tool_rotation(theta: jax.Array) -> jax.Array:
    """Gripper orientation for wrist angle θ (§7.2): palm normal (tool z) horizontal at azimuth θ,
    finger spread (tool y) vertical, closing direction (tool x) horizontal."""
    z = jnp.stack([jnp.cos(theta), jnp.sin(theta), jnp.zeros_like(theta)])
    y = jnp.array([0.0, 0.0, 1.0], dtype=z.dtype)
    x = jnp.cross(y, z)
    return jnp.stack([x, y, z], axis=1)


class IKResult(NamedTuple):
    q: jax.Array                 # (6,) joint angles
    position_error: jax.Array    # () m
    rotation_error: jax.Array    # () rad
    reachable: jax.Array         # () bool


def _frames(q):
    """Joint axes z_{i-1}, joint origins p_{i-1} (i = 1..6), tool position and rotation in one FK pass."""
    pose = jnp.eye(4, dtype=q.dtype)
    axes, origins = [], []
    for i in range(6):
        axes.append(pose[:3, 2])
        origins.append(pose[:3, 3])
        pose = small_matmul(pose, _dh(q[i], DH_D[i], DH_A[i], DH_ALPHA[i]).astype(q.dtype))
    rotation = pose[:3, :3]
    return jnp.stack(axes), jnp.stack(origins), pose[:3, 3] + TOOL_OFFSET * rotation[:, 2], rotation


def _pose_error(p, r, position, rotation):
    # Orientation error as a small rotation vector (½ Σ r_i × r_i^target): exact direction, |.| ≈ sin angle.
    rot_err = 0.5 * (jnp.cross(r[:, 0], rotation[:, 0]) + jnp.cross(r[:, 1], rotation[:, 1])
                     + jnp.cross(r[:, 2], rotation[:, 2]))
    return jnp.concatenate([position - p, rot_err])


def solve_ik(q_seed: jax.Array, position: jax.Array, rotation: jax.Array, iterations: int = 15,
             damping: float = 1e-2, tolerance: float = 1e-3) -> IKResult:
    """Damped-least-squares IK for one tool pose, started from ``q_seed`` (continuity with the seed).

    Uses the geometric Jacobian (z_{i-1} × (p − p_{i-1}); z_{i-1}) of one FK pass per iteration.
    """

    def body(q, _):
        axes, origins, p, r = _frames(q)
        err = _pose_error(p, r, position, rotation)
        jac = jnp.concatenate([jnp.cross(axes, p - origins).T, axes.T], axis=0)   # (6, 6)
        lam = damping * (1.0 + 10.0 * jnp.linalg.norm(err))
        step = small_matmul(jac.T, spd_solve(small_matmul(jac, jac.T) + lam**2 * jnp.eye(6, dtype=q.dtype), err))
        norm = jnp.linalg.norm(step)
        step = step * jnp.minimum(1.0, 0.5 / (norm + 1e-12))   # trust region: ≤ 0.5 rad per iteration
        return q + step, None

    q, _ = jax.lax.scan(body, q_seed, None, length=iterations, unroll=min(5, iterations))
    _, _, p, r = _frames(q)
    err = _pose_error(p, r, position, rotation)
    pos_err = jnp.linalg.norm(err[:3])
    rot_err = jnp.arcsin(jnp.clip(jnp.linalg.norm(err[3:]), 0.0, 1.0))
    # Wrap to (−π, π] relative to the seed so that the joint-space spline takes the short way round.
    q = q_seed + jnp.mod(q - q_seed + jnp.pi, 2 * jnp.pi) - jnp.pi
    ok = (pos_err < tolerance) & (rot_err < 10 * tolerance) & jnp.all(jnp.isfinite(q))
    return IKResult(q, pos_err, rot_err, ok)
