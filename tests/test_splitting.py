import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax import effects, forward_model as fm, splitting
from lppa_jax.worlds import toy
from lppa_jax.worlds.robot import effect as reach_effect
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.regions import keep_indices
from lppa_jax.worlds.robot.action import action_features, sample_actions

U = reach_effect.UNITS  # tolerances = units (the object-size rule)


def _data(n=150, seed=0):
    actions = sample_actions(jax.random.key(seed), n)
    out = toy.execute(jax.random.key(seed + 1), actions)
    eff = reach_effect.learner_effect(jnp.where(out.valid[:, None], jnp.nan_to_num(out.effect), 0.0))
    f = np.asarray(action_features(actions))
    design = fm.design_matrix(actions, fm.FeatureScaler(jnp.asarray(f.mean(0)), jnp.asarray(f.std(0))), REACH)
    latent = jnp.stack([design[:, 2] - design[:, 5], design[:, 0]], -1)
    return latent, design, eff, out.valid


def _numpy_scores(dims, values, latent, design, eff, mask):
    x, y, lat = (np.asarray(a, np.float64) for a in (design, eff, latent))
    m = np.asarray(mask, bool)
    pen = np.diag(np.r_[np.ones(6), 1e-4])
    acc, err = [], []
    for d, v in zip(np.asarray(dims), np.asarray(values)):
        high = lat[:, d] >= v
        pred = np.zeros_like(y)
        for side in (m & ~high, m & high):
            w = np.linalg.solve(x[side].T @ x[side] + pen, x[side].T @ y[side])
            pred[side] = x[side] @ w
        ok = m & (np.linalg.norm(pred[:, :3] - y[:, :3], axis=1) < U.position) & \
            (np.linalg.norm(pred[:, 3:] - y[:, 3:], axis=1) < U.tilt)
        acc.append(ok.sum() / m.sum())
        se = np.sum(np.concatenate([(pred - y)[:, :3] / U.position, (pred - y)[:, 3:] / U.tilt], 1) ** 2, 1)
        err.append(se[m].sum() / m.sum())
    return np.asarray(acc), np.asarray(err)


def test_batched_split_picks_the_same_cut_as_a_python_loop():
    latent, design, eff, mask = _data()
    lo, hi = latent.min(0), latent.max(0)
    dims, values = splitting.split_candidates(jax.random.key(7), lo, hi)
    assert dims.shape == (60,) and np.all((values >= np.asarray(lo)[dims]) & (values <= np.asarray(hi)[dims]))
    scores = jax.jit(splitting.score_candidates, static_argnames="units")(dims, values, latent, design, eff, mask, U.position, U.tilt, 1.0, U)
    # loop over candidates with the single-candidate scorer
    one = jax.jit(splitting.score_candidate, static_argnames="units")
    looped = [one(dims[k], values[k], latent, design, eff, mask, U.position, U.tilt, 1.0, units=U) for k in range(60)]
    np.testing.assert_allclose(scores.accuracy, [float(s.accuracy) for s in looped])
    np.testing.assert_array_equal(scores.n_low, [int(s.n_low) for s in looped])
    # independent float64 numpy reference and the same selection rule
    acc, err = _numpy_scores(dims, values, latent, design, eff, mask)
    assert np.max(np.abs(np.asarray(scores.accuracy) - acc)) <= 1.0 / float(mask.sum()) + 1e-6
    ok = (np.asarray(scores.n_low) >= 10) & (np.asarray(scores.n_high) >= 10)
    prim = np.where(ok, acc, -np.inf)
    best_ref = int(np.argmax(np.where(prim >= prim.max(), -err, -np.inf)))
    best, any_ok = splitting.choose_cut(scores, 10, False)
    assert bool(any_ok) and int(best) == best_ref


def test_variance_criterion_and_degenerate_guard():
    latent, design, eff, mask = _data()
    dims, values = splitting.split_candidates(jax.random.key(3), latent.min(0), latent.max(0))
    scores = splitting.score_candidates(dims, values, latent, design, eff, mask, U.position, U.tilt, 1.0, U)
    best, ok = splitting.choose_cut(scores, 10, True)
    adm = (np.asarray(scores.n_low) >= 10) & (np.asarray(scores.n_high) >= 10)
    assert int(best) == int(np.argmin(np.where(adm, np.asarray(scores.variance), np.inf)))
    _, ok_none = splitting.choose_cut(scores, 10_000, False)
    assert not bool(ok_none)


def test_keep_indices_is_time_ordered_right_aligned():
    buf = jnp.asarray([-1, -1, 3, 5, 8, 9], jnp.int32)
    got = keep_indices(buf, jnp.asarray([True, True, False, True, True, False]))
    np.testing.assert_array_equal(got, [-1, -1, -1, -1, 5, 8])


def test_score_candidates_vmaps_over_parents():
    parts = [_data(80, s) for s in (0, 2)]
    stacked = [jnp.stack(x) for x in zip(*parts)]
    dims, values = splitting.split_candidates(jax.random.key(1), jnp.asarray([-2.0, -2.0]), jnp.asarray([2.0, 2.0]))
    f = jax.jit(jax.vmap(lambda l, x, y, m: splitting.score_candidates(dims, values, l, x, y, m, U.position, U.tilt, 1.0, U)))
    batched = f(*stacked)
    one = jax.jit(lambda l, x, y, m: splitting.score_candidates(dims, values, l, x, y, m, U.position, U.tilt, 1.0, U))
    for i, p in enumerate(parts):
        single = one(*p)                                  # compiled once, not op by op
        np.testing.assert_allclose(batched.accuracy[i], single.accuracy)
