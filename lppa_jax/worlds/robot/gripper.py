"""The 3-finger gripper's pre-shape: aperture ϑ as a fingertip opening (§7.1–7.2).

The thesis calls ϑ "the gripper aperture width", over a range that "fully opens and closes the fingers"
in basic mode.  So ϑ is mapped linearly to the *fingertip opening* — the gap between the inner surfaces of
the single finger's tip and the pair's tips, measured along the closing direction — over the Robotiq
3-Finger datasheet stroke of 155 mm: ϑ = 0 opens the tips 155 mm apart, ϑ = 5 brings them together.
In free space an underactuated finger closes as a straight finger turning at its base (the proximal
phalanx leads; the others only curl once something stops it), so the pre-shape is a straight finger whose
proximal angle gives that opening, in closed form.  The reflex (``FINGER_CLOSED``) then wraps the
fingers: the middle and distal phalanges go on closing after the proximal one is stopped.

The geometry below is the MJCF's (assets/scene.xml); tests check it against the compiled model's
forward kinematics.
"""
from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.worlds.robot.action import APERTURE_MAX

STROKE_M = 0.155                       # Robotiq 3-Finger datasheet: fingertip opening 0–155 mm
FINGER_BASE_X = 0.055                  # m: the single finger at +x, the pair at −x (gripper frame)
PHALANX_LENGTHS = (0.057, 0.038, 0.030)  # m: proximal, middle, distal (capsule axis lengths)
PHALANX_RADIUS = 0.011                 # m
FINGER_LENGTH = sum(PHALANX_LENGTHS)


def proximal_angle_for_opening(opening):
    """Proximal joint angle (rad, + closes) of a straight finger whose tip gap is ``opening`` (m).

    Tips at x = ±(FINGER_BASE_X − L sin q); gap = 2 (FINGER_BASE_X − L sin q) − 2 r.  Works for numpy
    and jax arrays alike."""
    xp = jnp if isinstance(opening, jax.Array) else np
    s = (2 * FINGER_BASE_X - 2 * PHALANX_RADIUS - opening) / (2 * FINGER_LENGTH)
    return xp.arcsin(xp.clip(s, -1.0, 1.0))


_Q_OPEN = float(proximal_angle_for_opening(np.float64(STROKE_M)))
# Joint order per finger: proximal, middle, distal; fingers a (single), b, c (pair).
FINGER_OPEN = (_Q_OPEN, 0.0, 0.0)      # ϑ = 0: tips 155 mm apart
FINGER_CLOSED = (1.25, 1.5, 1.0)       # the reflex's target: a full wrap (each joint stops at contact)
N_FINGER_JOINTS = 9


def fingertip_opening(q_finger) -> float:
    """Tip gap (m) of the single finger vs the pair for per-finger joint angles (3,), numpy."""
    angles = np.cumsum(np.asarray(q_finger, np.float64))
    reach = float(np.sum(np.asarray(PHALANX_LENGTHS) * np.sin(angles)))
    return 2 * (FINGER_BASE_X - reach) - 2 * PHALANX_RADIUS


def opening_for_aperture(aperture: jax.Array) -> jax.Array:
    """ϑ ∈ [0, 5] → fingertip opening (m), linear over the datasheet stroke."""
    return STROKE_M * (1.0 - jnp.clip(aperture / APERTURE_MAX, 0.0, 1.0))


def finger_targets(aperture: jax.Array) -> jax.Array:
    """(9,) pre-shape joint targets for aperture ϑ: straight fingers, tips ``opening_for_aperture`` apart."""
    q = proximal_angle_for_opening(jnp.asarray(opening_for_aperture(aperture)))
    zero = jnp.zeros_like(q)
    return jnp.tile(jnp.stack([q, zero, zero]), 3)


assert math.isclose(fingertip_opening(FINGER_OPEN), STROKE_M, abs_tol=1e-9)
