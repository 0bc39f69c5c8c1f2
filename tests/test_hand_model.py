"""Tests of the hand forward model (lppa_jax/hand_model.py, thesis §6.2.2 / §8.3) — tiny sizes, CPU."""
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax import hand_model as hm

TINY = hm.HandModelConfig(hidden_size=16, steps=20, batch_size=8)


def bezier_reaches(key, n, noise_m=0.001):
    """Random smooth reaches shaped like §7.1: home -> approach P (on a 0.3 m ring around the object,
    5–10 cm above the table) -> object centre -> P mirrored through the centre and raised 15 cm.  A C¹
    chain of three cubic Bezier segments (Catmull–Rom tangents) through the four points, 20 samples
    per segment (60 in all), plus 1 mm noise.  The last 40 points turn sharply at P, so a
    constant-velocity extrapolation is poor while the future is a smooth function of the first 20."""
    k_az, k_h, k_noise = jax.random.split(key, 3)
    obj = jnp.array([0.6, 0.0, 0.1])
    home = jnp.array([0.2, -0.3, 0.6])
    az = jax.random.uniform(k_az, (n,), minval=-jnp.pi, maxval=jnp.pi)
    height = jax.random.uniform(k_h, (n,), minval=0.05, maxval=0.10)
    ring = jnp.stack([jnp.cos(az), jnp.sin(az), jnp.zeros_like(az)], -1) * 0.3
    approach = obj + ring + jnp.stack([0 * az, 0 * az, height - 0.1], -1)
    final = obj - ring + jnp.array([0.0, 0.0, 0.15])
    pts = jnp.stack([jnp.broadcast_to(home, approach.shape), approach,
                     jnp.broadcast_to(obj, approach.shape), final], 1)               # (n, 4, 3)
    tang = jnp.concatenate([pts[:, 1:2] - pts[:, :1], (pts[:, 2:] - pts[:, :-2]) / 2,
                            pts[:, 3:] - pts[:, 2:3]], 1)
    segments = []
    for i in range(3):
        s = (jnp.linspace(0, 1, 21)[:-1] if i < 2 else jnp.linspace(0, 1, 20))[None, :, None]
        b0, b3 = pts[:, i, None], pts[:, i + 1, None]
        b1, b2 = b0 + tang[:, i, None] / 3, b3 - tang[:, i + 1, None] / 3
        segments.append((1 - s) ** 3 * b0 + 3 * (1 - s) ** 2 * s * b1 + 3 * (1 - s) * s ** 2 * b2
                        + s ** 3 * b3)
    traj = jnp.concatenate(segments, 1)
    return traj + noise_m * jax.random.normal(k_noise, traj.shape)


def tree_allclose(a, b, **kw):
    return all(jax.tree_util.tree_leaves(jax.tree_util.tree_map(
        lambda x, y: bool(np.allclose(np.asarray(x), np.asarray(y), **kw)), a, b)))


# --------------------------------------------------------------------------------------------- config

@pytest.mark.parametrize("field, value", [("hidden_size", 0), ("learning_rate", -1.0),
                                          ("steps", 0), ("batch_size", 2.5),
                                          ("retrain_interval", 0), ("min_scale_m", 0.0),
                                          ("warm_start", 1)])
def test_config_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"HandModelConfig.{field}"):
        hm.HandModelConfig(**{field: value})


# ------------------------------------------------------------------------------------ shapes and jit

def test_shapes_jit_and_no_nan():
    params = hm.init_params(jax.random.key(0), TINY, 3)
    assert params["scale"].shape == (3,) and params["centre"].shape == (3, 3)
    traj = bezier_reaches(jax.random.key(1), 3 * 10).reshape(3, 10, 60, 3)
    mask = jnp.ones((3, 10), bool)
    params = hm.train(params, jax.random.key(2), traj, mask, TINY)
    pred = hm.predict(params, traj[:, :, :20])
    assert pred.shape == (3, 10, 40, 3)
    err = hm.trajectory_error(params, traj, mask)
    assert err.shape == (3,)
    assert np.isfinite(np.asarray(pred)).all() and np.isfinite(np.asarray(err)).all()
    # one model, any leading shape
    single = jax.tree_util.tree_map(lambda x: x[0], params)
    assert hm.predict(single, traj[0, :4, :20]).shape == (4, 40, 3)
    assert hm.predict(single, traj[0, 0, :20]).shape == (40, 3)
    # two model axes (runs, slots)
    p2 = hm.init_params(jax.random.key(3), TINY, (2, 3))
    assert p2["scale"].shape == (2, 3)
    assert hm.predict(p2, jnp.zeros((2, 3, 5, 20, 3))).shape == (2, 3, 5, 40, 3)


def test_no_recompilation_on_second_call():
    params = hm.init_params(jax.random.key(0), TINY, 2)
    traj = bezier_reaches(jax.random.key(1), 2 * 8).reshape(2, 8, 60, 3)
    mask = jnp.ones((2, 8), bool)
    p1 = hm.train(params, jax.random.key(2), traj, mask, TINY)
    hm.trajectory_error(p1, traj, mask)
    n_train, n_err = hm.train._cache_size(), hm.trajectory_error._cache_size()
    p2 = hm.train(p1, jax.random.key(3), traj * 1.1, mask.at[0, 0].set(False), TINY)
    hm.trajectory_error(p2, traj * 0.9, mask)
    assert hm.train._cache_size() == n_train
    assert hm.trajectory_error._cache_size() == n_err


# ------------------------------------------------------------------------------------------- learning

def test_learns_synthetic_reaches_and_beats_constant_velocity():
    config = hm.HandModelConfig(hidden_size=32, steps=300, batch_size=32)
    train_set = bezier_reaches(jax.random.key(0), 128)
    test_set = bezier_reaches(jax.random.key(1), 128)
    ones = jnp.ones((1, 128), bool)
    params = hm.init_params(jax.random.key(2), config, 1)
    untrained = float(hm.trajectory_error(params, test_set[None], ones)[0])
    params = hm.train(params, jax.random.key(3), train_set[None], ones, config)
    err = float(hm.trajectory_error(params, test_set[None], ones)[0])
    cv = float(hm.constant_velocity_error(test_set, ones[0]))
    print(f"held-out error {err * 100:.2f} cm, constant velocity {cv * 100:.2f} cm, "
          f"untrained {untrained * 100:.2f} cm")
    assert err < 0.03            # a few cm on reaches that span ~1 m
    assert err < 0.1 * cv
    assert err < 0.2 * untrained


def test_constant_velocity_baseline_is_exact_on_straight_lines():
    t = jnp.arange(60.0)[:, None]
    line = jnp.array([0.1, -0.2, 0.3]) + 0.01 * t * jnp.array([1.0, 2.0, -0.5])
    pred = hm.constant_velocity_baseline(line[:20])
    np.testing.assert_allclose(pred, line[20:], atol=1e-6)
    assert float(hm.constant_velocity_error(line[None], jnp.ones(1, bool))) < 1e-6


# ---------------------------------------------------------------------------- vmap == loop, masking

def test_vmapped_training_equals_one_by_one():
    m, n = 3, 12
    params = hm.init_params(jax.random.key(0), TINY, m)
    traj = bezier_reaches(jax.random.key(1), m * n).reshape(m, n, 60, 3)
    mask = jnp.arange(n)[None, :] < jnp.array([12, 7, 3])[:, None]
    key = jax.random.key(2)
    stacked = hm.train(params, key, traj, mask, TINY)
    keys = jax.random.split(key, m)
    for i in range(m):
        p_i = jax.tree_util.tree_map(lambda x: x[i], params)
        one = jax.jit(hm.train_single, static_argnames="config")(p_i, keys[i], traj[i], mask[i],
                                                                  config=TINY)
        s_i = jax.tree_util.tree_map(lambda x: x[i], stacked)
        assert tree_allclose(one, s_i, rtol=1e-4, atol=1e-5), f"model {i} differs"
        np.testing.assert_allclose(hm.predict(one, traj[i, :, :20]),
                                   hm.predict(s_i, traj[i, :, :20]), atol=1e-5)
    # the init is stacked the same way
    one_init = hm.init_single(jax.random.split(jax.random.key(0), m)[1], TINY)
    assert tree_allclose(one_init, jax.tree_util.tree_map(lambda x: x[1], params), atol=0)


def test_shared_buffer_equals_per_model_copies():
    m, n = 2, 10
    params = hm.init_params(jax.random.key(0), TINY, m)
    buffer = bezier_reaches(jax.random.key(1), n)
    owner = jnp.arange(n) % m
    mask = owner[None, :] == jnp.arange(m)[:, None]
    shared = hm.train(params, jax.random.key(2), buffer, mask, TINY)
    copies = hm.train(params, jax.random.key(2), jnp.broadcast_to(buffer, (m, n, 60, 3)), mask, TINY)
    assert tree_allclose(shared, copies, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(hm.trajectory_error(shared, buffer, mask),
                               hm.trajectory_error(copies, jnp.broadcast_to(buffer, (m, n, 60, 3)), mask),
                               rtol=1e-5)


def test_masked_out_samples_do_not_influence_training():
    n = 16
    params = hm.init_params(jax.random.key(0), TINY, 1)
    traj = bezier_reaches(jax.random.key(1), n)[None]
    mask = (jnp.arange(n) % 3 != 0)[None]
    garbage_a = jnp.where(mask[..., None, None], traj, jnp.nan)
    garbage_b = jnp.where(mask[..., None, None], traj, 1e3 * jax.random.normal(jax.random.key(9), traj.shape))
    pa = hm.train(params, jax.random.key(2), garbage_a, mask, TINY)
    pb = hm.train(params, jax.random.key(2), garbage_b, mask, TINY)
    assert all(np.isfinite(np.asarray(x)).all() for x in jax.tree_util.tree_leaves(pa))
    assert tree_allclose(pa, pb, rtol=0, atol=0)
    # the error ignores them too
    np.testing.assert_allclose(hm.trajectory_error(pa, garbage_a, mask),
                               hm.trajectory_error(pa, garbage_b, mask), rtol=1e-6)


def test_empty_mask_keeps_network_and_gives_nan_error():
    params = hm.init_params(jax.random.key(0), TINY, 2)
    traj = bezier_reaches(jax.random.key(1), 8)
    mask = jnp.array([[True] * 8, [False] * 8])
    out = hm.train(params, jax.random.key(2), traj, mask, TINY)
    untouched = jax.tree_util.tree_map(lambda x: x[1], out["net"])
    assert tree_allclose(untouched, jax.tree_util.tree_map(lambda x: x[1], params["net"]), atol=0)
    assert float(out["scale"][1]) == 1.0
    err = np.asarray(hm.trajectory_error(out, traj, mask))
    assert np.isfinite(err[0]) and np.isnan(err[1])


# ------------------------------------------------------------------------------ sweep interface

def test_retrain_times():
    np.testing.assert_array_equal(hm.retrain_times(500, 3000, 250), np.arange(500, 3001, 250))
    np.testing.assert_array_equal(hm.retrain_times(10, 45, 20), [10, 30, 45])
    with pytest.raises(ValueError):
        hm.retrain_times(600, 500, 250)


def test_retrain_and_evaluate_matches_manual_computation():
    runs, slots, n, t = 2, 3, 12, 9
    params = hm.init_params(jax.random.key(0), TINY, (runs, slots))
    buffers = bezier_reaches(jax.random.key(1), runs * n).reshape(runs, n, 60, 3)
    owner = jax.random.randint(jax.random.key(2), (runs, n), 0, slots)
    owned = owner[:, None, :] == jnp.arange(slots)[None, :, None]          # (R, M, N)
    test = bezier_reaches(jax.random.key(3), t)
    test_slot = jax.random.randint(jax.random.key(4), (runs, t), 0, slots)
    test_family = jnp.arange(t) % 2                                          # shared labels
    test_mask = jnp.ones(t, bool).at[0].set(False)
    key = jax.random.key(5)
    new, err = hm.retrain_and_evaluate(params, key, buffers, owned, test, test_slot, test_family,
                                       test_mask, TINY)
    assert err.shape == (runs, 2) and new["scale"].shape == (runs, slots)
    # manual: fresh init + train, then per test point the assigned slot's error
    key_init, key_train = jax.random.split(key)
    manual = hm.train(hm.init_params(key_init, TINY, (runs, slots)), key_train, buffers, owned, TINY)
    assert tree_allclose(new, manual, rtol=1e-5, atol=1e-6)
    for r in range(runs):
        per_point = np.array([float(hm.trajectory_error(
            jax.tree_util.tree_map(lambda x: x[r, int(test_slot[r, i])], new), test[i][None],
            jnp.ones(1, bool))) for i in range(t)])
        for f in range(2):
            sel = (np.asarray(test_family) == f) & np.asarray(test_mask)
            np.testing.assert_allclose(float(err[r, f]), per_point[sel].mean(), rtol=1e-4)
    # warm start continues from the given parameters
    warm = hm.HandModelConfig(hidden_size=16, steps=20, batch_size=8, warm_start=True)
    new_w, _ = hm.retrain_and_evaluate(new, key, buffers, owned, test, test_slot, test_family,
                                       test_mask, warm)
    assert tree_allclose(new_w, hm.train(new, key_train, buffers, owned, warm), rtol=1e-5, atol=1e-6)


def test_family_errors_nan_when_family_absent():
    out = hm.family_errors(jnp.array([1.0, 3.0, 5.0]), jnp.array([0, 0, 0]), jnp.ones(3, bool))
    assert float(out[0]) == 3.0 and np.isnan(float(out[1]))


def test_hand_error_summary_and_plot(tmp_path):
    from lppa_jax.plots.hand import plot_hand_error
    t = [500, 750, 1000]
    grasp = np.array([[0.05, 0.03, 0.02], [0.07, 0.04, np.nan]])
    push = np.array([[0.09, 0.07, 0.05], [0.10, 0.08, 0.06]])
    summary = hm.hand_error_summary(t, grasp, push)
    for k in ("t", "grasp", "push", "per_seed_grasp", "per_seed_push"):
        assert k in summary
    assert summary["t"] == t and len(summary["grasp"]) == 3
    np.testing.assert_allclose(summary["grasp"], [0.06, 0.035, 0.02])
    assert summary["per_seed_grasp"][1][2] is None
    json.dumps(summary, allow_nan=False)   # strict JSON
    path = tmp_path / "hand_error.png"
    plot_hand_error(summary, path)
    assert path.stat().st_size > 1000
    with pytest.raises(ValueError):
        hm.hand_error_summary(t, grasp, push[:, :2])


def test_orbax_round_trip(tmp_path):
    import orbax.checkpoint as ocp
    params = hm.init_params(jax.random.key(0), TINY, (2, 2))
    traj = bezier_reaches(jax.random.key(1), 8)
    params = hm.train(params, jax.random.key(2), traj, jnp.ones((2, 2, 8), bool), TINY)
    state = {"hand_params": params, "t": jnp.asarray(750)}
    checkpointer = ocp.StandardCheckpointer()
    checkpointer.save(tmp_path / "ckpt", state)
    checkpointer.wait_until_finished()
    abstract = jax.tree_util.tree_map(ocp.utils.to_shape_dtype_struct, state)
    restored = checkpointer.restore(tmp_path / "ckpt", abstract)
    assert jax.tree_util.tree_structure(restored) == jax.tree_util.tree_structure(state)
    assert tree_allclose(restored, state, rtol=0, atol=0)
    np.testing.assert_array_equal(hm.predict(restored["hand_params"], jnp.broadcast_to(traj[:2, :20], (2, 2, 2, 20, 3))),
                                  hm.predict(params, jnp.broadcast_to(traj[:2, :20], (2, 2, 2, 20, 3))))
