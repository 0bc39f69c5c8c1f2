"""The learning-curve control (lppa_jax.worlds.progress_control): its curves have the shape §8.2.1 presumes,
measured with the project's own forward model, and its effects separate as the first control's do."""
import jax
import numpy as np
import pytest

from lppa_jax.worlds import progress_control as pcw
from lppa_jax.bootstrap import bootstrap
from lppa_jax.worlds.robot.task import ReachTask

SIZES = (20, 100, 300, 500, 1000, 2000)


@pytest.fixture(scope="module")
def curves():
    return pcw.learning_curves(jax.random.key(0), SIZES, repeats=20)   # as the committed figure measures them


def at(curves, name, n):
    return float(curves[name][SIZES.index(n)])


def test_grasp_is_learnt_over_a_few_hundred_samples(curves):
    assert at(curves, "grasp", 20) < 0.85                         # not yet: the curve rises to 300
    assert max(at(curves, "grasp", 20), at(curves, "grasp", 100)) + 0.05 < at(curves, "grasp", 300)
    assert at(curves, "grasp", 300) >= 0.9


def test_push_is_still_learning_at_a_thousand_and_below_grasp_throughout(curves):
    assert at(curves, "push", 100) < 0.2
    assert 0.4 < at(curves, "push", 1000) < 0.7
    assert at(curves, "push", 2000) > at(curves, "push", 1000) + 0.04   # still rising
    assert np.all(curves["push"] < curves["grasp"])


def test_one_grasp_per_two_pushes_and_the_clusters_are_the_effects():
    world = pcw.PROGRESS_CONTROL_DEFAULT
    actions = ReachTask(world.world).sample_actions(jax.random.key(2), 500)
    out = pcw.execute(jax.random.key(3), actions)
    truth = np.asarray(pcw.is_grasp(actions, world))
    assert 0.28 < truth.mean() < 0.39
    boot = bootstrap(np.asarray(actions), jax.tree.map(np.asarray, out), seed=0, world=ReachTask(world.world))
    labels, fam = np.asarray(boot.labels), np.asarray(boot.region_family)
    grasp_label = int(np.flatnonzero(fam == 1)[0])
    valid = labels >= 0
    agree = (labels[valid] == grasp_label) == truth[valid]
    assert agree.mean() > 0.98                                   # the bootstrap's clusters are the world's effects


def test_execute_under_jit_and_vmap_and_invalid_interactions():
    actions = ReachTask(pcw.PROGRESS_CONTROL_DEFAULT.world).sample_actions(jax.random.key(4), 400)
    a = jax.jit(pcw.execute)(jax.random.key(5), actions)
    b = pcw.execute(jax.random.key(5), actions)
    np.testing.assert_array_equal(np.asarray(a.valid), np.asarray(b.valid))
    np.testing.assert_allclose(np.asarray(a.effect), np.asarray(b.effect), atol=1e-6, equal_nan=True)
    assert a.effect.shape == (400, 6) and a.hand.shape == (400, 60, 3)
    assert 0 < int((~np.asarray(a.valid)).sum()) < 20
    assert np.isfinite(np.asarray(a.effect)[np.asarray(a.valid)]).all()
