import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax import effects, forward_model as fm
from lppa_jax.worlds.robot.effect import UNITS as U
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.worlds.robot.action import action_features, sample_actions


def _scaler(actions):
    f = np.asarray(action_features(actions))
    return fm.FeatureScaler(jnp.asarray(f.mean(0)), jnp.asarray(f.std(0)))


def test_fit_recovers_linear_map_and_ignores_masked_rows():
    actions = sample_actions(jax.random.key(0), 200)
    sc = _scaler(actions)
    x = fm.design_matrix(actions, sc, REACH)
    true_w = jax.random.normal(jax.random.key(1), (7, 6)) * 0.05
    y = x @ true_w
    mask = jnp.arange(200) < 150
    y_bad = jnp.where(mask[:, None], y, jnp.nan)  # masked rows hold NaN
    model = fm.fit(x, y_bad, mask, ridge=1e-6)
    assert np.all(np.isfinite(model.weights))
    np.testing.assert_allclose(model.weights, true_w, atol=1e-3)
    assert bool(jnp.all(effects.is_correct(fm.predict(model, x), y, U.position, U.tilt, U.n_rotation)))


def test_empty_fit_predicts_zero():
    x = jnp.ones((5, 7))
    model = fm.fit(x, jnp.full((5, 6), jnp.nan), jnp.zeros(5))
    np.testing.assert_allclose(fm.predict(model, x), 0.0, atol=1e-6)


def test_jit_vmap():
    actions = sample_actions(jax.random.key(0), 4 * 30).reshape(4, 30, 5)
    sc = _scaler(actions.reshape(-1, 5))
    x = jax.vmap(lambda a: fm.design_matrix(a, sc, REACH))(actions)
    y = jnp.sin(x[..., :6])
    w = jnp.ones((4, 30))
    batched = jax.jit(jax.vmap(fm.fit))(x, y, w, jnp.ones(4))
    for i in range(4):
        np.testing.assert_allclose(batched.weights[i], fm.fit(x[i], y[i], w[i]).weights, atol=1e-5)
