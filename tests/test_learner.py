import jax
import jax.numpy as jnp
import numpy as np
import pytest

from learner_fixtures import CONFIG, N_BOOT, ask, execute, one, state, tell
from lppa_jax import effects, learner
from lppa_jax.worlds.robot import effect as reach_effect
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.regions import in_box, sample_in_box, to_latent


def _keyless(s):
    return s.replace(key=jax.random.key_data(s.key))


def _equal(a, b):
    la, lb = jax.tree.leaves(_keyless(a)), jax.tree.leaves(_keyless(b))
    return all(np.array_equal(np.asarray(x), np.asarray(y), equal_nan=np.asarray(x).dtype.kind == 'f')
               for x, y in zip(la, lb))


def _steps(s, n, key):
    for t in range(n):
        k_p, k_w = jax.random.split(jax.random.fold_in(key, t))
        a, r = ask(k_p, s)
        s = tell(s, a, r, one(execute(k_w, a[None])))
    return s


def test_ask_samples_inside_its_region_and_tell_records():
    s = state()
    a, r = ask(jax.random.key(5), s)
    assert a.shape == (5,) and r.dtype == jnp.int32 and bool(s.regions.leaf[r])
    assert bool(in_box(to_latent(s.latent_map, a, REACH), s.regions.lo[r], s.regions.hi[r]))
    out = one(execute(jax.random.key(6), a[None]))
    s2 = tell(s, a, r, out)
    assert int(s2.t) == N_BOOT + 1 and int(s2.memory.region[N_BOOT]) == int(r)
    assert int(s2.regions.gamma[r, -1]) == N_BOOT and int(s2.regions.members[r, -1]) == N_BOOT
    # γ is predict-before-execute: the prediction of the state before the outcome
    pred = np.asarray(learner.predict(s, a, r))
    seen = np.asarray(reach_effect.learner_effect(out.effect))
    ok = np.linalg.norm(pred[:3] - seen[:3]) < reach_effect.UNITS.position and \
        np.linalg.norm(pred[3:] - seen[3:]) < reach_effect.UNITS.tilt
    assert bool(s2.memory.correct[N_BOOT]) == bool(ok)
    np.testing.assert_allclose(s2.params.pos_tol, reach_effect.UNITS.position)   # the object-size rule
    np.testing.assert_allclose(s2.params.tilt_tol, reach_effect.UNITS.tilt)


def test_invalid_outcomes_are_counted_never_learned():
    s = state()
    a, r = ask(jax.random.key(1), s)
    out = one(execute(jax.random.key(2), a[None]))
    bad = out.replace(valid=jnp.asarray(False), effect=jnp.full(6, jnp.nan))
    s2 = tell(s, a, r, bad)
    assert int(s2.n_invalid) == 1 and int(s2.t) == N_BOOT + 1
    np.testing.assert_array_equal(s2.regions.members, s.regions.members)
    np.testing.assert_array_equal(s2.regions.gamma, s.regions.gamma)
    assert np.all(np.isfinite(np.asarray(s2.memory.effect)))


def test_loop_runs_splits_and_stays_finite():
    s = _steps(state(), 100, jax.random.key(9))
    assert int(s.splits.n) >= 1
    assert int(s.regions.leaf.sum()) == 2 + int(s.splits.n) or int(s.regions.leaf.sum()) == 1 + int(s.splits.n)
    for leaf in np.flatnonzero(np.asarray(s.regions.leaf)):
        g = np.asarray(s.regions.gamma[leaf])
        g = g[g >= 0]
        assert np.all(np.diff(g) > 0)  # time-ordered γ histories, also after inheritance
    assert np.all(np.isfinite(np.asarray(learner.region_lp(s))))


def test_vmap_over_seeds_equals_python_loop():
    seeds = [0, 1]
    states = [state(s, strategy=s) for s in seeds]
    keys = jax.random.split(jax.random.key(3), 2)
    batched = jax.tree.map(lambda *x: jnp.stack(x), *states)
    a_b, r_b = jax.jit(learner.ask_runs)(keys, batched)
    outs = execute(jax.random.key(4), a_b)
    new_b = jax.jit(jax.vmap(learner.tell))(batched, a_b, r_b, outs)
    # tell_runs (one batch-level cond around the vmapped split) is vmap(tell) (a per-run cond, a select)
    assert _equal(jax.jit(learner.tell_runs)(batched, a_b, r_b, outs), new_b)
    for i in seeds:
        a, r = ask(keys[i], states[i])
        np.testing.assert_array_equal(a, a_b[i])
        assert int(r) == int(r_b[i])
        new = tell(states[i], a, r, one(outs, i))
        assert _equal(new, jax.tree.map(lambda x: x[i], new_b))


def test_scan_equals_step_by_step_and_no_recompilation():
    s0 = state()
    key = jax.random.key(11)

    def body(s, t):
        k_p, k_w = jax.random.split(jax.random.fold_in(key, t))
        a, r = learner.ask(k_p, s)
        return learner.tell(s, a, r, one(execute(k_w, a[None]))), r

    scanned, _ = jax.jit(lambda s: jax.lax.scan(body, s, jnp.arange(12)))(s0)
    stepped = _steps(s0, 12, key)
    assert _equal(scanned, stepped)
    n_ask, n_tell = ask._cache_size(), tell._cache_size()
    _steps(stepped, 2, jax.random.key(12))
    assert ask._cache_size() == n_ask and tell._cache_size() == n_tell


def test_params_validation_names_the_field():
    with pytest.raises(ValueError, match="split_threshold"):
        learner.LearnerParams(split_threshold=10_000).validate(CONFIG)
    with pytest.raises(ValueError, match="epsilon"):
        learner.LearnerParams(epsilon=2.0).validate(CONFIG)


def _sampled_in(region: int, n: int):
    """scan body factory: n valid interactions sampled from ``region``, told with ``record`` (no split);
    returns each step's split request."""
    def run(s, key):
        def body(s, t):
            k_a, k_w = jax.random.split(jax.random.fold_in(key, t))
            a, _ = sample_in_box(k_a, s.regions.lo[region], s.regions.hi[region], s.latent_map, s.config.task,
                                 s.config.sample_attempts)
            out = one(execute(k_w, a[None]))
            out = out.replace(valid=jnp.asarray(True), effect=jnp.nan_to_num(out.effect))
            return learner.record(s, a, jnp.asarray(region, jnp.int32), out)
        return jax.lax.scan(body, s, jnp.arange(n))
    return run


def test_split_count_is_interactions_sampled_from_the_region_jit_and_vmap():
    """§6.4: a region splits when more than the threshold interactions were *sampled from it*; the
    bootstrap members it was made with never count (the push region owns more than the threshold)."""
    states = [state(0), state(1)]
    thr = int(states[0].params.split_threshold)
    for s in states:
        assert int(s.regions.n_owned[0]) > thr and int(s.regions.n_sampled[0]) == 0
    run = _sampled_in(0, thr + 1)
    keys = jax.random.split(jax.random.key(21), 2)
    batched = jax.tree.map(lambda *x: jnp.stack(x), *states)
    after, need = jax.jit(jax.vmap(run))(batched, keys)
    expected = np.arange(1, thr + 2) > thr                     # only the (threshold + 1)-th sample asks
    np.testing.assert_array_equal(np.asarray(need), np.stack([expected, expected]))
    np.testing.assert_array_equal(np.asarray(after.regions.n_sampled[:, 0]), thr + 1)
    single, need0 = jax.jit(run)(states[0], keys[0])
    np.testing.assert_array_equal(np.asarray(need0), np.asarray(need[0]))
    for x, y in zip(jax.tree.leaves(_keyless(single)), jax.tree.leaves(_keyless(jax.tree.map(lambda x: x[0], after)))):
        np.testing.assert_allclose(np.asarray(x), np.asarray(y), atol=1e-6)   # the toy world's vmap rounds


def test_children_start_their_own_count():
    s = state(0)
    thr = int(s.params.split_threshold)
    s, _ = jax.jit(_sampled_in(0, thr))(s, jax.random.key(5))
    a, _ = sample_in_box(jax.random.key(7), s.regions.lo[0], s.regions.hi[0], s.latent_map, s.config.task,
                         s.config.sample_attempts)
    out = one(execute(jax.random.key(8), a[None])).replace(valid=jnp.asarray(True))
    out = out.replace(effect=jnp.nan_to_num(out.effect))
    split = tell(s, a, jnp.asarray(0, jnp.int32), out)
    assert int(split.splits.n) == 1 and not bool(split.regions.leaf[0])
    children = np.asarray(split.splits.children[0])
    np.testing.assert_array_equal(np.asarray(split.regions.n_sampled)[children], 0)
    # a child owning more than the threshold (inherited) does not split at its next sample
    big = int(children[np.argmax(np.asarray(split.regions.n_owned)[children])])
    assert int(split.regions.n_owned[big]) > thr
    _, need = jax.jit(_sampled_in(big, 1))(split, jax.random.key(9))
    assert not bool(need[0])
