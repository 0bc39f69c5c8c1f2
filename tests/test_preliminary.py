"""Tests of lppa_jax.preliminary (thesis ch. 5) and experiments.preliminary, at tiny sizes on CPU."""


import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax.preliminary import networks as nets
from lppa_jax.preliminary import posture as post
from lppa_jax.preliminary import trajectories as traj

TINY = traj.TrajectoryConfig(n_trajectories=12, n_points=20, window=5)


# ---------------------------------------------------------------------------------------------- trajectories


def test_trajectories_shapes_endpoints_and_jit():
    data = jax.jit(traj.generate_trajectories, static_argnums=1)(jax.random.key(0), TINY)
    assert data.points.shape == (12, 20, 2)
    np.testing.assert_allclose(data.points[:, 0], data.start, atol=1e-6)
    np.testing.assert_allclose(data.points[:, -1], data.target, atol=1e-6)
    assert np.all(np.linalg.norm(data.target - data.start, axis=-1) >= TINY.min_chord - 1e-6)
    assert set(np.asarray(data.posture).tolist()) == {traj.GRASP, traj.PUSH}
    assert int(data.posture.sum()) == 6  # balanced
    assert not np.isnan(np.asarray(data.points)).any()


def test_trajectory_is_a_parabola_in_the_chord_frame():
    start, target = jnp.array([0.1, 0.2]), jnp.array([0.8, 0.5])
    points = traj.parabola(start, target, jnp.array(1.2), 50)
    chord = target - start
    u = (points - start) @ chord / (chord @ chord)
    v = (points - start) @ jnp.array([-chord[1], chord[0]]) / (chord @ chord)
    coefficients = np.polyfit(np.asarray(u), np.asarray(v), 2)
    np.testing.assert_allclose(coefficients, [1.2, -1.2, 0.0], atol=1e-4)
    np.testing.assert_allclose(np.diff(u), 1 / 49, atol=1e-5)  # equally spaced along the chord


def test_vmapped_sampling_equals_python_loop():
    keys = jax.random.split(jax.random.key(1), 3)
    batch, _ = jax.vmap(traj.sample_trajectory, in_axes=(0, None))(keys, TINY)
    for i, k in enumerate(keys):
        np.testing.assert_allclose(batch[i], traj.sample_trajectory(k, TINY)[0], atol=1e-6)


def test_sliding_windows():
    points = jnp.arange(40.0).reshape(20, 2)
    windows, following = jax.jit(traj.sliding_windows, static_argnums=1)(points, 5)
    assert windows.shape == (15, 5, 2) and following.shape == (15, 2)
    np.testing.assert_array_equal(windows[3], points[3:8])
    np.testing.assert_array_equal(following[3], points[8])
    assert traj.TrajectoryConfig().windows_per_trajectory == 40  # the thesis's "40 new trajectories"
    batch = jax.vmap(traj.sliding_windows, in_axes=(0, None))(jnp.stack([points, points + 1]), 5)[0]
    assert batch.shape == (2, 15, 5, 2)


def test_train_test_split_is_80_20_disjoint_and_covering():
    train, test = traj.train_test_split(jax.random.key(0), 2000, 0.8)
    assert len(train) == 1600 and len(test) == 400
    assert len(np.intersect1d(train, test)) == 0
    np.testing.assert_array_equal(np.sort(np.concatenate([train, test])), np.arange(2000))


def test_config_errors_name_the_field():
    with pytest.raises(ValueError, match="window"):
        traj.TrajectoryConfig(window=50)
    with pytest.raises(ValueError, match="train_fraction"):
        traj.TrajectoryConfig(train_fraction=1.0)
    with pytest.raises(ValueError, match="label_std"):
        nets.NetworkConfig(label_std=((0.1, -1.0),))
    with pytest.raises(ValueError, match="ae_batch_size"):
        post.PostureConfig(n_train_per_class=2, ae_batch_size=50)


# ---------------------------------------------------------------------------------------------- posture

SMALL = post.PostureConfig(n_train_per_class=10, n_test_per_class=4, ae_epochs=2, ae_batch_size=10)


def _nearest_centroid_accuracy(images, labels):
    flat = images.reshape(len(images), -1)
    centroids = np.stack([flat[labels == c].mean(0) for c in (0, 1)])
    guess = np.argmin(((flat[:, None] - centroids[None]) ** 2).sum(-1), axis=1)
    return (guess == labels).mean()


def test_mujoco_renders_two_distinguishable_posture_sets():
    try:
        images = post.render_posture_images(jax.random.key(0), SMALL, backend="mujoco")
    except Exception as error:  # no GL context on this machine
        pytest.skip(f"MuJoCo offscreen rendering unavailable here ({type(error).__name__}: {error})")
    assert images.source == "mujoco"
    assert images.images.shape == (28, 28, 28, 3) and images.images.dtype == np.float32
    assert 0.0 <= images.images.min() and images.images.max() <= 1.0
    assert images.is_test.sum() == 8 and (images.labels == traj.GRASP).sum() == 14
    # images vary within a class (viewpoint, lighting) ...
    assert images.images[images.labels == 0].std(0).mean() > 0.01
    # ... and the classes differ: a nearest-centroid rule on pixels tells them apart
    assert _nearest_centroid_accuracy(images.images, images.labels) >= 0.8


def test_procedural_substitute_jit_vmap_and_distinguishable():
    keys = jax.random.split(jax.random.key(0), 16)
    labels = jnp.arange(16) % 2
    batch = jax.jit(jax.vmap(post.procedural_image, in_axes=(0, 0, None)), static_argnums=2)(keys, labels, 28)
    assert batch.shape == (16, 28, 28, 3) and not np.isnan(np.asarray(batch)).any()
    np.testing.assert_allclose(batch[3], post.procedural_image(keys[3], labels[3], 28), atol=1e-5)
    assert _nearest_centroid_accuracy(np.asarray(batch), np.asarray(labels)) >= 0.8


def test_autoencoder_shapes_and_training_lowers_loss():
    images = jax.random.uniform(jax.random.key(0), (20, 28, 28, 3))
    params, losses = post.train_autoencoder(jax.random.key(1), images, SMALL)
    assert losses.shape == (2,) and bool(losses[-1] < losses[0])
    graphdef = post.autoencoder_graphdef(SMALL)
    codes = jax.jit(post.encode, static_argnums=1)(params, graphdef, images)
    assert codes.shape == (20, 32)
    assert not np.isnan(np.asarray(codes)).any()


def test_tsne_and_separation_scores():
    rng = np.random.default_rng(0)
    codes = np.concatenate([rng.normal(0, 1, (20, 32)), rng.normal(6, 1, (20, 32))])
    labels = np.repeat([0, 1], 20)
    embedding = post.tsne_embed(codes, seed=0, perplexity=5.0, max_iter=250)
    assert embedding.shape == (40, 2)
    scores = post.separation_scores(embedding, labels)
    assert scores["knn_accuracy"] > 0.95 and scores["silhouette"] > 0.3
    standardized = post.standardize(embedding)
    np.testing.assert_allclose(standardized.std(0), 1.0, atol=1e-4)


# ---------------------------------------------------------------------------------------------- networks


def test_default_variance_schedule_follows_fig_5_3():
    std = np.asarray(nets.NetworkConfig().label_std)
    assert std.shape == (4, 2)
    assert nets.check_schedule(std)
    # grasp decreases every stage to 0; push is constant for networks 1-3 and lower in network 4
    assert np.all(np.diff(std[:, 0]) < 0) and std[-1, 0] == 0.0
    assert np.all(std[:3, 1] == std[0, 1]) and std[3, 1] < std[0, 1]
    assert not nets.check_schedule([[0.2, 0.2], [0.2, 0.1], [0.1, 0.1], [0.0, 0.0]])


def test_noisy_targets_zero_variance_is_the_parent_end_point():
    targets = jax.random.uniform(jax.random.key(0), (2000, 2))
    posture = jnp.arange(2000) % 2
    labels = nets.noisy_targets(jax.random.key(1), targets, posture, jnp.array([0.0, 0.1]))
    np.testing.assert_array_equal(labels[posture == 0], targets[posture == 0])
    spread = np.asarray(labels - targets)[np.asarray(posture) == 1].std()
    assert abs(spread - 0.1) < 0.01


def test_window_features_and_posture():
    windows = jnp.stack([jnp.linspace(0, 1, 50)[:10], jnp.zeros(10)], -1)[None]
    features = nets.window_features(windows, 50)
    assert features.shape == (1, 10, 6)
    np.testing.assert_allclose(features[0, :, 2], 1.0, atol=1e-5)  # a unit-length reach has velocity 1
    np.testing.assert_allclose(features[0, :, 4:], 0.0, atol=1e-3)  # a straight reach has no acceleration
    bent = traj.parabola(jnp.array([0.0, 0.0]), jnp.array([1.0, 0.0]), jnp.array(0.8), 50)[None, :10]
    np.testing.assert_allclose(nets.window_features(bent, 50)[0, :, 5], 0.8, atol=1e-3)  # a * chord normal
    with_p = nets.with_posture(features, jnp.array([[0.5, -0.5]]))
    assert with_p.shape == (1, 10, 8)
    np.testing.assert_array_equal(with_p[0, :, 6:], jnp.tile(jnp.array([0.5, -0.5]), (10, 1)))


def test_lstm_trainer_jit_vmap_over_stages_and_learning():
    config = nets.NetworkConfig(hidden=8, epochs=3, batch_size=16)
    trainer = nets.make_trainer(6, config)
    features = jax.random.normal(jax.random.key(0), (64, 10, 6))
    last = jax.random.uniform(jax.random.key(1), (64, 2))
    labels = jnp.stack([last + 0.1, last - 0.1])  # two "stages"
    keys = jax.random.split(jax.random.key(2), 2)
    train = jax.jit(jax.vmap(nets.train, in_axes=(0, None, None, None, 0, None)), static_argnums=(1, 5))
    params, losses = train(keys, trainer, features, last, labels, 3)
    assert losses.shape == (2, 3) and bool(jnp.all(losses[:, -1] < losses[:, 0]))
    predictions = jax.vmap(trainer.predict, in_axes=(0, None, None))(params, features, last)
    assert predictions.shape == (2, 64, 2) and not np.isnan(np.asarray(predictions)).any()
    # the vmapped batch equals one network trained alone with the same key
    alone, _ = jax.jit(nets.train, static_argnums=(1, 5))(keys[1], trainer, features, last, labels[1], 3)
    np.testing.assert_allclose(predictions[1], trainer.predict(alone, features, last), atol=1e-4)


def test_errors_sign_convention_and_margin():
    errors = jnp.array([0.01, 0.03, 0.2, 0.4])
    posture = jnp.array([0, 0, 1, 1])
    mean = nets.error_per_posture(errors, posture)
    np.testing.assert_allclose(mean, [0.02, 0.3], atol=1e-6)
    np.testing.assert_allclose(nets.signed_error(mean), [-0.02, -0.3], atol=1e-6)
    np.testing.assert_array_equal(nets.looks_correct(mean, 0.06), [True, False])
    np.testing.assert_allclose(nets.distance(jnp.array([[3.0, 4.0]]), jnp.zeros((1, 2))), [5.0])


# ---------------------------------------------------------------------------------------------- experiment


def test_experiment_rejects_bad_arguments(capsys):
    from experiments import preliminary

    with pytest.raises(SystemExit):
        preliminary.parse_args(["--seed", "-1"])
    assert "--seed must be >= 0" in capsys.readouterr().err


def test_quick_experiment_end_to_end(tmp_path):
    from experiments import preliminary

    out = tmp_path / "out"
    assert preliminary.main(["--quick", "--out", str(out)]) == 0
    expected = ["report.md", "metrics.json", "fig5_2_posture_images.png", "fig5_3_schedule.png", "fig5_4_tsne.png",
                "fig5_5b_errors.png", "fig5_6_predictions.png", "target_error_by_window.png"]
    for name in expected:
        assert (out / name).stat().st_size > 0, name
    report = (out / "report.md").read_text()
    assert "| thesis claim | ours | verdict |" in report and report.count("reproduced") >= 6
