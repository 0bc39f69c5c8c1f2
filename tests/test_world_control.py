"""The control law is one piece of code run by both engines: check it on numpy and jax alike."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax.worlds.robot import DEFAULT, control


def _run(xp, touches):
    arm = xp.asarray(np.arange(60 * 6, dtype=np.float32).reshape(60, 6))
    pre = xp.asarray(np.full(9, 0.3, dtype=np.float32))
    state = control.initial_period_state(xp, np.float32)
    targets, records = [], []
    for i, (g, r) in enumerate(touches):
        state, target, rec = control.period_control(xp, i, state, arm, pre, xp.asarray(g), xp.asarray(r), control.control_params(DEFAULT))
        targets.append(np.asarray(target))
        records.append(int(rec))
    return state, np.stack(targets), records


def test_reflex_pause_then_resume_identical_in_numpy_and_jax():
    n = DEFAULT.n_periods
    touches = [(i >= 10, i >= 8) for i in range(n)]
    s_np, t_np, r_np = _run(np, touches)
    s_j, t_j, r_j = _run(jnp, touches)
    np.testing.assert_array_equal(t_np, t_j)
    assert r_np == r_j
    assert int(s_np.contact_time) == 8 and bool(s_np.reflex)
    pause = DEFAULT.reflex_pause_periods
    # Waypoints 0..9 commanded in periods 0..9; the arm then holds waypoint 9 through the pause.
    assert r_np[:10] == list(range(10))
    assert r_np[10:10 + pause] == [-1] * pause
    np.testing.assert_array_equal(t_np[10:10 + pause], np.repeat(t_np[9:10], pause, axis=0))
    assert r_np[10 + pause] == 10
    assert sorted(r for r in r_np if r >= 0) == list(range(60))   # every waypoint recorded exactly once
    # Fingers: the reflex closes them at a bounded rate.
    closed = np.tile(control.FINGER_CLOSED, 3)
    np.testing.assert_allclose(np.asarray(s_np.fingers), closed, atol=1e-6)


def test_reflex_after_the_last_waypoint_holds_the_last_one_in_numpy_and_jax():
    """A cylinder rolling into the fingers during the settle phase fires the reflex after waypoint 59: the
    arm then holds the final waypoint (an index past the trajectory once crashed the numpy engine)."""
    n = DEFAULT.n_periods
    late = 70
    assert late < n
    touches = [(i >= late, i >= late) for i in range(n)]
    s_np, t_np, r_np = _run(np, touches)
    s_j, t_j, r_j = _run(jnp, touches)
    np.testing.assert_array_equal(t_np, t_j)
    assert r_np == r_j and bool(s_np.reflex)
    np.testing.assert_array_equal(t_np[late:], np.repeat(t_np[59:60], n - late, axis=0))
    assert sorted(r for r in r_np if r >= 0) == list(range(60))


def test_period_control_jits():
    arm = jnp.zeros((60, 6))
    pre = jnp.zeros(9)
    f = jax.jit(lambda i, s, g, r: control.period_control(jnp, i, s, arm, pre, g, r, control.control_params(DEFAULT)))
    s = control.initial_period_state(jnp, jnp.float32)
    s, t, rec = f(0, s, jnp.asarray(False), jnp.asarray(False))
    s, t, rec = f(1, s, jnp.asarray(True), jnp.asarray(True))
    assert t.shape == (6,) and int(rec) == -1 and bool(s.reflex)


@pytest.mark.parametrize("xp", [np, jnp])
def test_rotation_vector_and_effect(xp):
    angle = 0.7
    q = xp.asarray([[np.cos(angle / 2), 0.0, np.sin(angle / 2), 0.0]])
    np.testing.assert_allclose(np.asarray(control.rotation_vector(xp, q)), [[0.0, angle, 0.0]], atol=1e-6)
    q0 = xp.asarray([0.65, 0.0, 0.06, 1.0, 0.0, 0.0, 0.0])
    q1 = xp.asarray([[0.70, 0.1, 0.035, np.cos(np.pi / 4), np.sin(np.pi / 4), 0.0, 0.0]])
    eff = np.asarray(control.object_effect(xp, q0, q1))
    np.testing.assert_allclose(eff, [[0.05, 0.1, -0.025, np.pi / 2, 0.0, 0.0]], atol=1e-6)
    assert np.asarray(control.rotation_vector(xp, xp.asarray([[1.0, 0, 0, 0]]))).tolist() == [[0.0, 0.0, 0.0]]
