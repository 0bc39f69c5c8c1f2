"""R-IAC and ALP-GMM cores (lppa_jax.peers) on hand-made data; every public function under jit and vmap."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax import effects
from lppa_jax.worlds.robot import effect as reach_effect
from lppa_jax.peers import alpgmm, prediction_error, proportional_choice, riac
from lppa_jax.regions import make_regions
from lppa_jax.splitting import apply_split, empty_log, split_candidates

N_DRAWS = 20000


def draws(fn, n=N_DRAWS, seed=0):
    """fn(key) for n keys, vmapped, as a numpy array."""
    return np.asarray(jax.jit(jax.vmap(fn))(jax.random.split(jax.random.key(seed), n)))


def assert_jit_vmap(fn, *args, eager: bool = True):
    """jit(fn) equals fn, and vmap over a batch of 3 copies (args perturbed where float) equals a loop of
    jit(fn), both jitted (vmap and fn run eagerly, op by op, are what made this helper slow; jit(fn) = fn is
    checked on the unperturbed arguments).  ``eager=False``: no eager run (EM's iterations op by op cost
    tens of seconds at level 0 and check only that XLA computes what it is given)."""
    jit_fn = jax.jit(fn)
    jitted = jit_fn(*args)
    if eager:
        plain = fn(*args)
        jax.tree.map(lambda a, b: np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-5, atol=1e-5),
                     plain, jitted)

    def variant(i):
        def bump(a):
            if isinstance(a, jax.Array) and jax.dtypes.issubdtype(a.dtype, jax.dtypes.prng_key):
                return jax.random.fold_in(a, i)
            a = jnp.asarray(a)
            return a * (1 + 0.01 * i) if jnp.issubdtype(a.dtype, jnp.floating) else a
        return jax.tree.map(bump, args)

    batch = [variant(i) for i in range(3)]
    stacked = jax.tree.map(lambda *xs: jnp.stack(xs), *batch)
    out = jax.jit(jax.vmap(fn))(*stacked)
    for i, a in enumerate(batch):
        one = jit_fn(*a)
        jax.tree.map(lambda b, o: np.testing.assert_allclose(np.asarray(b)[i], np.asarray(o), rtol=1e-4, atol=1e-4), out, one)


# ---------------------------------------------------------------------------------------------------
# common

def test_prediction_error_is_in_tolerance_units():
    units = reach_effect.UNITS
    pred = jnp.zeros(6)
    obs = jnp.zeros(6).at[0].set(units.position).at[3].set(units.tilt)
    assert float(prediction_error(pred, obs, units)) == pytest.approx(np.sqrt(2.0), rel=1e-5)
    assert float(prediction_error(obs, obs, units)) == 0.0
    assert_jit_vmap(lambda p, o: prediction_error(p, o, units), pred, obs)


def test_proportional_choice_frequencies_and_uniform_fallback():
    weights = jnp.array([1.0, 0.0, 3.0, 9.0, -2.0])
    allowed = jnp.array([True, True, True, False, True])     # the heavy slot is not allowed; negatives count 0
    freq = np.bincount(draws(lambda k: proportional_choice(k, weights, allowed)), minlength=5) / N_DRAWS
    np.testing.assert_allclose(freq, [0.25, 0, 0.75, 0, 0], atol=0.015)
    zero = np.bincount(draws(lambda k: proportional_choice(k, jnp.zeros(5), allowed)), minlength=5) / N_DRAWS
    np.testing.assert_allclose(zero, [0.25, 0.25, 0.25, 0, 0.25], atol=0.015)
    assert_jit_vmap(proportional_choice, jax.random.key(1), weights, allowed)


# ---------------------------------------------------------------------------------------------------
# R-IAC: interest

def direct_interest(seq, window):
    seq = list(seq)[-window:]
    n = len(seq)
    if n < 3:                         # the authors' code: no progress from fewer than 3 values
        return 0.0
    half = n // 2
    return abs(np.mean(seq[: n - half]) - np.mean(seq[n - half:]))


def test_interest_on_hand_made_sequences():
    full = jnp.ones(8, bool)
    falling = jnp.array([5, 4, 3, 2, 1, 1, 1, 1], jnp.float32)
    assert float(riac.interest(falling, full, 8)) == pytest.approx(2.5)        # older 3.5, newer 1
    assert float(riac.interest(falling, full, 4)) == 0.0                      # the last 4 are flat
    assert float(riac.interest(falling[::-1], full, 8)) == pytest.approx(2.5)  # absolute: rising counts too
    assert float(riac.interest(jnp.array([1.0, 2.0, 3.0]), jnp.ones(3, bool), 3)) == pytest.approx(1.5)  # older [1, 2]
    assert float(riac.interest(jnp.array([1.0, 3.0]), jnp.ones(2, bool), 8)) == 0.0    # 2 values: none yet (≥ 3)
    one = jnp.array([np.nan, np.nan, 7.0])                                     # masked NaN is never read
    assert float(riac.interest(one, jnp.array([False, False, True]), 8)) == 0.0
    # a child's share (scattered entries) is the same sequence compacted
    vals = jnp.array([9.0, 1.0, np.nan, 2.0, 9.0, 4.0, 8.0])
    share = jnp.array([False, True, False, True, False, True, True])
    assert float(riac.interest(vals, share, 10)) == pytest.approx(direct_interest([1, 2, 4, 8], 10))


def test_interest_matches_direct_definition():
    """100 random sequences (lengths 1–29, windows 2–39, 30 % masked out), each right-aligned in one buffer of
    29 (the padding masked too, as in a node's history buffer): one vmapped call against the definition."""
    rng = np.random.default_rng(0)
    width, cases = 29, []
    for _ in range(100):
        length, window = int(rng.integers(1, 30)), int(rng.integers(2, 40))
        vals = rng.normal(size=length).astype(np.float32)
        mask = rng.random(length) < 0.7
        buf, keep = np.full(width, np.nan, np.float32), np.zeros(width, bool)
        buf[width - length:], keep[width - length:] = np.where(mask, vals, np.nan), mask
        cases.append((buf, keep, window, direct_interest(vals[mask], window)))
    bufs, masks, windows, want = (np.stack(x) for x in zip(*cases))
    got = jax.jit(jax.vmap(riac.interest))(jnp.asarray(bufs), jnp.asarray(masks), jnp.asarray(windows))
    np.testing.assert_allclose(np.asarray(got), want, atol=1e-5)


def test_interest_jit_vmap():
    assert_jit_vmap(riac.interest, jnp.linspace(3.0, 0.0, 12), jnp.arange(12) > 2, jnp.asarray(6))


# ---------------------------------------------------------------------------------------------------
# R-IAC: split

def progress_field(n=200, seed=0):
    """Latent points uniform in [0, 1]²; in time order, errors fall fast where x < 0.3 and stay flat
    elsewhere (noise-free)."""
    rng = np.random.default_rng(seed)
    z = rng.random((n, 2)).astype(np.float32)
    t = np.arange(n) / n
    err = np.where(z[:, 0] < 0.3, 3.0 * (1 - t), 1.0).astype(np.float32)
    return jnp.asarray(z), jnp.asarray(err)


def test_split_picks_the_cut_with_the_largest_progress_difference():
    z, err = progress_field()
    mask = jnp.ones(len(err), bool)
    dims = jnp.array([0, 0, 0, 1, 0], jnp.int32)
    values = jnp.array([0.3, 0.6, 0.9, 0.5, 0.01], jnp.float32)
    scores = riac.split_scores(dims, values, z, err, mask, 200)
    # each gap equals the direct computation on the two children's time-ordered shares
    zn, en = np.asarray(z), np.asarray(err)
    for i, (d, v) in enumerate(zip(np.asarray(dims), np.asarray(values))):
        lo, hi = en[zn[:, d] < v], en[zn[:, d] >= v]
        assert float(scores.gap[i]) == pytest.approx(abs(direct_interest(lo, 200) - direct_interest(hi, 200)), abs=1e-5)
        assert (int(scores.n_low[i]), int(scores.n_high[i])) == (len(lo), len(hi))
    best, ok = riac.choose_split(scores, 10)
    assert bool(ok) and int(best) == 0                        # x = 0.3 separates progress from flat
    assert float(scores.gap[4]) > 0                           # x = 0.01: low child with < 10 points
    assert int(scores.n_low[4]) < 10
    best_any, _ = riac.choose_split(scores, 0)
    assert int(best_any) == int(np.argmax(np.asarray(scores.gap)))


def test_split_without_admissible_cut():
    z, err = progress_field(n=12)
    scores = riac.split_scores(jnp.array([0, 1], jnp.int32), jnp.array([0.5, 0.5]), z, err, jnp.ones(12, bool), 50)
    _, ok = riac.choose_split(scores, 10)
    assert not bool(ok)


def test_split_scores_and_choose_split_jit_vmap():
    z, err = progress_field(n=40)
    dims, values = split_candidates(jax.random.key(0), jnp.zeros(2), jnp.ones(2), 5)
    mask = jnp.arange(40) >= 4
    assert_jit_vmap(lambda d, v, z, e, m: riac.split_scores(d, v, z, e, m, 30), dims, values, z, err, mask)
    scores = riac.split_scores(dims, values, z, err, mask, 30)
    assert_jit_vmap(lambda s: riac.choose_split(s, 5), scores)


def test_split_applies_with_the_learners_apply_split():
    """The chosen cut goes through splitting.apply_split: children inherit their side of the history."""
    z, err = progress_field(n=60)
    regions = make_regions(np.zeros((1, 2)), np.ones((1, 2)), np.array([0]), [np.arange(60)], 8, 64, 64)
    regions = regions.replace(gamma=regions.gamma.at[0, 4:].set(jnp.arange(60, dtype=jnp.int32)))
    idx = regions.gamma[0]
    rows, mask = jnp.maximum(idx, 0), idx >= 0
    dims = jnp.array([0, 1], jnp.int32)
    values = jnp.array([0.3, 0.5], jnp.float32)
    best, ok = riac.choose_split(riac.split_scores(dims, values, z[rows], err[rows], mask, 200), 5)
    new, _ = apply_split(regions, empty_log(4), jnp.asarray(0), dims[best], values[best], z, jnp.asarray(60))
    low = np.asarray(new.gamma[1])
    low = low[low >= 0]
    assert bool(ok) and int(best) == 0
    assert set(low.tolist()) == set(np.flatnonzero(np.asarray(z[:, 0]) < 0.3).tolist())


# ---------------------------------------------------------------------------------------------------
# R-IAC: its own split rule's pieces (docs/design/peers.md, "R-IAC's own split rule")

def test_initial_span_is_the_initial_regions_range():
    """The initial regions are the used slots without a parent; their boxes' joint range, children and unused
    slots ignored."""
    lo = jnp.array([[0.0, -1.0], [0.5, -3.0], [0.0, -1.0], [0.2, -1.0], [-9.0, -9.0]])
    hi = jnp.array([[1.0, 1.0], [2.0, 0.0], [0.2, 1.0], [1.0, 1.0], [9.0, 9.0]])
    used = jnp.array([True, True, True, True, False])
    parent = jnp.array([-1, -1, 0, 0, -1], jnp.int32)
    np.testing.assert_allclose(np.asarray(riac.initial_span(lo, hi, used, parent)), [2.0, 4.0])
    assert_jit_vmap(lambda l, h: riac.initial_span(l, h, used, parent), lo, hi)


def direct_wide_enough(dim, value, lo, hi, span, ratio):
    """The reference rule written out: each child's box, every dimension at least ratio · span wide."""
    low_hi, high_lo = np.array(hi, float), np.array(lo, float)
    low_hi[dim], high_lo[dim] = value, value
    return bool(np.all(low_hi - np.asarray(lo) >= ratio * np.asarray(span))
                and np.all(np.asarray(hi) - high_lo >= ratio * np.asarray(span)))


def test_wide_enough_refuses_cuts_that_leave_a_thin_child():
    """Box [0, 1] × [0, 0.5] in a span of (1.2, 2.4): with ratio 1/6 a child must be ≥ 0.2 wide in x and ≥ 0.4
    in y, so x cuts in [0.2, 0.8] pass, x cuts near the edges and every y cut fail (no y cut leaves two
    children of 0.4)."""
    lo, hi, span = jnp.array([0.0, 0.0]), jnp.array([1.0, 0.5]), jnp.array([1.2, 2.4])
    dims = jnp.array([0, 0, 0, 0, 1, 1], jnp.int32)
    values = jnp.array([0.1, 0.25, 0.5, 0.85, 0.25, 0.4], jnp.float32)
    got = np.asarray(riac.wide_enough(dims, values, lo, hi, span, 1 / 6)).tolist()
    assert got == [False, True, True, False, False, False]
    rng = np.random.default_rng(0)
    for _ in range(50):
        lo = rng.uniform(-1, 0, 2)
        hi = lo + rng.uniform(0.1, 2, 2)
        span, ratio = rng.uniform(0.5, 3, 2), rng.uniform(0, 0.3)
        d = rng.integers(0, 2, 8)
        v = lo[d] + rng.uniform(0, 1, 8) * (hi - lo)[d]
        f32 = lambda a: jnp.asarray(a, jnp.float32)
        got = np.asarray(riac.wide_enough(jnp.asarray(d, jnp.int32), f32(v), f32(lo), f32(hi), f32(span), ratio))
        want = [direct_wide_enough(d[k], np.float32(v[k]), np.float32(lo), np.float32(hi), np.float32(span),
                                   np.float32(ratio)) for k in range(8)]
        assert got.tolist() == want
    assert_jit_vmap(lambda d, v, l, h, sp: riac.wide_enough(d, v, l, h, sp, 0.2), dims, values, lo, hi, span)


def test_forget_oldest_drops_the_oldest_entries_and_keeps_the_order():
    buf = jnp.array([-1, -1, 3, 5, 8, 9, 12, 20], jnp.int32)
    assert np.asarray(riac.forget_oldest(buf, 2)).tolist() == [-1, -1, -1, -1, 8, 9, 12, 20]
    assert np.asarray(riac.forget_oldest(buf, 0)).tolist() == buf.tolist()
    assert np.asarray(riac.forget_oldest(buf, 10)).tolist() == [-1] * 8
    full = jnp.arange(201, dtype=jnp.int32) + 100          # a full leaf of R-IAC's default: 201 entries
    kept = np.asarray(riac.forget_oldest(full, 50))
    assert kept.tolist() == [-1] * 50 + list(range(150, 301))    # its 151 newest, as the reference keeps
    assert_jit_vmap(riac.forget_oldest, buf, jnp.int32(3))


def test_choose_split_honours_the_allowed_mask():
    z, err = progress_field()
    dims = jnp.array([0, 0, 0, 1], jnp.int32)
    values = jnp.array([0.3, 0.6, 0.9, 0.5], jnp.float32)
    scores = riac.split_scores(dims, values, z, err, jnp.ones(len(err), bool), 200)
    assert int(riac.choose_split(scores, 10)[0]) == 0
    allowed = jnp.array([False, True, True, True])
    gap = np.where(np.asarray(allowed), np.asarray(scores.gap), -np.inf)
    best, ok = riac.choose_split(scores, 10, allowed)
    assert bool(ok) and int(best) == int(np.argmax(gap)) != 0
    assert not bool(riac.choose_split(scores, 10, jnp.zeros(4, bool))[1])
    assert_jit_vmap(lambda s, a: riac.choose_split(s, 10, a), scores, allowed)


# ---------------------------------------------------------------------------------------------------
# R-IAC: multi-resolution tree

# slots 0, 1: initial regions; 2, 3 children of 0; 4, 5 children of 3; 6, 7 unused
PARENT = jnp.array([-1, -1, 0, 0, 3, 3, -1, -1], jnp.int32)
USED = jnp.array([True] * 6 + [False] * 2)


def test_ancestors_and_record_reach_every_level():
    assert np.asarray(riac.ancestors(PARENT, jnp.asarray(4))).tolist() == [True, False, False, True, True, False, False, False]
    assert np.asarray(riac.ancestors(PARENT, jnp.asarray(1))).tolist() == [False, True] + [False] * 6
    history = jnp.full((8, 3), -1, jnp.int32)
    history = riac.record(history, PARENT, jnp.asarray(4), jnp.asarray(11))
    history = riac.record(history, PARENT, jnp.asarray(2), jnp.asarray(12))
    history = riac.record(history, PARENT, jnp.asarray(5), jnp.asarray(13), jnp.asarray(False))  # invalid: ignored
    h = np.asarray(history)
    assert h[0].tolist() == [-1, 11, 12]          # the root saw both
    assert h[3].tolist() == [-1, -1, 11] and h[4].tolist() == [-1, -1, 11] and h[2].tolist() == [-1, -1, 12]
    assert (h[[1, 5, 6, 7]] == -1).all()
    assert_jit_vmap(riac.ancestors, PARENT, jnp.asarray(5))
    assert_jit_vmap(riac.record, history, PARENT, jnp.asarray(5), jnp.asarray(14), jnp.asarray(True))


def test_choose_region_in_proportion_to_interest_over_the_whole_tree():
    interests = jnp.array([0.2, 0.0, 0.1, 0.3, 0.4, 0.0, 5.0, 5.0])  # slot 0, 3: split parents; 6, 7 unused
    freq = np.bincount(draws(lambda k: riac.choose_region(k, interests, USED)), minlength=8) / N_DRAWS
    np.testing.assert_allclose(freq, [0.2, 0, 0.1, 0.3, 0.4, 0, 0, 0], atol=0.015)
    flat = np.bincount(draws(lambda k: riac.choose_region(k, jnp.zeros(8), USED)), minlength=8) / N_DRAWS
    np.testing.assert_allclose(flat, [1 / 6] * 6 + [0, 0], atol=0.015)
    assert_jit_vmap(riac.choose_region, jax.random.key(0), interests, USED)


def test_choose_mode_shares():
    modes = draws(lambda k: riac.choose_mode(k, 0.2, 0.1))
    np.testing.assert_allclose(np.bincount(modes, minlength=3) / N_DRAWS, [0.7, 0.2, 0.1], atol=0.015)
    assert set(np.unique(draws(lambda k: riac.choose_mode(k, 0.0, 0.0), n=200)).tolist()) == {riac.INTEREST}
    assert_jit_vmap(riac.choose_mode, jax.random.key(0), jnp.asarray(0.2), jnp.asarray(0.1))


def test_near_error_box_surrounds_the_worst_prediction():
    latent = jnp.array([[0.1, 0.1], [0.5, 0.5], [0.95, 0.9], [0.0, 0.0]])
    error = jnp.array([1.0, 3.0, 2.0, 99.0])
    mask = jnp.array([True, True, True, False])           # the 99 is not in the history
    lo, hi = jnp.zeros(2), jnp.ones(2)
    blo, bhi = riac.near_error_box(latent, error, mask, lo, hi, 0.1)
    np.testing.assert_allclose(blo, [0.4, 0.4], atol=1e-6)
    np.testing.assert_allclose(bhi, [0.6, 0.6], atol=1e-6)
    error2 = error.at[2].set(5.0)                           # worst near the corner: cut to the region box
    blo, bhi = riac.near_error_box(latent, error2, mask, lo, hi, 0.1)
    np.testing.assert_allclose(blo, [0.85, 0.8], atol=1e-6)
    np.testing.assert_allclose(bhi, [1.0, 1.0], atol=1e-6)
    elo, ehi = riac.near_error_box(latent, error, jnp.zeros(4, bool), lo, hi, 0.1)
    np.testing.assert_allclose(elo, lo)
    np.testing.assert_allclose(ehi, hi)
    assert_jit_vmap(riac.near_error_box, latent, error, mask, lo, hi, jnp.asarray(0.1))


def tiny_tree():
    lo = jnp.array([[0, 0], [1, 0], [0, 0], [0.5, 0], [0.5, 0], [0.75, 0], [0, 0], [0, 0]], jnp.float32)
    hi = jnp.array([[1, 1], [2, 1], [0.5, 1], [1, 1], [0.75, 1], [1, 1], [0, 0], [0, 0]], jnp.float32)
    hist_latent = jnp.broadcast_to(jnp.array([[0.6, 0.5], [0.9, 0.2]]), (8, 2, 2))
    hist_error = jnp.broadcast_to(jnp.array([1.0, 2.0]), (8, 2))
    return lo, hi, hist_latent, hist_error, jnp.ones((8, 2), bool)


def test_plan_boxes_per_mode():
    lo, hi, hl, he, hm = tiny_tree()
    interests = jnp.array([0, 0, 0, 0, 0, 1.0, 0, 0])          # only slot 5 is interesting
    rand = riac.plan(jax.random.key(0), riac.RiacParams(p_random=1.0, p_near_error=0.0).as_arrays(),
                     interests, USED, lo, hi, hl, he, hm)
    assert int(rand.mode) == riac.RANDOM and int(rand.region) == -1 and np.isinf(np.asarray(rand.hi)).all()
    near = riac.plan(jax.random.key(0), riac.RiacParams(p_random=0.0, p_near_error=1.0).as_arrays(),
                     interests, USED, lo, hi, hl, he, hm)
    assert int(near.mode) == riac.NEAR_ERROR and int(near.region) == 5
    np.testing.assert_allclose(near.lo, [0.8, 0.1], atol=1e-6)
    np.testing.assert_allclose(near.hi, [0.1 + 0.9, 0.3], atol=1e-6)
    box = riac.plan(jax.random.key(0), riac.RiacParams(p_random=0.0, p_near_error=0.0).as_arrays(),
                    interests, USED, lo, hi, hl, he, hm)
    assert int(box.mode) == riac.INTEREST and int(box.region) == 5
    np.testing.assert_allclose(box.lo, lo[5])
    np.testing.assert_allclose(box.hi, hi[5])
    assert_jit_vmap(lambda k, i: riac.plan(k, riac.RiacParams().as_arrays(), i, USED, lo, hi, hl, he, hm),
                    jax.random.key(1), interests + 0.1)


def test_riac_params_defaults_and_validation():
    p = riac.RiacParams()
    assert (p.window, p.p_random, p.p_near_error, p.history) == (200, 0.20, 0.10, 201)
    assert (p.split_rule, p.max_region_size, p.min_region_size, p.min_range_ratio, p.discard_ratio) == (
        "riac", 200, 10, 1 / 6, 0.25)
    p.validate()
    with pytest.raises(ValueError, match="window"):
        riac.RiacParams(history=64).validate()
    with pytest.raises(ValueError, match="history"):
        riac.RiacParams(history=2).validate()
    with pytest.raises(ValueError, match="p_near_error"):
        riac.RiacParams(p_random=0.95, p_near_error=0.1).validate()
    bad = [({"history": 200}, r"max_region_size=200 out of range; must be a whole number in \[1, history − 1 = 199\]"),
           ({"max_region_size": 20.5}, "max_region_size=20.5"), ({"min_region_size": 0}, "min_region_size=0"),
           ({"min_region_size": 101}, r"min_region_size=101 out of range; must be a whole number ≥ 1 with 2 · "
                                      r"min_region_size ≤ max_region_size \+ 1"),
           ({"min_range_ratio": 0.5}, "min_range_ratio=0.5"), ({"discard_ratio": 1.0}, "discard_ratio=1.0"),
           ({"discard_ratio": -0.1}, "discard_ratio=-0.1"), ({"split_rule": "iac"}, "split_rule='iac' out of range")]
    for fields, message in bad:
        with pytest.raises(ValueError, match=message):
            riac.RiacParams(**fields).validate()
    # LPPA's trigger and guard read none of the four: a short history is allowed there
    riac.RiacParams(history=96, window=40, split_rule="lppa", max_region_size=500).validate()


# ---------------------------------------------------------------------------------------------------
# ALP-GMM: ALP against the nearest earlier neighbour

def filled_history(params, competence, capacity=None):
    h = alpgmm.empty_history(capacity or len(params), len(params[0]))
    for p, c in zip(params, competence):
        h = alpgmm.append(h, jnp.asarray(p, jnp.float32), jnp.asarray(c, jnp.float32))
    return h


def test_alp_is_against_the_nearest_earlier_neighbour_not_the_newest():
    h = filled_history([[0, 0], [1, 0], [0, 1], [0.2, 4]], [1.0, 2.0, 3.0, 4.0])
    alp, slot = alpgmm.nearest_alp(h, jnp.array([0.9, 0.1]), jnp.asarray(2.5))
    assert int(slot) == 1 and float(alp) == pytest.approx(0.5)
    alp, slot = alpgmm.nearest_alp(h, jnp.array([0.1, 0.9]), jnp.asarray(0.0))
    assert int(slot) == 2 and float(alp) == pytest.approx(3.0)   # absolute: a drop counts as progress
    # stored ALPs: each entry against the entries before it
    np.testing.assert_allclose(h.alp, [0.0, 1.0, 2.0, 1.0])      # (0.2, 4): nearest earlier (0, 1), |4 − 3|
    empty = alpgmm.empty_history(4, 2)
    alp, slot = alpgmm.nearest_alp(empty, jnp.zeros(2), jnp.asarray(3.0))
    assert float(alp) == 0.0 and int(slot) == -1
    # unwritten slots (zeros) are never a neighbour
    one = alpgmm.append(empty, jnp.array([1.0, 0.0]), jnp.asarray(2.0))
    alp, slot = alpgmm.nearest_alp(one, jnp.zeros(2), jnp.asarray(3.0))
    assert int(slot) == 0 and float(alp) == pytest.approx(1.0)
    assert_jit_vmap(alpgmm.nearest_alp, h, jnp.array([0.9, 0.1]), jnp.asarray(2.5))


def test_history_ring_buffer_and_fit_window():
    params = [[float(i), 0.0] for i in range(6)]
    h = filled_history(params, [0, 1, 3, 6, 10, 15], capacity=4)
    assert np.asarray(h.time).tolist() == [4, 5, 2, 3]
    data, mask = alpgmm.fit_data(h, 3)
    assert np.asarray(mask).all()
    np.testing.assert_allclose(np.asarray(data)[:, 0], [3, 4, 5])            # oldest first
    np.testing.assert_allclose(np.asarray(data)[:, -1], [3, 4, 5])           # ALP |c_t − c_{t−1}| (nearest = previous)
    short = filled_history(params[:2], [0, 1], capacity=4)
    data, mask = alpgmm.fit_data(short, 3)
    assert np.asarray(mask).tolist() == [False, True, True]
    skipped = alpgmm.append(short, jnp.array([9.0, 9.0]), jnp.asarray(5.0), jnp.asarray(False))
    assert int(skipped.n) == 2
    assert [bool(alpgmm.refit_due(jnp.asarray(n), 250)) for n in (0, 249, 250, 500, 501)] == [False, False, True, True, False]
    assert_jit_vmap(alpgmm.append, short, jnp.array([2.0, 0.0]), jnp.asarray(1.5), jnp.asarray(True))
    assert_jit_vmap(lambda h: alpgmm.fit_data(h, 3), h)
    assert_jit_vmap(lambda n: alpgmm.refit_due(n, 250), jnp.asarray(250))


# ---------------------------------------------------------------------------------------------------
# ALP-GMM: the mixture

def two_blobs(n=150, seed=0):
    """(2n, 3) rows (2 parameters, ALP): a low-ALP blob and a high-ALP blob."""
    rng = np.random.default_rng(seed)
    a = rng.normal([0.0, 0.0, 0.05], [0.3, 0.3, 0.02], (n, 3))
    b = rng.normal([3.0, 3.0, 0.60], [0.3, 0.3, 0.05], (n, 3))
    return jnp.asarray(np.concatenate([a, b]).astype(np.float32))


def test_em_recovers_two_blobs_and_bic_picks_two():
    data = two_blobs()
    mask = jnp.ones(len(data), bool)
    params = alpgmm.AlpGmmParams(k_max=5, criterion=alpgmm.BIC).as_arrays()
    mix, scores = jax.jit(alpgmm.fit_best)(jax.random.key(0), data, mask, params)   # compiled: EM iterates
    assert int(jnp.sum(mix.active)) == 2 and int(np.argmin(scores)) == 0
    order = np.argsort(np.asarray(mix.means)[:2, 0])
    np.testing.assert_allclose(np.asarray(mix.means)[order], [[0, 0, 0.05], [3, 3, 0.6]], atol=0.1)
    np.testing.assert_allclose(np.asarray(mix.weights)[:2], [0.5, 0.5], atol=0.01)
    assert float(jnp.sum(mix.weights)) == pytest.approx(1.0, abs=1e-5)


def test_em_matches_sklearn_likelihood():
    from sklearn.mixture import GaussianMixture
    data = two_blobs(seed=1)
    mix, loglik = jax.jit(alpgmm.fit_mixture, static_argnums=(4, 5))(jax.random.key(0), data, jnp.ones(len(data), bool),
                                                                      jnp.asarray(2), 4, 100, 1e-6)
    sk = GaussianMixture(2, covariance_type="full", random_state=0).fit(np.asarray(data))
    assert float(loglik) / len(data) == pytest.approx(sk.score(np.asarray(data)), abs=1e-3)
    assert alpgmm.n_parameters(2, 3) == sk._n_parameters()
    aic = alpgmm.information_criterion(loglik, jnp.asarray(2), 3, jnp.asarray(len(data)), alpgmm.AIC)
    bic = alpgmm.information_criterion(loglik, jnp.asarray(2), 3, jnp.asarray(len(data)), alpgmm.BIC)
    assert float(aic) == pytest.approx(sk.aic(np.asarray(data)), rel=1e-3)
    assert float(bic) == pytest.approx(sk.bic(np.asarray(data)), rel=1e-3)


def test_em_ignores_masked_rows():
    data = two_blobs(n=60)
    junk = jnp.concatenate([data, jnp.full((20, 3), 1e6)])
    mask = jnp.arange(len(junk)) < len(data)
    key = jax.random.key(3)
    fit = jax.jit(alpgmm.fit_mixture, static_argnums=(4, 5))      # compiled, not op by op: EM iterates
    a, la = fit(key, data, jnp.ones(len(data), bool), jnp.asarray(2), 3, 30, 1e-6)
    b, lb = fit(key, junk.at[-1].set(jnp.nan), mask, jnp.asarray(2), 3, 30, 1e-6)
    assert float(la) == pytest.approx(float(lb), rel=1e-4)
    np.testing.assert_allclose(np.sort(np.asarray(a.means)[:2, 0]), np.sort(np.asarray(b.means)[:2, 0]), atol=1e-3)


def test_mixture_functions_jit_vmap():
    data = two_blobs(n=20)
    mask = jnp.ones(len(data), bool)
    params = alpgmm.AlpGmmParams(k_max=3, em_iters=5).as_arrays()
    assert_jit_vmap(lambda k, d, m: alpgmm.fit_mixture(k, d, m, jnp.asarray(2), 3, 5, 1e-6), jax.random.key(0), data, mask,
                    eager=False)
    assert_jit_vmap(lambda k, d, m: alpgmm.fit_best(k, d, m, params), jax.random.key(0), data, mask, eager=False)
    mix, _ = alpgmm.fit_mixture(jax.random.key(0), data, mask, jnp.asarray(2), 3, 5, 1e-6)
    assert_jit_vmap(alpgmm.log_gaussian, data, mix.means, mix.covariances)
    assert_jit_vmap(lambda ll, k, n: alpgmm.information_criterion(ll, k, 3, n, alpgmm.AIC),
                    jnp.asarray(-10.0), jnp.asarray(2), jnp.asarray(40))
    assert_jit_vmap(lambda k: alpgmm.n_parameters(k, 3), jnp.asarray(2))


# ---------------------------------------------------------------------------------------------------
# ALP-GMM: choices

def hand_mixture(alps, active):
    k = len(alps)
    means = jnp.zeros((k, 3)).at[:, -1].set(jnp.asarray(alps, jnp.float32)).at[:, 0].set(jnp.arange(k) * 10.0)
    return alpgmm.Mixture(weights=jnp.full((k,), 1.0 / k), means=means,
                          covariances=jnp.broadcast_to(0.01 * jnp.eye(3), (k, 3, 3)),
                          active=jnp.asarray(active), fitted=jnp.asarray(True))


def test_component_choice_by_mean_alp():
    mix = hand_mixture([0.0, 0.1, 0.3, 5.0], [True, True, True, False])     # slot 3 is not fitted
    np.testing.assert_allclose(alpgmm.component_alp(mix), [0.0, 0.1, 0.3, 0.0])
    freq = np.bincount(draws(lambda k: alpgmm.choose_component(k, mix)), minlength=4) / N_DRAWS
    np.testing.assert_allclose(freq, [0.0, 0.25, 0.75, 0.0], atol=0.015)
    flat = hand_mixture([0.0, 0.0, 0.0, 1.0], [True, True, True, False])
    freq = np.bincount(draws(lambda k: alpgmm.choose_component(k, flat)), minlength=4) / N_DRAWS
    np.testing.assert_allclose(freq, [1 / 3, 1 / 3, 1 / 3, 0.0], atol=0.015)
    assert_jit_vmap(alpgmm.component_alp, mix)
    assert_jit_vmap(alpgmm.choose_component, jax.random.key(0), mix)


def test_random_share():
    mix = hand_mixture([0.1, 0.2], [True, True])
    share = draws(lambda k: alpgmm.use_random(k, 0.2, mix)).mean()
    assert share == pytest.approx(0.2, abs=0.015)
    unfitted = mix.replace(fitted=jnp.asarray(False))
    assert draws(lambda k: alpgmm.use_random(k, 0.0, unfitted), n=500).all()   # uniform until the first fit
    assert_jit_vmap(alpgmm.use_random, jax.random.key(0), jnp.asarray(0.2), mix)


def test_candidate_drawn_by_the_components_density():
    mix = hand_mixture([0.1, 0.2], [True, True])                 # component 1 centred at parameter (10, 0)
    cand = jnp.stack([jnp.linspace(-5, 15, 41), jnp.zeros(41)], -1)
    picks = draws(lambda k: alpgmm.choose_candidate(k, cand, mix, jnp.asarray(1)), n=2000)
    assert np.mean(np.asarray(cand)[picks, 0] == 10.0) > 0.95
    picks0 = draws(lambda k: alpgmm.choose_candidate(k, cand, mix, jnp.asarray(0)), n=2000)
    assert np.mean(np.asarray(cand)[picks0, 0] == 0.0) > 0.95
    assert_jit_vmap(alpgmm.choose_candidate, jax.random.key(0), cand, mix, jnp.asarray(1))


def test_plan_random_and_by_component():
    mix = hand_mixture([0.0, 1.0], [True, True])
    cand = jnp.stack([jnp.linspace(-5, 15, 41), jnp.zeros(41)], -1)
    never = alpgmm.AlpGmmParams(random_share=0.0).as_arrays()
    out = alpgmm.plan(jax.random.key(0), never, mix, cand)
    assert int(out.component) == 1 and not bool(out.random) and float(cand[out.index, 0]) == 10.0
    always = alpgmm.AlpGmmParams(random_share=1.0).as_arrays()
    out = alpgmm.plan(jax.random.key(0), always, mix, cand)
    assert bool(out.random) and int(out.index) == 0 and int(out.component) == -1
    assert_jit_vmap(lambda k, m, c: alpgmm.plan(k, alpgmm.AlpGmmParams().as_arrays(), m, c), jax.random.key(0), mix, cand)


def test_empty_mixture_is_unfitted_and_alpgmm_defaults():
    mix = alpgmm.empty_mixture(10, 6)
    assert mix.means.shape == (10, 7) and not bool(mix.fitted) and not bool(mix.active.any())
    p = alpgmm.AlpGmmParams()
    assert (p.random_share, p.fit_window, p.k_min, p.k_max, p.criterion) == (0.20, 250, 2, 3, alpgmm.AIC)
    # k_max by its rule: ≤ N / 2 free parameters on the N = 250 points of 6 features + ALP (36 k − 1 of them)
    assert alpgmm.sized_k_max(250, 7) == 3 and int(alpgmm.n_parameters(3, 7)) == 107 <= 125 < int(alpgmm.n_parameters(4, 7))
    assert alpgmm.sized_k_max(50, 3) == 2 and alpgmm.sized_k_max(5, 3) == 1
    p.validate(3000)
    with pytest.raises(ValueError, match="fit_window"):
        p.validate(100)
    with pytest.raises(ValueError, match="criterion"):
        alpgmm.AlpGmmParams(criterion="hqic").validate(3000)


def test_alpgmm_loop_under_scan_equals_steps():
    """A scan of append over a sequence equals step-by-step calls (the loop's shape)."""
    rng = np.random.default_rng(0)
    params = jnp.asarray(rng.normal(size=(12, 3)).astype(np.float32))
    comp = jnp.asarray(rng.random(12).astype(np.float32))
    h0 = alpgmm.empty_history(8, 3)
    scanned, _ = jax.lax.scan(lambda h, pc: (alpgmm.append(h, *pc), None), h0, (params, comp))
    stepped = h0
    for p, c in zip(params, comp):
        stepped = alpgmm.append(stepped, p, c)
    jax.tree.map(lambda a, b: np.testing.assert_allclose(np.asarray(a), np.asarray(b)), scanned, stepped)
