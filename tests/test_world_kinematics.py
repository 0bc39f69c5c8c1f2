"""Forward kinematics of the MJCF vs the published UR10 DH chain; IK residuals and unreachable flags."""
import jax
import jax.numpy as jnp
import mujoco
import numpy as np

from lppa_jax.worlds.robot import DEFAULT, kinematics
from lppa_jax.worlds.robot.scene import build_scene
from lppa_jax.worlds.robot.trajectory import HOME_Q, HOME_TOOL_POSITION


def test_mjcf_forward_kinematics_matches_dh():
    scene = build_scene(DEFAULT)
    m = scene.model
    d = mujoco.MjData(m)
    rng = np.random.default_rng(0)
    for q in rng.uniform(-np.pi, np.pi, (20, 6)):
        d.qpos[scene.arm_qpos] = q
        mujoco.mj_kinematics(m, d)
        p, r = kinematics.tool_pose(jnp.asarray(q, jnp.float32))
        np.testing.assert_allclose(np.asarray(p), d.site_xpos[scene.tool_site], atol=1e-5)
        np.testing.assert_allclose(np.asarray(r), d.site_xmat[scene.tool_site].reshape(3, 3), atol=1e-5)
        flange = np.asarray(kinematics.flange_pose(jnp.asarray(q, jnp.float32)))
        np.testing.assert_allclose(flange[:3, 3], d.xpos[m.body("gripper").id], atol=1e-5)


def test_dh_zero_configuration_is_the_published_one():
    # At q = 0 the UR10 flange sits at x = a2 + a3, y = −(d4 + d6), z = d1 − d5.
    flange = np.asarray(kinematics.flange_pose(jnp.zeros(6)))
    np.testing.assert_allclose(flange[:3, 3], [-0.612 - 0.5723, -(0.163941 + 0.0922), 0.1273 - 0.1157], atol=1e-6)


def test_home_pose():
    p, r = kinematics.tool_pose(jnp.asarray(HOME_Q))
    np.testing.assert_allclose(np.asarray(p), HOME_TOOL_POSITION, atol=1e-3)
    np.testing.assert_allclose(np.asarray(r), np.asarray(kinematics.tool_rotation(jnp.float32(0.0))), atol=1e-3)


def test_ik_reaches_reachable_targets_under_jit_and_vmap():
    rng = np.random.default_rng(1)
    q_true = jnp.asarray(np.asarray(HOME_Q) + rng.uniform(-0.4, 0.4, (16, 6)), jnp.float32)
    pos, rot = jax.vmap(kinematics.tool_pose)(q_true)
    solve = jax.jit(jax.vmap(lambda p, r: kinematics.solve_ik(jnp.asarray(HOME_Q, jnp.float32), p, r, 30)))
    res = solve(pos, rot)
    assert res.q.shape == (16, 6)
    assert bool(jnp.all(res.reachable))
    assert float(jnp.max(res.position_error)) < 1e-3
    p2, _ = jax.vmap(kinematics.tool_pose)(res.q)
    assert float(jnp.max(jnp.linalg.norm(p2 - pos, axis=-1))) < 1e-3


def test_ik_flags_unreachable_targets():
    rot = kinematics.tool_rotation(jnp.float32(0.0))
    for target in ([3.0, 0.0, 0.1], [0.35, 0.0, 0.07]):   # far out of reach; inside the wrist-offset hole
        res = kinematics.solve_ik(jnp.asarray(HOME_Q, jnp.float32), jnp.asarray(target), rot, 30)
        assert not bool(res.reachable)
        assert float(res.position_error) > 1e-3
