"""What γ is (docs/design/learner.md, "What γ is"): the three estimators and |LP|, each against a reference
written out by hand, under jit and vmap; the defaults leave the learner as it was."""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax import effects, learner
from lppa_jax.worlds import toy
from lppa_jax import forward_model as fm
from lppa_jax.evaluation import make_test_set
from lppa_jax.regions import assign
from tests import learner_fixtures as lf

TRACED = dataclasses.replace(lf.CONFIG, readings=("gamma_estimator",))
TELL = jax.jit(learner.tell)     # compiled once per learner structure (TRACED, lf.CONFIG)


@pytest.fixture(scope="module")
def holdout():
    return make_test_set(jax.random.key(42), 150, lambda a: toy.execute(jax.random.key(43), a), lf.CONFIG.task)


_INITIAL = {}


def state_with(holdout, estimator: int, lp_abs: int = 0):
    """The tiny learner after its bootstrap under these readings (``init`` is slow eagerly: built once each)."""
    if (estimator, lp_abs) not in _INITIAL:
        params = dataclasses.replace(lf.PARAMS, gamma_estimator=estimator, lp_abs=lp_abs)
        _INITIAL[estimator, lp_abs] = learner.init(jax.random.key(0), TRACED, lf.boot(0), params, holdout=holdout)
    return _INITIAL[estimator, lp_abs]


def run(state, steps=50, seed=5):
    tell = TELL
    for i in range(steps):
        k_ask, k_world = jax.random.split(jax.random.fold_in(jax.random.key(seed), i))
        action, region = lf.ask(k_ask, state)
        state = tell(state, action, region, lf.one(lf.execute(k_world, action[None])))
    return state


def reference_value(state, region, action, correct):
    """γ of one step written out with numpy: the model that predicted, re-scored on the region's members and the
    step's interaction, and on the held-out interactions in the region."""
    model = learner.region_model(state, region)
    rows, mask, target = learner.region_data(state, region)
    w = np.asarray(learner.region_weights(state, rows, mask))
    pred = fm.predict(model, fm.design_matrix(state.memory.actions[rows], state.scaler, state.config.task))
    ok = np.asarray(effects.is_correct(pred, target, state.params.pos_tol, state.params.tilt_tol, 3))
    rescored = (w[ok].sum() + float(correct)) / (w.sum() + 1.0)
    h = state.holdout
    leaf_of = jax.jit(jax.vmap(assign, in_axes=(None, 0)))(state.regions, h.latent)   # assign: tested on its own
    inside = (np.asarray(leaf_of) == int(region)) & np.asarray(h.valid)
    hp = fm.predict(model, fm.design_matrix(h.actions, state.scaler, state.config.task))
    hok = np.asarray(effects.is_correct(hp, h.target, state.params.pos_tol, state.params.tilt_tol, 3)) & inside
    held = hok.sum() / inside.sum() if inside.sum() else float(correct)
    return float(correct), rescored, held


def test_each_estimator_records_the_value_written_out_by_hand(holdout):
    for estimator in (0, 1, 2):
        state = run(state_with(holdout, estimator), steps=20)
        action, region = lf.ask(jax.random.key(9), state)
        out = lf.one(lf.execute(jax.random.key(10), action[None]))
        after = TELL(state, action, region, out)
        i = int(state.t)
        correct = bool(after.memory.correct[i])
        want = reference_value(state, region, action, correct)[estimator]
        assert float(after.memory.gamma[i]) == pytest.approx(want, abs=1e-6)
        assert 0.0 <= float(after.memory.gamma[i]) <= 1.0


def test_the_prediction_estimator_traced_is_the_default_bit_for_bit(holdout):
    traced = run(state_with(holdout, 0))
    plain = run(learner.init(jax.random.key(0), lf.CONFIG, lf.boot(0), lf.PARAMS))
    for name in ("actions", "effect", "correct", "region"):
        np.testing.assert_array_equal(np.asarray(getattr(traced.memory, name)), np.asarray(getattr(plain.memory, name)))
    np.testing.assert_array_equal(np.asarray(learner.region_lp(traced)), np.asarray(learner.region_lp(plain)))
    np.testing.assert_array_equal(np.asarray(traced.memory.gamma), np.asarray(traced.memory.correct, np.float32))
    assert plain.memory.gamma is None and plain.holdout is None


def test_the_low_noise_estimators_give_fractions_and_their_histories_read_them(holdout):
    for estimator in (1, 2):
        s = run(state_with(holdout, estimator))
        g = np.asarray(s.memory.gamma)[np.asarray(s.memory.scored)]
        assert ((g > 0) & (g < 1)).any()                     # ratios, not only 0/1
        values, count = learner.gamma_histories(s)
        region = int(s.memory.region[int(s.t) - 1])
        assert float(values[region, -1]) == float(s.memory.gamma[int(s.t) - 1])


def test_lp_abs_chooses_by_the_magnitude(holdout):
    s = run(state_with(holdout, 0), steps=60)
    lp = np.asarray(learner.region_lp(s))
    signed = np.asarray(learner.region_interest(s))
    s_abs = s.replace(params=s.params.replace(lp_abs=jnp.asarray(1, jnp.int32)))
    np.testing.assert_array_equal(signed, lp)
    np.testing.assert_array_equal(np.asarray(learner.region_interest(s_abs)), np.abs(lp))


def test_under_jit_and_vmap_the_estimators_equal_a_loop(holdout):
    states = [state_with(holdout, e, a) for e in (0, 1, 2) for a in (0, 1)]
    states = [run(s, steps=10) for s in states]
    action, region = lf.ask(jax.random.key(3), states[0])
    out = lf.one(lf.execute(jax.random.key(4), action[None]))
    stacked = jax.tree.map(lambda *xs: jnp.stack(xs), *states)
    batched = jax.jit(jax.vmap(learner.tell, in_axes=(0, None, None, None)))(stacked, action, region, out)
    for i, s in enumerate(states):
        ref = learner.tell(s, action, region, out)
        np.testing.assert_allclose(np.asarray(batched.memory.gamma)[i], np.asarray(ref.memory.gamma), atol=1e-6)
        np.testing.assert_allclose(np.asarray(jax.vmap(learner.region_interest)(batched))[i],
                                   np.asarray(learner.region_interest(ref)), atol=1e-6)


def test_bad_values_and_a_missing_holdout_are_refused(holdout):
    with pytest.raises(ValueError, match="gamma_estimator"):
        dataclasses.replace(lf.PARAMS, gamma_estimator=3).validate(TRACED)
    with pytest.raises(ValueError, match="lp_abs"):
        dataclasses.replace(lf.PARAMS, lp_abs=2).validate(TRACED)
    with pytest.raises(ValueError, match="needs 'gamma_estimator' in LearnerConfig.readings"):
        dataclasses.replace(lf.PARAMS, gamma_estimator=1).validate(lf.CONFIG)
    with pytest.raises(ValueError, match="held-out interactions"):
        learner.init(jax.random.key(0), TRACED, lf.boot(0), lf.PARAMS)
