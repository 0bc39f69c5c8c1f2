import jax
import numpy as np

from lppa_jax.worlds import toy
from lppa_jax.labels import Category
from lppa_jax.outcome import categorize
from lppa_jax.worlds.robot.action import sample_actions


def test_shapes_categories_and_determinism():
    actions = sample_actions(jax.random.key(0), 2000)
    execute = jax.jit(toy.execute)
    out = execute(jax.random.key(1), actions)
    assert out.effect.shape == (2000, 6) and out.hand.shape == (2000, 60, 3)
    cat = np.asarray(categorize(out))
    frac = np.bincount(cat, minlength=4) / len(cat)
    assert 0.2 < frac[Category.GRASP] < 0.4 and frac[Category.PUSH] > 0.55 and frac[Category.MISS] < 0.05 and frac[Category.INVALID] < 0.03
    valid = np.asarray(out.valid)
    assert np.all(np.isfinite(np.asarray(out.effect)[valid])) and np.all(np.isfinite(np.asarray(out.hand)[valid]))
    assert np.all(np.isnan(np.asarray(out.effect)[~valid]))
    again = execute(jax.random.key(1), actions)
    np.testing.assert_array_equal(np.asarray(again.effect), np.asarray(out.effect))


def test_host_world_matches_pure_calls():
    key = jax.random.key(3)
    host = toy.host_world(key)
    actions = np.asarray(sample_actions(jax.random.key(0), 8))
    for i in (0, 1, 7):                       # the call index is an argument: any order, nothing counted
        got = host.execute(i, actions)
        want = jax.jit(toy.execute)(jax.random.fold_in(key, i), actions)
        np.testing.assert_array_equal(got.effect, np.asarray(want.effect))
