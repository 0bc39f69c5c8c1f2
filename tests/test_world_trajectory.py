import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax.worlds.robot import DEFAULT, kinematics, trajectory
from lppa_jax.worlds.robot.action import sample_actions, task_waypoints


def test_spline_passes_through_the_knots_and_is_c1():
    knots = jnp.asarray(np.random.default_rng(0).normal(size=(4, 6)), jnp.float32)
    path = trajectory.bezier_spline(knots, (20, 20, 20))
    assert path.shape == (60, 6)
    for wp, k in ((19, 1), (39, 2), (59, 3)):
        np.testing.assert_allclose(np.asarray(path[wp]), np.asarray(knots[k]), atol=1e-5)
    # C¹: the step sizes either side of each interior knot match (to second order).
    fine = trajectory.bezier_spline(knots, (2000, 2000, 2000))
    for j in (1999, 3999):
        before, after = fine[j] - fine[j - 1], fine[j + 1] - fine[j]
        np.testing.assert_allclose(np.asarray(before), np.asarray(after), atol=2e-4)
    # Starts at rest at home: the first step is tiny compared with the mean step.
    assert float(jnp.linalg.norm(fine[0] - knots[0])) < 0.01 * float(jnp.linalg.norm(knots[1] - knots[0]))


def test_plan_reaches_the_task_waypoints():
    a = sample_actions(jax.random.key(0), 16)
    plans = jax.jit(jax.vmap(lambda x: trajectory.plan_reach(x, DEFAULT)))(a)
    assert plans.arm.shape == (16, 60, 6) and plans.fingers.shape == (16, 9)
    ok = np.asarray(plans.reachable)
    assert ok.mean() > 0.8
    targets = np.asarray(jax.vmap(lambda x: task_waypoints(x, DEFAULT))(a))
    for wp, j in ((19, 0), (39, 1), (59, 2)):
        p = np.asarray(jax.vmap(lambda q: kinematics.tool_pose(q)[0])(plans.arm[:, wp]))
        err = np.linalg.norm(p - targets[:, j], axis=-1)
        assert err[ok].max() < 1e-3
    assert np.asarray(plans.ik_error)[ok].max() < 1e-3


def test_finger_preshape_spans_open_to_tips_together():
    from lppa_jax.worlds.robot import gripper

    np.testing.assert_allclose(np.asarray(trajectory.finger_targets(jnp.float32(0.0))),
                               np.tile(trajectory.FINGER_OPEN, 3), atol=1e-6)
    shut = np.asarray(trajectory.finger_targets(jnp.float32(5.0)))[:3]
    assert gripper.fingertip_opening(shut) == pytest.approx(0.0, abs=1e-6)   # ϑ = 5: the tips meet
    mid = np.asarray(jax.jit(jax.vmap(trajectory.finger_targets))(jnp.linspace(0, 5, 11)))
    assert np.all(np.diff(mid, axis=0) >= -1e-7)   # monotone closing
    # The reflex's wrap closes every joint further than any pre-shape.
    assert np.all(np.tile(trajectory.FINGER_CLOSED, 3) >= mid.max(axis=0))
