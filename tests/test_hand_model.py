"""Tests of the hand forward model (lppa_jax/hand/model.py, thesis §6.2.2 / §8.3) — tiny sizes, CPU."""
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax.hand import model as hm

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
                                          ("warm_start", 1), ("warm_steps", 0)])
def test_config_validation_names_the_field(field, value):
    with pytest.raises(ValueError, match=f"HandModelConfig.{field}"):
        hm.HandModelConfig(**{field: value})


# ------------------------------------------------------------------------------------ shapes and jit
# Every test below uses the same shapes (M = 3 models, N = 12 buffer entries, TINY config) so that the
# jit cache is shared between tests: compiling the training scan dominates the cost of this file.
M, N = 3, 12


@pytest.fixture(scope="module")
def data():
    params = hm.init_params(jax.random.key(0), TINY, M)
    traj = bezier_reaches(jax.random.key(1), M * N).reshape(M, N, 60, 3)   # per-model buffers
    mask = jnp.arange(N)[None, :] < jnp.array([12, 7, 3])[:, None]          # (M, N)
    trained = hm.train(params, jax.random.key(2), traj, mask, TINY)
    return params, traj, mask, trained


train_single_jit = jax.jit(hm.train_single, static_argnames="config")
init_single_jit = jax.jit(hm.init_single, static_argnames="config")
sample_errors_jit = jax.jit(hm.sample_errors_single)


def test_shapes_jit_and_no_nan(data):
    params, traj, mask, trained = data
    assert params["scale"].shape == (M,) and params["centre"].shape == (M, 3)
    pred = hm.predict(trained, traj[:, :, :20])
    assert pred.shape == (M, N, 40, 3)
    err = hm.trajectory_error(trained, traj, mask)
    assert err.shape == (M,)
    assert np.isfinite(np.asarray(pred)).all() and np.isfinite(np.asarray(err)).all()
    # one model, any leading shape
    single = jax.tree_util.tree_map(lambda x: x[0], trained)
    assert hm.predict(single, traj[0, :4, :20]).shape == (4, 40, 3)
    # two model axes (runs, slots)
    p2 = hm.init_params(jax.random.key(3), TINY, (2, M))
    assert p2["scale"].shape == (2, M)
    assert hm.predict(p2, jnp.zeros((2, M, 5, 20, 3))).shape == (2, M, 5, 40, 3)


def test_no_recompilation_on_second_call(data):
    params, traj, mask, trained = data
    hm.trajectory_error(trained, traj, mask)
    n_train, n_err = hm.train._cache_size(), hm.trajectory_error._cache_size()
    again = hm.train(trained, jax.random.key(3), traj * 1.1, mask.at[0, 0].set(False), TINY)
    hm.trajectory_error(again, traj * 0.9, ~mask)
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

def test_vmapped_training_equals_one_by_one(data):
    params, traj, mask, stacked = data
    keys = jax.random.split(jax.random.key(2), M)
    for i in range(M):
        p_i = jax.tree_util.tree_map(lambda x: x[i], params)
        one = train_single_jit(p_i, keys[i], traj[i], mask[i], config=TINY)
        s_i = jax.tree_util.tree_map(lambda x: x[i], stacked)
        assert tree_allclose(one, s_i, rtol=1e-4, atol=1e-5), f"model {i} differs"
        np.testing.assert_allclose(hm.predict(one, traj[i, :, :20]),
                                   hm.predict(s_i, traj[i, :, :20]), atol=1e-5)
    # the init is stacked the same way
    one_init = init_single_jit(jax.random.split(jax.random.key(0), M)[1], TINY)
    assert tree_allclose(one_init, jax.tree_util.tree_map(lambda x: x[1], params), atol=0)


def test_shared_buffer_equals_per_model_copies(data):
    params, traj, _, _ = data
    buffer = traj[0]                                           # one run's buffer, (N, 60, 3)
    owner = jnp.arange(N) % M
    mask = owner[None, :] == jnp.arange(M)[:, None]             # slot m owns entries n with n % M == m
    shared = hm.train(params, jax.random.key(2), buffer, mask, TINY)
    copies = hm.train(params, jax.random.key(2), jnp.broadcast_to(buffer, (M, N, 60, 3)), mask, TINY)
    assert tree_allclose(shared, copies, rtol=1e-5, atol=1e-6)
    np.testing.assert_allclose(hm.trajectory_error(shared, buffer, mask),
                               hm.trajectory_error(copies, jnp.broadcast_to(buffer, (M, N, 60, 3)),
                                                   mask), rtol=1e-5)


def test_masked_out_samples_do_not_influence_training(data):
    params, traj, mask, trained = data
    garbage_nan = jnp.where(mask[..., None, None], traj, jnp.nan)
    garbage_big = jnp.where(mask[..., None, None], traj,
                            1e3 * jax.random.normal(jax.random.key(9), traj.shape))
    pa = hm.train(params, jax.random.key(2), garbage_nan, mask, TINY)
    pb = hm.train(params, jax.random.key(2), garbage_big, mask, TINY)
    assert all(np.isfinite(np.asarray(x)).all() for x in jax.tree_util.tree_leaves(pa))
    assert tree_allclose(pa, pb, rtol=0, atol=0)
    assert tree_allclose(pa, trained, rtol=0, atol=0)
    # the error ignores them too
    np.testing.assert_allclose(hm.trajectory_error(pa, garbage_nan, mask),
                               hm.trajectory_error(pa, garbage_big, mask), rtol=1e-6)


def test_empty_mask_keeps_network_and_gives_nan_error(data):
    params, traj, _, _ = data
    buffer = traj[0]
    mask = jnp.zeros((M, N), bool).at[0].set(True)
    out = hm.train(params, jax.random.key(2), buffer, mask, TINY)
    untouched = jax.tree_util.tree_map(lambda x: x[1:], out["net"])
    assert tree_allclose(untouched, jax.tree_util.tree_map(lambda x: x[1:], params["net"]), atol=0)
    np.testing.assert_array_equal(out["scale"][1:], 1.0)
    err = np.asarray(hm.trajectory_error(out, buffer, mask))
    assert np.isfinite(err[0]) and np.isnan(err[1:]).all()


# ------------------------------------------------------------------------------ sweep interface

def test_retrain_times():
    np.testing.assert_array_equal(hm.retrain_times(500, 3000, 250), np.arange(500, 3001, 250))
    np.testing.assert_array_equal(hm.retrain_times(10, 45, 20), [10, 30, 45])
    with pytest.raises(ValueError):
        hm.retrain_times(600, 500, 250)


def test_retrain_and_evaluate_matches_manual_computation(data):
    _, traj, _, _ = data
    runs, t = 2, 9
    params = hm.init_params(jax.random.key(0), TINY, (runs, M))
    buffers = traj[:runs]                                                     # (R, N, 60, 3)
    owner = jax.random.randint(jax.random.key(2), (runs, N), 0, M)
    owned = owner[:, None, :] == jnp.arange(M)[None, :, None]                 # (R, M, N)
    test = bezier_reaches(jax.random.key(3), t)
    test_slot = jax.random.randint(jax.random.key(4), (runs, t), 0, M)
    test_family = jnp.arange(t) % 2                    # labels.Family: PUSH 0 / GRASP 1
    test_mask = jnp.ones(t, bool).at[0].set(False)
    key = jax.random.key(5)
    new, err = hm.retrain_and_evaluate(params, key, buffers, owned, test, test_slot, test_family,
                                       test_mask, TINY)
    assert err.shape == (runs, 2) and new["scale"].shape == (runs, M)
    # manual: fresh init + train of each (run, slot) one by one, with the documented keys
    key_init, key_train = jax.random.split(key)
    init_keys = jax.random.split(key_init, runs * M)
    train_keys = jax.random.split(key_train, runs * M)
    for r in range(runs):
        for m in range(M):
            one = train_single_jit(init_single_jit(init_keys[r * M + m], TINY), train_keys[r * M + m],
                                   buffers[r], owned[r, m], config=TINY)
            assert tree_allclose(one, jax.tree_util.tree_map(lambda x: x[r, m], new),
                                 rtol=1e-4, atol=1e-5), (r, m)
        by_slot = np.stack([sample_errors_jit(jax.tree_util.tree_map(lambda x: x[r, m], new), test)
                            for m in range(M)])                                # (M, T)
        per_point = by_slot[np.asarray(test_slot[r]), np.arange(t)]
        for f in range(2):
            sel = (np.asarray(test_family) == f) & np.asarray(test_mask)
            np.testing.assert_allclose(float(err[r, f]), per_point[sel].mean(), rtol=1e-4)


def test_warm_start_config_per_point():
    cold = hm.HandModelConfig(steps=600)
    assert cold.at_point(first=True) is cold and cold.at_point(first=False) is cold
    warm = hm.HandModelConfig(steps=600, warm_start=True, warm_steps=150)
    assert warm.at_point(first=True) == hm.HandModelConfig(steps=600, warm_start=False, warm_steps=150)
    later = warm.at_point(first=False)
    assert later.warm_start and later.steps == 150
    assert hm.HandModelConfig(steps=600, warm_start=True).at_point(first=False).steps == 600


def test_warm_retraining_continues_from_the_previous_models(data):
    """A warm point trains from the given parameters (the same result as ``train`` from them); a cold one
    ignores them (the same result whatever it is given)."""
    _, traj, mask, trained = data
    params = jax.tree_util.tree_map(lambda x: x[None], trained)               # (R=1, M, ...)
    fresh = hm.init_params(jax.random.key(7), TINY, (1, M))
    test = bezier_reaches(jax.random.key(3), 5)
    slot, family, tmask = jnp.zeros(5, jnp.int32), jnp.zeros(5, jnp.int32), jnp.ones(5, bool)
    key = jax.random.key(11)
    warm = hm.HandModelConfig(hidden_size=16, steps=20, batch_size=8, warm_start=True, warm_steps=5)
    cfg = warm.at_point(first=False)
    new, _ = hm.retrain_and_evaluate(params, key, traj[None], mask[None], test, slot, family, tmask, cfg)
    _, key_train = jax.random.split(key)
    assert tree_allclose(new, hm.train(params, key_train, traj[None], mask[None], cfg), rtol=1e-5, atol=1e-6)
    first = warm.at_point(first=True)
    a, _ = hm.retrain_and_evaluate(params, key, traj[None], mask[None], test, slot, family, tmask, first)
    b, _ = hm.retrain_and_evaluate(fresh, key, traj[None], mask[None], test, slot, family, tmask, first)
    assert tree_allclose(a, b, rtol=0, atol=0)


def test_owned_mask_from_region_members():
    members = jnp.array([[-1, -1, 0, 3], [-1, -1, -1, 2], [-1, -1, -1, -1]])
    valid = jnp.array([True, True, True, False, True])
    mask = hm.owned_mask(members, valid)
    expected = np.zeros((3, 5), bool)
    expected[0, 0] = expected[1, 2] = True                   # row 3 is invalid
    np.testing.assert_array_equal(mask, expected)
    np.testing.assert_array_equal(hm.owned_mask(members, valid, jnp.array([False, True, True])),
                                  expected & np.array([False, True, True])[:, None])


def test_family_errors_nan_when_family_absent():
    out = hm.family_errors(jnp.array([1.0, 3.0, 5.0]), jnp.array([0, 0, 0]), jnp.ones(3, bool))
    assert float(out[0]) == 3.0 and np.isnan(float(out[1]))


def test_hand_error_summary_and_plot(tmp_path):
    from lppa_jax.results.plots.hand import plot_hand_error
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
    plot_hand_error(summary, path, "a test · no machine · no date")
    assert path.stat().st_size > 1000
    with pytest.raises(ValueError):
        hm.hand_error_summary(t, grasp, push[:, :2])


def test_orbax_round_trip(tmp_path, data):
    import orbax.checkpoint as ocp
    _, traj, _, params = data
    state = {"hand_params": params, "t": jnp.asarray(750)}
    checkpointer = ocp.StandardCheckpointer()
    checkpointer.save(tmp_path / "ckpt", state)
    checkpointer.wait_until_finished()
    abstract = jax.tree_util.tree_map(ocp.utils.to_shape_dtype_struct, state)
    restored = checkpointer.restore(tmp_path / "ckpt", abstract)
    assert jax.tree_util.tree_structure(restored) == jax.tree_util.tree_structure(state)
    assert tree_allclose(restored, state, rtol=0, atol=0)
    np.testing.assert_array_equal(hm.predict(restored["hand_params"], traj[:, :, :20]),
                                  hm.predict(params, traj[:, :, :20]))
