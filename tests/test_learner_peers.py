"""R-IAC and ALP-GMM inside the learner and the sweep (docs/design/peers.md): the thesis's strategies
compute the same numbers beside them, each peer chooses by its own rule, and a five-strategy toy sweep runs under both
drivers and resumes bit-identically.  The peers' core rules on hand-made data: tests/test_strategies_peers.py."""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from learner_fixtures import CONFIG, PARAMS as SWEEP_PARAMS, boot
from lppa_jax import experiment as ex, learner, names
from lppa_jax.worlds import toy
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.peers import alpgmm, hooks, riac
from lppa_jax.peers.alpgmm import AlpGmmParams
from lppa_jax.peers.common import competence
from lppa_jax.learner.ask_tell import split, split_due
from lppa_jax.peers.riac import RiacParams
from lppa_jax.regions import assign, subtree, to_latent
from lppa_jax.splitting import split_candidates
from lppa_jax.learner.strategies import THESIS
from lppa_jax.worlds.robot.action import sample_actions

ALL = tuple(range(5))                                 # lppa, random, variance, riac, alpgmm
PEER_CONFIG = dataclasses.replace(CONFIG, strategies=THESIS + (hooks.RIAC, hooks.ALPGMM))
# a node history ≥ the 80 loop steps; R-IAC's own split rule at this size (a leaf of more than 30 splits, children ≥ 5)
RIAC = RiacParams(window=40, history=96, max_region_size=30, min_region_size=5)
ALPGMM = AlpGmmParams(fit_window=20, k_max=3, em_iters=10)
PARAMS = dataclasses.replace(SWEEP_PARAMS, split_threshold=30)   # splits within the 80 steps for every strategy
STEPS = 80                                            # 120 bootstrap rows + 80 = CONFIG.memory_size − 60
I_LPPA, I_RIAC, I_ALPGMM = (PEER_CONFIG.index(n) for n in ("lppa", "riac", "alpgmm"))


def _batch(config, ids):
    own = {s.name: {"riac": RIAC, "alpgmm": ALPGMM}[s.name] for s in config.stateful}
    states = [learner.init(jax.random.key(0), config, boot(0), dataclasses.replace(PARAMS, strategy=s), own)
              for s in ids]
    return jax.tree.map(lambda *xs: jnp.stack(xs), *states)


def _loop(states, steps):
    ask, tell = jax.jit(learner.ask_runs), jax.jit(learner.tell_runs)
    # every row sees the same world noise: run r's outcome depends only on its own action
    world = jax.jit(jax.vmap(lambda key, a: toy.execute(key, a[None]), in_axes=(None, 0)))
    n = states.t.shape[0]
    for i in range(steps):
        actions, regions = ask(jax.random.split(jax.random.key(i), n), states)
        outcome = world(jax.random.key(1000 + i), actions)
        states = tell(states, actions, regions, jax.tree.map(lambda x: x[:, 0], outcome))
    return states


@pytest.fixture(scope="module")
def runs():
    """(five strategies with peer state, the thesis's three without) after the same 80 loop steps."""
    return _loop(_batch(PEER_CONFIG, ALL), STEPS), _loop(_batch(CONFIG, ALL[:3]), STEPS)


def _row(tree, r):
    return jax.tree.map(lambda x: x[r], tree)


def test_thesis_strategies_compute_the_same_numbers_beside_the_peers(runs):
    """LPPA, random and variance rows of a batch with peer state equal a batch without it, bit for bit, in
    every field the old state has (the peers' fields are extra leaves)."""
    peers, plain = runs
    assert plain.strategy_state == {} and plain.memory.error is None
    old = plain.replace(key=jax.random.key_data(plain.key))
    new = peers.replace(key=jax.random.key_data(peers.key), strategy_state={},
                        memory=peers.memory.replace(error=None))
    for (path, a), b in zip(jax.tree_util.tree_leaves_with_path(old), jax.tree.leaves(new)):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b)[:3], err_msg=jax.tree_util.keystr(path))
    assert int(np.asarray(plain.splits.n).sum()) > 0        # the comparison includes splits


def test_prediction_error_column_is_the_scored_predictions_error(runs):
    peers, _ = runs
    mem = jax.tree.map(np.asarray, peers.memory)
    assert np.all(mem.error[:, :120] == 0) and np.all(mem.error[~mem.scored] == 0)
    assert np.all(mem.error[mem.scored] > 0) and np.all(np.isfinite(mem.error))
    assert np.all(mem.error[mem.correct] < np.sqrt(2.0) * 1.0 + 1e-6)   # within one unit in position and tilt


def test_riac_records_each_interaction_to_its_leaf_and_every_ancestor(runs):
    peers, _ = runs
    s = _row(peers, I_RIAC)
    assert int(s.splits.n) >= 1
    hist, parent = np.asarray(s.strategy_state["riac"].history), np.asarray(s.regions.parent)
    rows = np.flatnonzero(np.asarray(s.memory.scored))
    for i in rows:                                        # nothing fell out: 80 rows ≤ 96 per node
        node = int(s.memory.region[i])
        while node >= 0:
            assert i in hist[node], (i, node)
            node = parent[node]
    for child in np.flatnonzero(parent >= 0):             # a parent's history holds its children's
        assert set(hist[child][hist[child] >= 0]) <= set(hist[parent[child]][hist[parent[child]] >= 0])
    # the leaves of the other strategies' rows got their R-IAC records too (harmless, never read)
    assert np.sum(np.asarray(peers.strategy_state["riac"].history) >= 0) > 0


def test_riac_asks_by_interest_over_the_whole_tree(runs):
    """Only one node has interest (its competence fell): with no random or near-error share every ask
    lands in its subtree; with random share 1 the action is the first uniform candidate."""
    peers, _ = runs
    s = _row(peers, I_RIAC)
    node = int(np.flatnonzero(np.asarray(s.regions.used) & ~np.asarray(s.regions.leaf))[0])   # a split parent
    hist = s.strategy_state["riac"].history[node]
    error = jnp.zeros_like(s.memory.error)
    entries = hist[hist >= 0]
    error = error.at[entries].set(jnp.linspace(2.0, 0.0, entries.shape[0]))   # only ``node``'s sequence varies
    others = jnp.asarray([n for n in range(s.regions.max_regions) if n != node])
    history = s.strategy_state["riac"].history.at[others].set(jnp.where(
        jnp.isin(s.strategy_state["riac"].history[others], entries), -1, s.strategy_state["riac"].history[others]))   # its rows only there
    s = s.replace(memory=s.memory.replace(error=error)).with_strategy_state("riac", s.strategy_state["riac"].replace(history=history))
    keys = jax.random.split(jax.random.key(7), 64)
    action_keys = jax.random.split(jax.random.key(8), 64)
    ask = jax.jit(jax.vmap(lambda k, ka, st: hooks.ask_riac(st.strategy_state["riac"], k, ka, st), (0, 0, None)))
    greedy = s.with_strategy_state("riac", s.strategy_state["riac"].replace(params=s.strategy_state["riac"].params.replace(p_random=jnp.float32(0.0),
                                                                             p_near_error=jnp.float32(0.0))))
    actions, regions = ask(keys, action_keys, greedy)
    below = np.flatnonzero(np.asarray(subtree(s.regions, node)))
    assert set(np.asarray(regions).tolist()) <= set(below.tolist())
    assert np.all(np.asarray(s.regions.leaf)[np.asarray(regions)])
    uniform = s.with_strategy_state("riac", s.strategy_state["riac"].replace(params=s.strategy_state["riac"].params.replace(p_random=jnp.float32(1.0))))
    actions, regions = ask(keys, action_keys, uniform)
    first = jax.vmap(lambda k: CONFIG.task.sample_actions(k, CONFIG.sample_attempts)[0])(action_keys)
    np.testing.assert_array_equal(np.asarray(actions), np.asarray(first))
    # and the learner's ask hands R-IAC rows to R-IAC, with LPPA's candidate key
    a, r = jax.jit(learner.ask)(keys[0], s)                                # compiled, not op by op
    want = jax.jit(hooks.ask_riac)(s.strategy_state["riac"], jax.random.fold_in(keys[0], I_RIAC), jax.random.split(keys[0])[1], s)
    np.testing.assert_array_equal(np.asarray(a), np.asarray(want[0]))
    assert int(r) == int(want[1])


def test_riac_cuts_by_the_interest_gap(runs):
    """For an R-IAC row the learner's best split is riac.choose_split of the candidates' interest gaps, among
    the cuts whose children hold ``min_region_size`` history entries and are ``min_range_ratio`` of the
    initial regions' range wide (its own rule), or ``min_child`` entries (``split_rule`` "lppa"); for an LPPA
    row the same state keeps LPPA's choice (the one a state without peers makes)."""
    s = _row(runs[0], I_RIAC)
    region = jnp.int32(0)
    members = s.regions.members[0]                                    # an initial region's rows as its history
    hist = jnp.concatenate([jnp.full((RIAC.history - members.shape[0],), -1, jnp.int32), members])
    error = jnp.asarray(np.random.default_rng(0).uniform(0, 3, s.memory.error.shape), jnp.float32)
    s = s.replace(memory=s.memory.replace(error=error)).with_strategy_state("riac", s.strategy_state["riac"].replace(history=s.strategy_state["riac"].history.at[0].set(hist)))
    best_split = jax.jit(learner.best_split)
    dim, value, ok = best_split(s, region)
    key = jax.random.fold_in(s.key, s.t)
    dims, values = split_candidates(key, s.regions.lo[0], s.regions.hi[0], CONFIG.n_cuts)
    rows = jnp.maximum(hist, 0)
    c = competence(error[rows], s.strategy_state["riac"].cap)
    scores = riac.split_scores(dims, values, s.memory.latent[rows], c, hist >= 0, RIAC.window)
    reg = s.regions
    wide = riac.wide_enough(dims, values, reg.lo[0], reg.hi[0], riac.initial_span(reg.lo, reg.hi, reg.used, reg.parent),
                            RIAC.min_range_ratio)
    best, want_ok = riac.choose_split(scores, RIAC.min_region_size, wide)
    assert bool(ok) == bool(want_ok) and int(dim) == int(dims[best]) and float(value) == float(values[best])
    assert not np.all(np.asarray(wide)) and bool(want_ok)          # the range rule refuses some candidates here
    g = s.strategy_state["riac"]
    by_lppa = s.with_strategy_state("riac", g.replace(params=g.params.replace(split_rule="lppa")))
    dim, value, ok = best_split(by_lppa, region)
    best, want_ok = riac.choose_split(scores, PARAMS.min_child)
    assert bool(ok) == bool(want_ok) and int(dim) == int(dims[best]) and float(value) == float(values[best])
    lppa = s.replace(params=s.params.replace(strategy=jnp.int32(I_LPPA)))
    plain = learner.init(jax.random.key(0), CONFIG, boot(0), PARAMS).replace(
        memory=lppa.memory.replace(error=None), regions=lppa.regions, t=lppa.t, key=lppa.key)
    assert [float(x) for x in best_split(lppa, region)] == [float(x) for x in best_split(plain, region)]


def _with_history(s, region, rows):
    """State ``s`` with R-IAC's history of ``region`` holding memory ``rows`` (time order), right-aligned."""
    g = s.strategy_state["riac"]
    rows = jnp.asarray(rows, jnp.int32)
    hist = jnp.concatenate([jnp.full((RIAC.history - rows.shape[0],), -1, jnp.int32), rows])
    return s.with_strategy_state("riac", g.replace(history=g.history.at[region].set(hist)))


def test_split_due_is_each_strategys_trigger(runs):
    """``split_due`` dispatches on the run's strategy: an R-IAC row (its own rule) is due when the
    leaf's history holds more than max_region_size = 30 entries, inherited ones counted, whatever it sampled; an
    LPPA row, and an R-IAC row under ``split_rule`` "lppa", when more than split_threshold = 30 interactions were
    sampled from it.  The hand-written rule decides 8 cases, met and missed, under jit and vmap."""
    peers, _ = runs
    s = _row(peers, I_RIAC)
    leaf = int(np.flatnonzero(np.asarray(s.regions.leaf))[0])
    rows = np.flatnonzero(np.asarray(s.memory.valid))[-40:]
    cases, want = [], []
    for strategy in (I_RIAC, I_LPPA):
        for n_hist, n_sampled in ((30, 31), (31, 30), (0, 0), (40, 40)):
            st = _with_history(s, leaf, rows[-n_hist:] if n_hist else rows[:0])
            st = st.replace(params=st.params.replace(strategy=jnp.int32(strategy)),
                            regions=st.regions.replace(n_sampled=st.regions.n_sampled.at[leaf].set(n_sampled)))
            cases.append(st)
            want.append(n_hist > RIAC.max_region_size if strategy == I_RIAC else n_sampled > PARAMS.split_threshold)
    batch = jax.tree.map(lambda *x: jnp.stack(x), *cases)
    got = jax.jit(jax.vmap(split_due, (0, None)))(batch, jnp.int32(leaf))
    assert np.asarray(got).tolist() == want == [False, True, False, True, True, False, False, True]
    assert [bool(jax.jit(split_due)(c, jnp.int32(leaf))) for c in cases] == want
    g = s.strategy_state["riac"]
    lppa_rule = [c.with_strategy_state("riac", c.strategy_state["riac"].replace(
        params=g.params.replace(split_rule="lppa"))) for c in cases[:4]]
    assert [bool(jax.jit(split_due)(c, jnp.int32(leaf))) for c in lppa_rule] == [True, False, False, True]
    assert [bool(jax.jit(hooks.riac_split_due)(c.strategy_state["riac"], c, jnp.int32(leaf))) for c in cases[:4]] == want[:4]


def test_riac_forgets_its_oldest_quarter_when_no_cut_is_admissible(runs):
    """A due split with no admissible cut (here no two children of 31 entries can both hold 16) leaves the tree
    as it was and, for an R-IAC row, drops the leaf's ⌊30 · 0.25⌋ = 7 oldest history entries (its 24 newest
    stay, in order); an LPPA row whose own split finds no cut keeps R-IAC's state as it was (R-IAC's rule is
    the R-IAC run's).  Under jit and vmap, and as ``hooks.riac_no_cut`` alone."""
    peers, _ = runs
    s = _row(peers, I_RIAC)
    leaf = int(np.flatnonzero(np.asarray(s.regions.leaf))[0])
    rows = np.flatnonzero(np.asarray(s.memory.valid))[-31:]
    st = _with_history(s, leaf, rows)
    g = st.strategy_state["riac"]
    st = st.with_strategy_state("riac", g.replace(params=g.params.replace(min_region_size=jnp.int32(16))))
    lppa = st.replace(params=st.params.replace(strategy=jnp.int32(I_LPPA), min_child=jnp.int32(10_000)))
    batch = jax.tree.map(lambda *x: jnp.stack(x), st, lppa)
    out = jax.jit(jax.vmap(split, (0, None)))(batch, jnp.int32(leaf))
    hist = np.asarray(out.strategy_state["riac"].history)
    want = np.full(RIAC.history, -1)
    want[-24:] = rows[7:]
    np.testing.assert_array_equal(hist[0, leaf], want)
    np.testing.assert_array_equal(hist[1], np.asarray(g.history))                  # the LPPA row's: untouched
    for i, before in enumerate((st, lppa)):
        for name in ("lo", "hi", "leaf", "used", "members", "n_nodes"):
            np.testing.assert_array_equal(np.asarray(getattr(out.regions, name))[i],
                                          np.asarray(getattr(before.regions, name)), err_msg=name)
        assert int(out.splits.n[i]) == int(before.splits.n)
    one = jax.jit(split)(st, jnp.int32(leaf))
    np.testing.assert_array_equal(np.asarray(one.strategy_state["riac"].history), hist[0])
    alone = jax.jit(hooks.riac_no_cut)(st.strategy_state["riac"], st, jnp.int32(leaf))
    np.testing.assert_array_equal(np.asarray(alone.history), hist[0])
    by_lppa = jax.jit(hooks.riac_no_cut)(g.replace(params=g.params.replace(split_rule="lppa")), st, jnp.int32(leaf))
    np.testing.assert_array_equal(np.asarray(by_lppa.history), np.asarray(g.history))


def test_alpgmm_refits_at_the_scheduled_steps_only(runs):
    peers, _ = runs
    g = peers.strategy_state["alpgmm"]
    # loop t = 120 … 199; windows of 20 complete at memory time 140, 160, 180, 200
    assert np.asarray(g.n_fits).tolist() == [0, 0, 0, 0, 4]
    assert np.asarray(g.fit_t).tolist() == [-1, -1, -1, -1, 200]
    s = _row(peers, I_ALPGMM)
    data, mask = alpgmm.fit_data(s.strategy_state["alpgmm"].history, ALPGMM.fit_window)
    key = jax.random.fold_in(jax.random.fold_in(s.key, hooks.ALPGMM_KEY), 200)
    want, _ = alpgmm.fit_best(key, data, mask, s.strategy_state["alpgmm"].params)
    for a, b in zip(jax.tree.leaves(want), jax.tree.leaves(s.strategy_state["alpgmm"].mixture)):
        np.testing.assert_allclose(np.asarray(a), np.asarray(b), rtol=1e-5, atol=1e-6)
    assert int(s.strategy_state["alpgmm"].history.n) == int(np.asarray(s.memory.scored).sum())   # every scored row, and only those


def test_alpgmm_asks_uniformly_before_its_first_fit_then_by_component():
    s = _row(_batch(PEER_CONFIG, (I_ALPGMM,)), 0)
    keys = jax.random.split(jax.random.key(3), 16)
    candidate_keys = jax.random.split(jax.random.key(4), 16)
    ask = jax.jit(jax.vmap(lambda k, kc, st: hooks.ask_alpgmm(st.strategy_state["alpgmm"], k, kc, st), (0, 0, None)))
    actions, regions = ask(keys, candidate_keys, s)
    first = jax.vmap(lambda k: CONFIG.task.sample_actions(k, CONFIG.sample_attempts)[0])(candidate_keys)
    np.testing.assert_array_equal(np.asarray(actions), np.asarray(first))
    # one narrow component at the features of a target action: every draw lands on the nearest candidate
    target = CONFIG.task.sample_actions(jax.random.key(99), 1)[0]
    mean = jnp.concatenate([hooks.features(target, s.scaler, REACH), jnp.ones((1,))])
    k = ALPGMM.k_max
    mixture = alpgmm.Mixture(weights=jnp.zeros(k).at[0].set(1.0), means=jnp.zeros((k, 7)).at[0].set(mean),
                             covariances=jnp.broadcast_to(1e-3 * jnp.eye(7), (k, 7, 7)),
                             active=jnp.arange(k) == 0, fitted=jnp.ones((), bool))
    s = s.with_strategy_state("alpgmm", s.strategy_state["alpgmm"].replace(mixture=mixture, params=s.strategy_state["alpgmm"].params.replace(random_share=jnp.float32(0.0))))
    actions, regions = ask(keys, candidate_keys, s)
    for key, action, region in zip(candidate_keys, np.asarray(actions), np.asarray(regions)):
        cand = CONFIG.task.sample_actions(key, CONFIG.sample_attempts)
        d = np.sum((np.asarray(hooks.features(cand, s.scaler, REACH)) - np.asarray(mean[:6])) ** 2, -1)
        np.testing.assert_array_equal(action, np.asarray(cand)[np.argmin(d)])
        assert region == int(assign(s.regions, to_latent(s.latent_map, jnp.asarray(action), REACH)))


def test_peer_strategy_needs_its_state():
    with pytest.raises(ValueError, match="strategy=3 out of range; must be an index into LearnerConfig.strategies"):
        learner.init(jax.random.key(0), CONFIG, boot(0), dataclasses.replace(PARAMS, strategy=I_RIAC))
    cfg = ex.ExperimentConfig(strategies=("lppa", "alpgmm"), n_interactions=200, n_bootstrap=120,
                              strategy_params={"alpgmm": AlpGmmParams(fit_window=500)})
    with pytest.raises(ValueError, match="strategies=lppa,alpgmm: alpgmm params: fit_window=500"):
        cfg.validate()
    assert ex.ExperimentConfig().strategies == ("lppa", "random", "variance")
    assert ex.ExperimentConfig().resolved_learner().stateful == ()


# --- the five strategies in one toy sweep -------------------------------------------------------------

SWEEP = ex.ExperimentConfig(n_seeds=1, strategies=names.STRATEGY_NAMES, n_interactions=200, n_bootstrap=120,
                            n_test=60, chunk=40, learner=CONFIG, params=SWEEP_PARAMS, hand=None,
                            strategy_params={"riac": dataclasses.replace(RIAC, history=64), "alpgmm": ALPGMM})


def _arrays(result):
    out = dict(ex.run_arrays(result))
    out["test_error"] = result.test_error
    states = result.states.replace(key=jax.random.key_data(result.states.key))
    for path, leaf in jax.tree_util.tree_leaves_with_path(states):
        out["states" + jax.tree_util.keystr(path)] = np.asarray(leaf)
    return out


def _assert_same(a, b):
    assert set(a) == set(b)
    for k in a:
        np.testing.assert_array_equal(np.asarray(a[k]), np.asarray(b[k]), err_msg=k)


class Killed(Exception):
    pass


@pytest.fixture(scope="module")
def sweep_scan():
    return ex.run_experiment(SWEEP, ex.JaxWorld(toy.execute))


def test_five_strategy_sweep_runs_and_summarises(sweep_scan):
    r = sweep_scan
    assert r.run_strategy.tolist() == list(ALL)
    assert np.all(np.isfinite(r.test_error))
    summary = ex.summarize(r)
    assert list(summary["strategies"]) == list(names.STRATEGY_NAMES)
    assert summary["strategies"]["alpgmm"]["peers"]["alpgmm_fits"] == [4]
    assert summary["strategies"]["lppa"]["peers"]["alpgmm_fits"] == [0]
    assert "memory_error" in ex.run_arrays(r)


def test_five_strategy_sweep_host_driver_equals_scan(sweep_scan):
    host = ex.run_experiment(SWEEP, toy.host_world(ex.world_key(SWEEP)))
    _assert_same(_arrays(host), _arrays(sweep_scan))


def test_the_verdicts_and_figures_find_every_strategys_rows(sweep_scan, tmp_path):
    """The results layer knows all five strategies (one name table, ``lppa_jax.registry``): Fig. 9.4, which
    draws every strategy of a sweep, once failed on R-IAC's rows."""
    from lppa_jax.results import verdicts
    from lppa_jax.results.plots.common import Run
    from lppa_jax.results.plots.exploration import fig_9_4

    arrays = ex.run_arrays(sweep_scan)
    assert [verdicts.strategy_rows(arrays, n).tolist() for n in names.STRATEGY_NAMES] == [[0], [1], [2], [3], [4]]
    run = Run(tmp_path, {"world": "toy", "bootstrap": 120}, ex.summarize(sweep_scan), {k: np.asarray(v) for k, v in arrays.items()})
    fig_9_4(run, tmp_path / "fig9_4.png")
    assert (tmp_path / "fig9_4.png").stat().st_size > 0


def test_five_strategy_sweep_resumes_bit_identically(sweep_scan, tmp_path):
    cfg = dataclasses.replace(SWEEP, checkpoint_every=40)

    def kill(done):
        if done >= 40:
            raise Killed

    with pytest.raises(Killed):
        ex.run_experiment(cfg, ex.JaxWorld(toy.execute), progress=kill, checkpoint_dir=str(tmp_path))
    resumed = ex.run_experiment(cfg, ex.JaxWorld(toy.execute), checkpoint_dir=str(tmp_path), resume=True,
                                report=lambda line: None)
    assert resumed.resumed_from == 160
    _assert_same(_arrays(resumed), _arrays(sweep_scan))


def test_config_digest_names_the_peers_parameters():
    """A sweep with a peer digests its parameters: a checkpoint of another R-IAC window is not continued."""
    from lppa_jax.driver.codec import config_digest
    assert config_digest(SWEEP) != config_digest(dataclasses.replace(
        SWEEP, strategy_params={"riac": RiacParams(window=30, history=64), "alpgmm": ALPGMM}))
