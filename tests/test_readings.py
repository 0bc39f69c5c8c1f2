"""The open readings of §6.2–§6.4 as traced switches (docs/design/learner.md, "Open readings"): each under jit
and vmap, each against a reference written out by hand, and the defaults equal to the learner before them."""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax import effects, learner, progress
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.worlds.robot import effect as reach_effect
from lppa_jax import forward_model as fm
from lppa_jax.learner.readings import INTERACTION_CLOCK, LATENT_UNIFORM
from lppa_jax.regions import box_distance, sample_in_box, to_latent
from lppa_jax.worlds.robot.action import sample_actions
from tests import learner_fixtures as lf

READINGS = {"default": {}, "loop only": {"boot_weight": 0.0}, "weak prior": {"boot_weight": 0.1},
            "per interaction": {"gamma_clock": 1}, "partial LP": {"lp_partial": 1}, "latent-uniform": {"sampling": 1}}


def with_params(state, **changes):
    """``state`` under other reading values, built to trace every reading (``LearnerConfig.readings``)."""
    params = state.params
    new = {k: jnp.asarray(v, getattr(params, k).dtype) for k, v in changes.items()}
    config = dataclasses.replace(state.config, readings=tuple(learner.TRACED_READINGS))
    return state.replace(params=params.replace(**new), config=config)


@pytest.fixture(scope="module")
def looped():
    """The tiny learner after 60 loop interactions on the toy world (loop data in both regions)."""
    state = lf.state(0)
    key = jax.random.key(5)
    for i in range(60):
        k_ask, k_world = jax.random.split(jax.random.fold_in(key, i))
        action, region = lf.ask(k_ask, state)
        out = lf.one(lf.execute(k_world, action[None]))
        state = lf.tell(state, action, region, out)
    return state


def summary_of(state, key):
    """What a reading changes: every slot's LP, every slot's model, and the next action."""
    models = jax.vmap(lambda r: learner.region_model(state, r).weights)(jnp.arange(state.regions.max_regions))
    action, region = learner.ask(key, state)
    return learner.region_lp(state), models, action, region


def test_each_reading_under_jit_and_vmap_equals_a_loop(looped):
    states = [with_params(looped, **changes) for changes in READINGS.values()]
    key = jax.random.key(11)
    one = jax.jit(summary_of)
    stacked = jax.tree.map(lambda *xs: jnp.stack(xs), *states)
    batched = jax.jit(jax.vmap(summary_of, in_axes=(0, None)))(stacked, key)
    for i, s in enumerate(states):
        ref = one(s, key)
        jax.tree.map(lambda b, r: np.testing.assert_allclose(np.asarray(b)[i], np.asarray(r), rtol=1e-5, atol=1e-6),
                     batched, ref)
        assert all(np.isfinite(np.asarray(x)).all() for x in ref[:3])
    # the readings do change what they claim to: LP (clock, partial), models (boot weight), actions (sampling)
    lp, models, action, _ = batched
    names = list(READINGS)
    assert not np.allclose(models[names.index("loop only")], models[0])
    assert not np.array_equal(action[names.index("latent-uniform")], action[0])


def test_default_model_is_the_masked_fit_and_loop_only_ignores_the_bootstrap(looped):
    region = jnp.asarray(1)
    rows, mask, target = learner.region_data(looped, region)
    design = fm.design_matrix(looped.memory.actions[rows], looped.scaler, REACH)
    default = learner.region_model(looped, region).weights
    np.testing.assert_array_equal(np.asarray(default), np.asarray(fm.fit(design, target, mask, looped.params.ridge).weights))
    loop_only = learner.region_model(with_params(looped, boot_weight=0.0), region).weights
    scored = mask & looped.memory.scored[rows]
    assert 0 < int(scored.sum()) < int(mask.sum())
    np.testing.assert_allclose(np.asarray(loop_only), np.asarray(fm.fit(design, target, scored, looped.params.ridge).weights),
                               rtol=1e-5, atol=1e-6)
    # before any loop interaction, a loop-only model predicts no motion (its first prediction has everything to learn)
    fresh = with_params(lf.state(0), boot_weight=0.0)
    pred = learner.predict(fresh, lf.CONFIG.task.sample_actions(jax.random.key(2), 1)[0], region)
    np.testing.assert_allclose(np.asarray(pred), 0.0, atol=1e-6)


def test_weighted_split_scores_equal_an_explicit_weighted_fit(looped):
    """score_candidates with weights: each child's model is the weighted ridge fit, accuracy the weighted share."""
    from lppa_jax.splitting import score_candidates
    s = with_params(looped, boot_weight=0.25)
    region = jnp.asarray(1)
    rows, mask, target = learner.region_data(s, region)
    weights = learner.region_weights(s, rows, mask)
    design = fm.design_matrix(s.memory.actions[rows], s.scaler, REACH)
    latent = s.memory.latent[rows]
    dims, values = jnp.asarray([0]), jnp.median(latent[mask][:, 0])[None]
    sc = score_candidates(dims, values, latent, design, target, weights, s.params.pos_tol, s.params.tilt_tol,
                          s.params.ridge, lf.CONFIG.task.units())
    high = latent[:, 0] >= values[0]
    pred = jnp.zeros_like(target)
    for side in (~high, high):
        model = fm.fit(design, target, jnp.where(side, weights, 0.0), s.params.ridge)
        pred = jnp.where(side[:, None], fm.predict(model, design), pred)
    ok = effects.is_correct(pred, target, s.params.pos_tol, s.params.tilt_tol, 3) & mask
    np.testing.assert_allclose(float(sc.accuracy[0]), float(jnp.sum(jnp.where(ok, weights, 0.0)) / jnp.sum(weights)),
                               rtol=1e-5)
    assert int(sc.n_low[0] + sc.n_high[0]) == int(mask.sum())


def test_per_interaction_clock_repeats_the_last_visit(looped):
    s = with_params(looped, gamma_clock=INTERACTION_CLOCK)
    values, count = learner.gamma_histories(s)
    idx, correct, t = np.asarray(s.regions.gamma), np.asarray(s.memory.correct), int(s.t)
    g = idx.shape[1]
    for r in range(idx.shape[0]):
        visits = idx[r][idx[r] >= 0]
        ref = []
        for row in range(t - g, t):
            before = visits[visits <= row]
            ref.append(np.nan if before.size == 0 else float(correct[before[-1]]))
        ref = np.asarray(ref)
        n = int(np.isfinite(ref).sum())
        assert int(count[r]) == n
        np.testing.assert_array_equal(np.asarray(values[r])[g - n:], ref[g - n:])
    # the default clock is the visit history itself
    v0, c0 = learner.gamma_histories(looped)
    np.testing.assert_array_equal(np.asarray(c0), (idx >= 0).sum(1))


def test_partial_lp_is_the_difference_of_the_available_means():
    rng = np.random.default_rng(0)
    tau, omega, length = 3, 6, 16
    gamma = rng.integers(0, 2, (200, length)).astype(np.float32)
    count = rng.integers(0, length + 1, 200)
    got = np.asarray(progress.learning_progress(gamma, tau, omega, count, available=1))
    full = np.asarray(progress.learning_progress(gamma, tau, omega, count))
    for i in range(200):
        h = gamma[i, length - count[i]:]          # the entries that exist, oldest first
        newest = h[::-1]                          # age 0 first
        now, before = newest[:omega + 1], newest[tau:tau + omega + 1]
        ref = 0.0 if before.size == 0 else now.mean() - before.mean()
        np.testing.assert_allclose(got[i], ref, atol=1e-6)
        if count[i] >= tau + omega + 1:           # with a full history both readings agree
            np.testing.assert_allclose(got[i], full[i], atol=1e-6)
    jitted = jax.jit(jax.vmap(progress.learning_progress, in_axes=(0, None, None, 0, 0)))
    avail = jnp.asarray(rng.integers(0, 2, 200))
    out = np.asarray(jitted(gamma, tau, omega, count, avail))
    np.testing.assert_allclose(out, np.where(np.asarray(avail) == 1, got, full), atol=1e-6)


def test_latent_uniform_sampling_takes_the_inside_candidate_nearest_a_uniform_point():
    s = lf.state(0)
    lo, hi = s.regions.lo[1], s.regions.hi[1]
    key = jax.random.key(3)
    a_rej, ok_rej = sample_in_box(key, lo, hi, s.latent_map, lf.CONFIG.task, 64)
    a_uni, ok_uni = jax.jit(sample_in_box, static_argnums=(4, 5))(key, lo, hi, s.latent_map, lf.CONFIG.task, 64, True)
    cands = lf.CONFIG.task.sample_actions(key, 64)
    z = to_latent(s.latent_map, cands, REACH)
    inside = np.asarray(box_distance(z, lo[None], hi[None]) <= 0)
    assert bool(ok_rej) and bool(ok_uni)
    np.testing.assert_array_equal(np.asarray(a_rej), np.asarray(cands[np.argmax(inside)]))
    target = lo + jax.random.uniform(jax.random.fold_in(key, 1), lo.shape) * (hi - lo)
    d = np.where(inside, np.sum((np.asarray(z) - np.asarray(target)) ** 2, -1), np.inf)
    np.testing.assert_array_equal(np.asarray(a_uni), np.asarray(cands[np.argmin(d)]))


def test_a_learner_built_without_the_readings_computes_the_default_bit_for_bit(looped):
    """``LearnerConfig.readings`` empty (a sweep of the default reading) traces no alternative and gives
    exactly what the learner built for every reading gives at the default values; a run asking for a reading
    its learner was not built for is refused, and the sweep builds it for the readings its grid sweeps."""
    from lppa_jax import experiment as ex

    key = jax.random.key(11)
    plain = jax.jit(summary_of)(looped, key)
    traced = jax.jit(summary_of)(with_params(looped), key)
    jax.tree.map(lambda a, b: np.testing.assert_array_equal(np.asarray(a), np.asarray(b)), plain, traced)
    with pytest.raises(ValueError, match="gamma_clock=1 needs 'gamma_clock' in LearnerConfig.readings"):
        dataclasses.replace(lf.PARAMS, gamma_clock=INTERACTION_CLOCK).validate(lf.CONFIG)
    cfg = ex.ExperimentConfig(n_seeds=1, learner=lf.CONFIG, params=lf.PARAMS, grid=((), (("sampling", 1),)))
    assert cfg.resolved_learner().readings == ("sampling",)
    assert ex.ExperimentConfig(learner=lf.CONFIG, params=lf.PARAMS).resolved_learner().readings == ()


def test_reading_values_are_validated():
    for field, bad in (("boot_weight", 1.5), ("gamma_clock", 2), ("lp_partial", -1), ("sampling", 3)):
        with pytest.raises(ValueError, match=f"learner params: {field}="):
            dataclasses.replace(lf.PARAMS, **{field: bad}).validate(lf.CONFIG)
    assert LATENT_UNIFORM == 1 and INTERACTION_CLOCK == 1


# ---------------------------------------------------------------------------------------------------
# the positive-control world's stated properties (lppa_jax/worlds/positive_control.py)

@pytest.fixture(scope="module")
def control_boot():
    from lppa_jax.worlds import positive_control as cw
    from lppa_jax.bootstrap import bootstrap
    from lppa_jax.worlds.robot.task import ReachTask
    world = cw.CONTROL_DEFAULT.world
    actions = sample_actions(jax.random.key(40), 500, world)
    out = jax.tree.map(np.asarray, jax.jit(cw.execute)(jax.random.key(41), actions))
    return np.asarray(actions), out, bootstrap(np.asarray(actions), out, seed=0, world=ReachTask(world))


def test_control_world_one_grasp_per_two_pushes_and_jit_vmap():
    from lppa_jax.worlds import positive_control as cw
    world = cw.CONTROL_DEFAULT.world
    actions = sample_actions(jax.random.key(0), 6000, world)
    share = float(np.mean(np.asarray(cw.is_grasp(actions))))
    assert abs(share - 1 / 3) < 0.025                          # binomial sd 0.006 at n = 6000
    out = jax.jit(cw.execute)(jax.random.key(1), actions[:8])
    lifted = np.asarray(out.lifted) > 0.05
    valid = np.asarray(out.valid)
    np.testing.assert_array_equal(lifted[valid], np.asarray(cw.is_grasp(actions[:8]))[valid])
    keys = jax.random.split(jax.random.key(2), 3)
    batched = jax.jit(jax.vmap(cw.execute, in_axes=(0, None)))(keys, actions[:4])
    for i in range(3):
        one = cw.execute(keys[i], actions[:4])
        np.testing.assert_allclose(np.asarray(batched.effect[i]), np.asarray(one.effect), atol=1e-6)


def test_control_world_z_decides_and_the_initial_boxes_are_pure(control_boot):
    from lppa_jax.worlds import positive_control as cw
    actions, out, boot = control_boot
    assert not boot.degenerate
    # LDA axis 1, on standardised features: z carries most of the absolute weight (§8.1.2)
    w = np.abs(boot.matrix[:, 0] * boot.feature_std)
    assert w[2] / w.sum() > 0.8
    # uniform actions drawn into each initial box end in that box's effect ≥ 9 times in 10
    fresh = sample_actions(jax.random.key(42), 20000, cw.CONTROL_DEFAULT.world)
    z = np.asarray(to_latent(learner.LatentMap(jnp.asarray(boot.matrix), jnp.asarray(boot.offset)), fresh, REACH))
    grasp = np.asarray(cw.is_grasp(fresh))
    for r, fam in enumerate(boot.region_family):
        inside = np.all((z >= boot.lo[r]) & (z <= boot.hi[r]), axis=1)
        want = grasp if fam == 1 else ~grasp
        assert inside.sum() > 1000 and want[inside].mean() >= 0.9


def test_control_world_grasp_is_linear_and_push_is_not(control_boot):
    from lppa_jax.worlds import positive_control as cw
    world = cw.CONTROL_DEFAULT.world
    _, _, boot = control_boot
    scaler = fm.FeatureScaler(jnp.asarray(boot.feature_mean), jnp.asarray(boot.feature_std))
    units = reach_effect.object_units(world)
    actions = sample_actions(jax.random.key(7), 4000, world)
    out = cw.execute(jax.random.key(8), actions)
    ok = np.asarray(out.valid)
    grasp = np.asarray(cw.is_grasp(actions)) & ok
    push = ~np.asarray(cw.is_grasp(actions)) & ok
    target = reach_effect.learner_effect(jnp.nan_to_num(out.effect))
    design = fm.design_matrix(actions, scaler, REACH)

    def accuracy(train, test):
        model = fm.fit(design[train], target[train], jnp.ones(int(train.size)))
        pred = fm.predict(model, design[test])
        return float(jnp.mean(effects.is_correct(pred, target[test], units.position, units.tilt, units.n_rotation)))

    g, p = np.flatnonzero(grasp), np.flatnonzero(push)
    # one linear model: grasp right every time from 40 samples (2026-12-21: 0.89 at 20, 1.0 at 40); push
    # saturates at ≈ 0.6 from ≈ 10 samples on, beyond which only local models (splits) help
    assert accuracy(g[:40], g[500:1000]) >= 0.95
    acc_push = accuracy(p[:300], p[1000:2000])
    assert 0.1 < acc_push < 0.9
