"""The learner core over a world that is not the robot (``lppa_jax.task``): a 4-D action, 5-feature, 3-D effect
analytic world with two regimes, bootstrapped into a 3-D latent space, through bootstrap → init → ask / tell
under jit, scan and vmap (tiny sizes); every shape follows the task's.  And the robot's task is the default,
calling the functions it always did (the run itself is pinned bit for bit by tests/test_driver_fingerprint.py).
"""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax import bootstrap, effects, evaluation, learner, task
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.worlds.robot import effect as reach_effect
from lppa_jax import forward_model as fm
from lppa_jax.labels import Category, Family
from lppa_jax.outcome import GRASP_LIFT_M, Outcome, categorize
from lppa_jax.peers.alpgmm import AlpGmmParams
from lppa_jax.protocols import typed_outcome
from lppa_jax.regions import to_latent
from lppa_jax.peers.hooks import ALPGMM, RIAC
from lppa_jax.learner.strategies import THESIS
from lppa_jax.worlds.robot import action as reach
from lppa_jax.worlds.robot.config import DEFAULT

A, F, E, L = 4, 5, 3, 3      # action, feature, effect and latent dimensions
N_BOOT, STEPS = 120, 60


@dataclasses.dataclass(frozen=True)
class Plane(task.Task):
    """Actions in [−1, 1]⁴; features (a, a₀ a₁); effect (2-D position part, 1 rotation-like component), whose
    last component lifts by ≈ 1 where a₀ ≥ 0 (family 1)."""

    family_threshold = 0.5
    effect_size = E

    def sample_actions(self, key, n):
        return jax.random.uniform(key, (n, A), minval=-1.0)

    def action_features(self, actions):
        a = jnp.asarray(actions, jnp.float32)
        return jnp.concatenate([a, a[..., :1] * a[..., 1:2]], axis=-1)

    def units(self):
        return effects.EffectUnits(position=0.05, tilt=0.1, n_rotation=1)

    def family_score(self, e):
        return e[:, 2]


PLANE = Plane()


def world(key, a):
    up = a[:, :1] >= 0
    lifted = jnp.stack([a[:, 1] + a[:, 2], 0.5 * a[:, 3], 1.0 + 0.2 * a[:, 1]], axis=-1)
    slid = jnp.stack([a[:, 1] - a[:, 3], a[:, 2], jnp.zeros_like(a[:, 0])], axis=-1)
    noise = 0.01 * jax.random.normal(key, (a.shape[0], E))
    return Outcome(effect=jnp.where(up, lifted, slid) + noise, valid=jnp.ones(a.shape[0], bool))


CONFIG = learner.LearnerConfig(memory_size=N_BOOT + STEPS, max_regions=8, capacity=128, gamma_len=40,
                               sample_attempts=64, world=PLANE)
PARAMS = learner.LearnerParams(min_child=10, split_threshold=30)


def make_boot(seed):
    first = PLANE.sample_actions(jax.random.key(seed), N_BOOT)
    return bootstrap.bootstrap(first, world(jax.random.key(100 + seed), first), seed=seed, world=PLANE, latent_dims=L)


@pytest.fixture(scope="module")
def states():
    return [learner.init(jax.random.key(s), CONFIG, make_boot(s), PARAMS) for s in (0, 1)]


def step(state, key):
    key_ask, key_world = jax.random.split(key)
    action, region = learner.ask(key_ask, state)
    outcome = jax.tree.map(lambda x: x[0], world(key_world, action[None]))
    return learner.tell(state, action, region, outcome), (action, region)


def test_shapes_follow_the_task(states):
    assert task.dims(PLANE) == (A, F, E)
    b = make_boot(0)
    assert not b.degenerate and sorted(b.region_family) == [Family.PUSH, Family.GRASP]
    assert b.actions.shape == (N_BOOT, A) and b.effects.shape == (N_BOOT, E)
    assert b.matrix.shape == (F, L) and b.offset.shape == (L,) and b.lo.shape == (2, L)
    assert np.all(b.categories == Category.PUSH)               # the default rule: every valid one is clustered
    s = states[0]
    m = CONFIG.memory_size
    assert s.memory.actions.shape == (m, A) and s.memory.latent.shape == (m, L) and s.memory.effect.shape == (m, E)
    assert s.scaler.mean.shape == (F,) and s.regions.lo.shape == (CONFIG.max_regions, L)
    assert learner.region_model(s, jnp.int32(0)).weights.shape == (F + 1, E)
    assert learner.predict(s, jnp.zeros(A), jnp.int32(0)).shape == (E,)
    assert float(s.params.pos_tol) == pytest.approx(0.05) and float(s.params.tilt_tol) == pytest.approx(0.1)
    with pytest.raises(ValueError, match="latent_dims"):
        bootstrap.bootstrap(b.actions, world(jax.random.key(0), b.actions), world=PLANE, latent_dims=F + 1)


def test_ask_tell_jitted_equals_one_scan(states):
    keys = jax.random.split(jax.random.key(7), STEPS)
    one = jax.jit(step)
    s = states[0]
    for k in keys:
        s, (action, region) = one(s, k)
        assert action.shape == (A,) and region.shape == ()
    scanned, (actions, regions) = jax.jit(lambda s0, ks: jax.lax.scan(step, s0, ks))(states[0], keys)
    assert actions.shape == (STEPS, A)
    assert int(s.t) == int(scanned.t) == CONFIG.memory_size and int(s.n_dropped) == 0
    np.testing.assert_array_equal(s.memory.region, scanned.memory.region)
    np.testing.assert_allclose(s.memory.actions, scanned.memory.actions, atol=1e-5)
    assert int(scanned.splits.n) >= 1 and int(scanned.regions.leaf.sum()) >= 3           # the split path ran
    assert np.all(np.asarray(scanned.splits.dim)[: int(scanned.splits.n)] < L)
    assert np.all(np.isfinite(np.asarray(scanned.memory.latent))) and np.asarray(scanned.memory.scored).sum() == STEPS
    test = evaluation.make_test_set(jax.random.key(9), 50, lambda a: world(jax.random.key(10), a), PLANE)
    assert test.actions.shape == (50, A) and np.isfinite(float(jax.jit(evaluation.test_error)(scanned, test)))


def test_vmapped_runs_equal_each_run(states):
    batch = jax.tree.map(lambda *x: jnp.stack(x), *states)
    keys = jax.random.split(jax.random.key(3), 2)
    actions, regions = jax.jit(learner.ask_runs)(keys, batch)
    assert actions.shape == (2, A) and regions.shape == (2,)
    outcomes = jax.vmap(lambda k, a: jax.tree.map(lambda x: x[0], world(k, a[None])))(keys, actions)
    told = jax.jit(learner.tell_runs)(batch, actions, regions, outcomes)
    for r, s in enumerate(states):
        a, g = jax.jit(learner.ask)(keys[r], s)
        np.testing.assert_allclose(a, actions[r], atol=1e-6)
        assert int(g) == int(regions[r])
        single = jax.jit(learner.tell)(s, actions[r], regions[r], jax.tree.map(lambda x: x[r], outcomes))
        np.testing.assert_array_equal(single.memory.correct, told.memory.correct[r])
        assert int(single.t) == int(told.t[r]) == N_BOOT + 1


def test_an_outcome_of_effect_and_valid_only(states):
    out = typed_outcome(world(jax.random.key(0), jnp.zeros((2, A))))
    assert out.hand is None and out.contact is None and out.contact_time is None and out.lifted is None
    s = jax.jit(learner.tell)(states[0], jnp.zeros(A), jnp.int32(0), jax.tree.map(lambda x: x[0], out))
    assert int(s.t) == N_BOOT + 1 and bool(s.memory.valid[N_BOOT])


def test_peers_run_on_the_task():
    config = dataclasses.replace(CONFIG, strategies=THESIS + (RIAC, ALPGMM))
    s = learner.init(jax.random.key(0), config, make_boot(0),
                     dataclasses.replace(PARAMS, strategy=config.index("alpgmm")),
                     {"alpgmm": AlpGmmParams(fit_window=20)})
    assert s.strategy_state["alpgmm"].history.params.shape[-1] == F                     # ALP-GMM's parameter space: the features
    run = jax.jit(lambda s0, ks: jax.lax.scan(step, s0, ks))
    out, (actions, _) = run(s, jax.random.split(jax.random.key(1), 25))
    assert actions.shape == (25, A) and int(out.strategy_state["alpgmm"].n_fits) >= 1
    assert np.all(np.isfinite(np.asarray(out.memory.error)))


def test_the_robot_is_one_task_the_learner_is_given():
    """The learner knows no world: a config without one is refused, and a ``WorldConfig`` is no task; the robot's
    reach calls the robot's own functions (same values, bit for bit); the sweep's default is that reach, so
    what the learner did before is what it does now (tests/test_driver_fingerprint.py)."""
    from lppa_jax.config_error import ConfigError
    from lppa_jax.driver.config import ExperimentConfig
    from lppa_jax.worlds.robot.task import ReachTask

    with pytest.raises(ConfigError, match="world=None is not set"):
        learner.LearnerConfig().validate()
    assert learner.LearnerConfig(world=REACH).task == ReachTask(DEFAULT) == REACH == task.as_task(REACH)
    assert ExperimentConfig().learner.task == REACH
    assert task.as_task(PLANE) is PLANE
    with pytest.raises(TypeError, match="Task"):
        task.as_task("robot")
    with pytest.raises(TypeError, match="ReachTask"):
        task.as_task(DEFAULT)
    key = jax.random.key(0)
    actions = reach.sample_actions(key, 16, DEFAULT)
    np.testing.assert_array_equal(REACH.sample_actions(key, 16), actions)
    np.testing.assert_array_equal(REACH.action_features(actions), reach.action_features(actions))
    host = np.asarray(actions)
    th = host[:, 3:4]
    np.testing.assert_array_equal(REACH.bootstrap_features(host), np.concatenate(
        [host[:, :3], np.cos(th), np.sin(th), host[:, 4:5]], axis=1).astype(np.float64))
    effect = jax.random.normal(key, (16, 6))
    np.testing.assert_array_equal(REACH.learner_effect(effect), reach_effect.learner_effect(effect))
    assert REACH.units() == reach_effect.object_units(DEFAULT) == reach_effect.UNITS and reach_effect.UNITS.n_rotation == 3
    assert REACH.family_threshold == GRASP_LIFT_M
    np.testing.assert_array_equal(REACH.family_score(np.asarray(effect)), np.asarray(effect)[:, 2])
    out = Outcome(effect=effect, hand=jnp.zeros((16, 60, 3)), contact=effect[:, 0] > 0,
                  contact_time=jnp.zeros(16, jnp.int32), valid=jnp.ones(16, bool), lifted=effect[:, 2])
    np.testing.assert_array_equal(REACH.categorize(out), categorize(out))
    latent_map = learner.LatentMap(matrix=jnp.ones((6, 2)), offset=jnp.zeros(2))
    np.testing.assert_array_equal(to_latent(latent_map, actions, REACH), to_latent(latent_map, actions, ReachTask(DEFAULT)))
    scaler = fm.FeatureScaler(mean=jnp.zeros(6), std=jnp.ones(6))
    assert fm.design_matrix(actions, scaler, REACH).shape == (16, 7)


def test_the_experiment_driver_runs_any_task_and_resumes_it(tmp_path):
    """``run_experiment`` over the plane world (no hand, no robot fields in its outcomes): three strategies
    × two seeds in one vmapped scan; killed after a checkpoint and resumed, it ends with the arrays of the
    uninterrupted sweep; the checkpoint's shapes and the memory estimate follow the task's dimensions
    (``Task.effect_size``), and a task that declares none is refused in one line when they are needed."""
    from lppa_jax import experiment as ex
    from lppa_jax.driver.build import memory_estimate

    cfg = ex.ExperimentConfig(n_seeds=2, strategies=("lppa", "random", "variance"), n_interactions=N_BOOT + 40,
                              n_bootstrap=N_BOOT, n_test=50, chunk=10, hand=None, checkpoint_every=10,
                              learner=CONFIG, params=PARAMS)
    whole = ex.run_experiment(dataclasses.replace(cfg, checkpoint_every=0), ex.JaxWorld(world))
    assert np.asarray(whole.test_error).shape == (6, 5) and np.isfinite(np.asarray(whole.test_error)).all()

    class Killed(Exception):
        pass

    def kill(done):
        if done >= 20:
            raise Killed

    with pytest.raises(Killed):
        ex.run_experiment(cfg, ex.JaxWorld(world), progress=kill, checkpoint_dir=str(tmp_path))
    resumed = ex.run_experiment(cfg, ex.JaxWorld(world), checkpoint_dir=str(tmp_path), resume=True,
                                report=lambda line: None)
    assert N_BOOT < resumed.resumed_from < cfg.n_interactions
    np.testing.assert_array_equal(np.asarray(resumed.test_error), np.asarray(whole.test_error))
    for a, b in zip(jax.tree.leaves(ex.run_arrays(resumed)), jax.tree.leaves(ex.run_arrays(whole))):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    sizes = memory_estimate(cfg)
    assert sizes["test set and errors"] > 50 * (A + E) * 4

    @dataclasses.dataclass(frozen=True)
    class Undeclared(Plane):
        effect_size = None

    silent = dataclasses.replace(cfg, learner=dataclasses.replace(cfg.learner, world=Undeclared()))
    with pytest.raises(ValueError, match="Undeclared declares no effect_size"):
        memory_estimate(silent)

