import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.worlds.robot import DEFAULT
from lppa_jax.worlds.robot import action as A


def test_sample_actions_follow_section_7_2():
    a = A.sample_actions(jax.random.key(0), 2000)
    assert a.shape == (2000, 5) and a.dtype == jnp.float32
    p = np.asarray(A.approach_position(a))
    c = np.asarray(DEFAULT.object_center)
    np.testing.assert_allclose(np.linalg.norm(p[:, :2] - c[:2], axis=1), DEFAULT.approach_radius, atol=1e-5)
    assert p[:, 2].min() >= DEFAULT.approach_band_bottom - 1e-6
    assert p[:, 2].max() <= DEFAULT.approach_band_bottom + DEFAULT.approach_band_height + 1e-6
    assert np.abs(np.asarray(a[:, 3])).max() <= np.pi and 0 <= float(a[:, 4].min()) and float(a[:, 4].max()) <= 5
    # Uniform azimuth: each quadrant holds about a quarter.
    az = np.arctan2(p[:, 1] - c[1], p[:, 0] - c[0])
    counts = np.histogram(az, bins=4, range=(-np.pi, np.pi))[0]
    assert counts.min() > 400
    assert bool(jnp.all(A.in_action_space(a)))


def test_sampling_is_pure_and_vmappable():
    keys = jax.random.split(jax.random.key(1), 3)
    batched = jax.jit(jax.vmap(lambda k: A.sample_actions(k, 4)))(keys)
    for i in range(3):
        np.testing.assert_allclose(np.asarray(batched[i]), np.asarray(A.sample_actions(keys[i], 4)), atol=1e-6)


def test_task_waypoints_mirror_and_raise():
    a = A.sample_actions(jax.random.key(2), 8)
    w = jax.jit(jax.vmap(A.task_waypoints))(a)
    assert w.shape == (8, 3, 3)
    np.testing.assert_allclose(np.asarray(w[:, 0] + w[:, 2]) / 2,
                               np.asarray(w[:, 1]) + [0, 0, DEFAULT.final_rise / 2], atol=1e-6)


def test_action_features_represent_theta_on_the_circle():
    a = jnp.asarray([[0.1, 0.2, 0.0, jnp.pi, 1.0], [0.1, 0.2, 0.0, -jnp.pi, 1.0]])
    f = A.action_features(a)
    assert f.shape == (2, A.FEATURE_DIM)
    np.testing.assert_allclose(np.asarray(f[0]), np.asarray(f[1]), atol=1e-6)


def test_in_action_space_is_the_same_check_in_numpy_and_under_jit_and_vmap():
    a = np.asarray(A.sample_actions(jax.random.key(3), 64))
    bad = a.copy()
    bad[0, 0] *= 1.5            # off the approach cylinder
    bad[1, 2] -= 0.2            # above the height band
    bad[2, 3] = 4.0             # wrist angle out of (−π, π]
    bad[3, 4] = 5.5             # aperture above 5
    host = A.in_action_space(bad, xp=np)
    assert isinstance(host, np.ndarray) and host.tolist() == [False] * 4 + [True] * 60
    jitted = jax.jit(jax.vmap(A.in_action_space))(jnp.asarray(bad))
    np.testing.assert_array_equal(np.asarray(jitted), host)
