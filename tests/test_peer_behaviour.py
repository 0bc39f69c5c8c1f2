"""Known-answer checks of the two peers (docs/design/peers.md, "Like for like"): on a 2-D task with a
learnable half and a half where nothing can be learnt, each peer's sampling concentrates on the learnable
half, as in its paper.  The task is ours, the functions are the peers' own (``lppa_jax.peers``), each whole
loop one jitted ``lax.scan``.

The task: parameters in [−1, 1]²; on the learnable half (x < 0) competence rises with the visits made there,
c = 1 − exp(−v / 300) (plus a little noise), as a learner improving with practice; on the other half it does
not.  What "cannot be learnt" means follows each paper's own test: ALP-GMM's unfeasible tasks give a constant
(zero) reward, R-IAC's unlearnable regions give competence noise (R-IAC's interest averages over a window to
be robust to it; ALP-GMM's nearest-neighbour progress is not built for that case and is not asked to be)."""
import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.peers import alpgmm, riac
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.worlds.robot import effect as reach_effect
from lppa_jax.peers.common import competence, competence_cap

STEPS = 600
RATE = 300.0


def task(key, x, visits, noisy, rate=RATE):
    """(competence, visits after): the learnable half (x[0] < 0) improves with its visits; the other half
    gives 0 (``noisy`` False, ALP-GMM's unfeasible tasks) or uniform noise in [0, 1] (True, R-IAC's)."""
    learnable = x[0] < 0
    visits = visits + learnable.astype(jnp.int32)
    noise = jax.random.uniform(key)
    c_learn = 1.0 - jnp.exp(-visits / rate) + 0.02 * (noise - 0.5)
    return jnp.where(learnable, c_learn, jnp.where(noisy, noise, 0.0)), visits


@jax.jit
def alpgmm_loop(key):
    """(STEPS, 2) parameters ALP-GMM drew, (STEPS,) whether its mixture was fitted when it drew them."""
    params = alpgmm.AlpGmmParams(fit_window=50, k_max=alpgmm.sized_k_max(50, 3), em_iters=30).as_arrays()
    history = alpgmm.empty_history(STEPS, 2)
    mixture = alpgmm.empty_mixture(params.k_max, 2)

    def step(carry, key):
        history, mixture, visits = carry
        k_cand, k_plan, k_task, k_fit = jax.random.split(key, 4)
        candidates = jax.random.uniform(k_cand, (64, 2), minval=-1.0, maxval=1.0)
        x = candidates[alpgmm.plan(k_plan, params, mixture, candidates).index]
        c, visits = task(k_task, x, visits, False)
        fitted = mixture.fitted
        history = alpgmm.append(history, x, c)
        data, mask = alpgmm.fit_data(history, params.fit_window)
        refit, _ = alpgmm.fit_best(k_fit, data, mask, params)
        mixture = jax.tree.map(lambda a, b: jnp.where(alpgmm.refit_due(history.n, params.fit_window), a, b),
                               refit, mixture)
        return (history, mixture, visits), (x, fitted)

    _, (xs, fitted) = jax.lax.scan(step, (history, mixture, jnp.zeros((), jnp.int32)), jax.random.split(key, STEPS))
    return xs, fitted


@jax.jit
def riac_loop(key):
    """(STEPS, 2) parameters R-IAC drew on a fixed tree (the root, its learnable child x < 0 and its noisy
    child x ≥ 0), every draw recorded in its leaf and the root, as ``riac.record`` does."""
    params = riac.RiacParams().as_arrays()         # its defaults: ζ = 200, modes 70 / 20 / 10 %
    parent = jnp.array([-1, 0, 0], jnp.int32)
    used = jnp.ones(3, bool)
    lo = jnp.array([[-1.0, -1.0], [-1.0, -1.0], [0.0, -1.0]])
    hi = jnp.array([[1.0, 1.0], [0.0, 1.0], [1.0, 1.0]])
    memory_c = jnp.zeros((STEPS,), jnp.float32)
    memory_x = jnp.zeros((STEPS, 2), jnp.float32)
    history = jnp.full((3, 256), -1, jnp.int32)

    def step(carry, inp):
        t, key = inp
        history, memory_c, memory_x, visits = carry
        k_plan, k_x, k_task = jax.random.split(key, 3)
        mask = history >= 0
        rows = jnp.maximum(history, 0)
        interests = riac.interest(memory_c[rows], mask, params.window)
        plan = riac.plan(k_plan, params, interests, used, lo, hi, memory_x[rows], -memory_c[rows], mask)
        box_lo, box_hi = jnp.maximum(plan.lo, -1.0), jnp.minimum(plan.hi, 1.0)
        x = jax.random.uniform(k_x, (2,), minval=box_lo, maxval=box_hi)
        c, visits = task(k_task, x, visits, True)
        history = riac.record(history, parent, jnp.where(x[0] < 0, 1, 2), t)
        return (history, memory_c.at[t].set(c), memory_x.at[t].set(x), visits), x

    carry = (history, memory_c, memory_x, jnp.zeros((), jnp.int32))
    _, xs = jax.lax.scan(step, carry, (jnp.arange(STEPS), jax.random.split(key, STEPS)))
    return xs


def test_alpgmm_concentrates_on_the_learnable_half_after_its_first_fit():
    """Five seeds: after the first fit, well over half of ALP-GMM's draws land on the learnable half (its 20 %
    random share alone would put half of those there); before it, draws are uniform."""
    shares = []
    for seed in range(5):
        xs, fitted = map(np.asarray, alpgmm_loop(jax.random.key(seed)))
        assert fitted[:50].sum() == 0 and fitted[50:].all()        # the first fit after N = 50 draws
        shares.append(np.mean(xs[fitted, 0] < 0))
    assert min(shares) > 0.6 and np.mean(shares) > 0.7, shares


def test_riac_concentrates_on_the_learnable_half_and_not_on_noise():
    """Five seeds, R-IAC's default parameters: once its windows have filled (after 200 draws), most of its
    draws land on the learnable half, although the noisy half's competence varies far more from one draw to
    the next.  Its interest is |older − newer mean| over ζ = 200 values, so noise averages out (a window-mean
    fluctuation of ≈ 0.29 · √(2/100) · 0.8 ≈ 0.03) while practice shows (≈ 100 visits / 300 ≈ 0.3 early).
    Proportional choice among all three nodes (the root's draws are uniform) and the 20 % random mode keep
    the share well below 1: 0.66–0.74 measured on 2026-12-21.  (With ζ = 40 the two interests are alike,
    ≈ 0.07 each, and R-IAC prefers neither half: 0.44–0.49, measured the same day.)"""
    shares = [np.mean(np.asarray(riac_loop(jax.random.key(seed)))[200:, 0] < 0) for seed in range(5)]
    assert min(shares) > 0.6 and np.mean(shares) > 0.65, shares


def test_riac_splits_between_the_learnable_and_the_noisy_half():
    """A region whose history mixes the two halves is cut where the children's interests differ most: at the
    boundary x = 0, not elsewhere (candidate cuts at x = −0.5, 0, 0.5 and y = 0)."""
    rng = np.random.default_rng(0)
    x = rng.uniform(-1, 1, (200, 2)).astype(np.float32)
    learn = x[:, 0] < 0
    c = np.where(learn, 1 - np.exp(-np.cumsum(learn) / 30.0), rng.uniform(size=200)).astype(np.float32)
    dims, values = jnp.array([0, 0, 0, 1]), jnp.array([-0.5, 0.0, 0.5, 0.0])
    scores = riac.split_scores(dims, values, jnp.asarray(x), jnp.asarray(c), jnp.ones(200, bool), 200)
    best, ok = riac.choose_split(scores, 10)
    assert bool(ok) and int(best) == 1, np.asarray(scores.gap)


def test_competence_is_the_clipped_error_map():
    e = jnp.array([0.0, 0.5, 1.0, 2.0, 50.0])
    np.testing.assert_allclose(np.asarray(competence(e, 2.0)), [1.0, 0.75, 0.5, 0.0, 0.0])
    np.testing.assert_allclose(np.asarray(jax.jit(jax.vmap(competence))(e[None].repeat(2, 0), jnp.array([1.0, 4.0]))),
                               [[1.0, 0.5, 0.0, 0.0, 0.0], [1.0, 0.875, 0.75, 0.5, 0.0]])
    errors = np.arange(101, dtype=np.float32)
    cap = jax.jit(competence_cap)
    assert float(cap(errors, np.ones(101, bool))) == 95.0
    assert float(cap(errors, errors < 50)) == np.float32(np.percentile(np.arange(50), 95))
    assert float(cap(np.zeros(3), np.ones(3, bool))) == 1.0 and float(cap(errors, np.zeros(101, bool))) == 1.0
    np.testing.assert_allclose(np.asarray(jax.vmap(cap)(np.stack([errors, 2 * errors]), np.ones((2, 101), bool))),
                               [95.0, 190.0])


def test_the_learners_cap_is_the_percentile_of_its_bootstrap_in_sample_errors():
    """``learner.init`` gives both peers the run's e_cap: the 95th percentile of the in-sample prediction
    errors of the two initial regions' models (fitted on the bootstrap, weight 1), in tolerance units."""
    import dataclasses
    import sys

    sys.path.insert(0, "tests")
    from learner_fixtures import CONFIG, PARAMS, boot
    from lppa_jax import effects, learner
    from lppa_jax import forward_model as fm
    from lppa_jax.peers import prediction_error

    from lppa_jax.peers.hooks import ALPGMM, RIAC
    from lppa_jax.learner.strategies import THESIS

    cfg = dataclasses.replace(CONFIG, strategies=THESIS + (RIAC, ALPGMM))
    state = learner.init(jax.random.key(0), cfg, boot(0), dataclasses.replace(PARAMS, boot_weight=0.0),
                         {"alpgmm": alpgmm.AlpGmmParams(fit_window=20)})
    errors = []
    for r in range(2):
        rows, mask, target = (np.asarray(a) for a in learner.region_data(state, r))
        design = fm.design_matrix(state.memory.actions[rows], state.scaler, REACH)
        model = fm.fit(design, target, mask.astype(np.float32), state.params.ridge)
        e = prediction_error(fm.predict(model, design), target, cfg.task.units())
        errors.append(np.asarray(e)[mask])
    want = np.percentile(np.concatenate(errors), 95)
    own = state.strategy_state
    assert float(own["riac"].cap) == float(own["alpgmm"].cap) and 0 < float(own["riac"].cap) < np.inf
    np.testing.assert_allclose(float(own["riac"].cap), want, rtol=1e-5)


# ---------------------------------------------------------------------------------------------------
# Inside the learner: both peers as strategies of ``learner.ask`` / ``learner.tell`` (their competence from the
# learner's own predictions, their regions the learner's tree: R-IAC's grown by its own split rule, a leaf of more
# than 200 history entries, inherited ones counted, children of at least 10, ALP-GMM's by LPPA's trigger), on a 2-D
# task of three kinds.  One jitted, vmapped scan over the rows of ``ROWS``, compiled once for the three kinds.

import dataclasses  # noqa: E402

from lppa_jax import bootstrap as lppa_bootstrap  # noqa: E402
from lppa_jax import effects as lppa_effects  # noqa: E402
from lppa_jax import learner  # noqa: E402
from lppa_jax import task as lppa_task  # noqa: E402
from lppa_jax.outcome import Outcome  # noqa: E402
from lppa_jax.peers.alpgmm import AlpGmmParams, sized_k_max  # noqa: E402
from lppa_jax.peers.hooks import ALPGMM, RIAC  # noqa: E402
from lppa_jax.peers.riac import RiacParams  # noqa: E402
from lppa_jax.learner.strategies import THESIS  # noqa: E402
import pytest  # noqa: E402

IN_BOOT, IN_STEPS, SEEDS = 200, 800, 4
SWITCH = IN_BOOT + IN_STEPS // 2        # memory time at which the moving task changes
KINDS = ("noise", "constant", "moving")


@dataclasses.dataclass(frozen=True)
class Halves(lppa_task.Task):
    """Actions in [−1, 1]², features = actions, a 2-D effect (position part only, 0.1 per unit); the bootstrap's
    family rule is the effect's first component."""

    family_threshold = 0.0
    effect_size = 2

    def sample_actions(self, key, n):
        return jax.random.uniform(key, (n, 2), minval=-1.0)

    def units(self):
        return lppa_effects.EffectUnits(position=0.1, tilt=1.0, n_rotation=0)

    def family_score(self, e):
        return e[:, 0]


HALVES = Halves()


def halves_world(kind, key, a, t):
    """The effect of actions ``a`` (..., 2) at memory time ``t`` on task ``KINDS[kind]`` (``kind`` may be traced).
    ``noise``: the left half (x < 0) is a wavy map of y, learnable only as the tree refines it (each leaf's model
    is linear), the right half uniform noise of the same amplitude; ``constant``: the same left half, the right
    half always 0 (nothing to learn); ``moving``: two linear maps, the left fixed, the right replaced by another
    at ``SWITCH``."""
    x, y = a[..., 0], a[..., 1]
    left = (x < 0)[..., None]
    wavy = jnp.stack([jnp.sin(4 * y), jnp.cos(4 * y)], -1)
    noise = jax.random.uniform(key, a.shape, minval=-1.0, maxval=1.0)
    before, after = jnp.stack([y + 2.0, -x], -1), jnp.stack([-y - 2.0, x + 1.0], -1)
    moving = kind == KINDS.index("moving")
    right = jnp.where(kind == KINDS.index("noise"), noise,
                      jnp.where(moving, jnp.where(t >= SWITCH, after, before), 0.0))
    effect = jnp.where(left, jnp.where(moving, jnp.stack([x + y, x - y], -1), wavy), right)
    return Outcome(effect=effect, valid=jnp.ones(a.shape[:-1], bool))


IN_CONFIG = learner.LearnerConfig(memory_size=IN_BOOT + IN_STEPS, max_regions=16, capacity=320, gamma_len=40,
                                  sample_attempts=64, world=HALVES, strategies=THESIS + (RIAC, ALPGMM))
PEER_PARAMS = {"riac": RiacParams(),                                   # its defaults: ζ = 200, its own split rule
               "alpgmm": AlpGmmParams(fit_window=50, k_max=sized_k_max(50, 3), em_iters=30)}
# R-IAC rows whose children must be 0.3 of the initial range wide (its default: 1/6): their leaves soon admit no
# cut, so the forgetting of the oldest quarter happens inside the learner too (the ratio is traced: no recompile)
NARROW = dataclasses.replace(PEER_PARAMS["riac"], min_range_ratio=0.3)
IN_PARAMS = dict(min_child=15, split_threshold=100)                   # LPPA's trigger, for the ALP-GMM rows
# (strategy, R-IAC's parameters, seeds) of the batch's rows, in order: R-IAC, ALP-GMM, R-IAC with NARROW (two seeds)
ROWS = (("riac", PEER_PARAMS["riac"], SEEDS), ("alpgmm", PEER_PARAMS["riac"], SEEDS), ("riac", NARROW, SEEDS // 2))
NARROW_ROWS = range(2 * SEEDS, 2 * SEEDS + SEEDS // 2)


@jax.jit
def in_learner_loop(batch, keys, kind):
    """(final states, (R, IN_STEPS, 2) actions) of the runs ``batch`` on task ``kind`` (traced)."""
    def run(state, key):
        def step(st, k):
            key_ask, key_world = jax.random.split(k)
            action, region = learner.ask(key_ask, st)
            outcome = jax.tree.map(lambda v: v[0], halves_world(kind, key_world, action[None], st.t))
            return learner.tell(st, action, region, outcome), action
        return jax.lax.scan(step, state, jax.random.split(key, IN_STEPS))
    return jax.vmap(run)(batch, keys)


def in_learner_runs(kind):
    """{peer: (SEEDS, IN_STEPS) bool: each loop action on the left half}, and the final states (rows: ``ROWS``;
    the bootstrap of seed s shared by all three kinds of row) on task ``kind``."""
    k = KINDS.index(kind)
    states = []
    for name, riac_params, seeds in ROWS:
        for seed in range(seeds):
            first = HALVES.sample_actions(jax.random.key(seed), IN_BOOT)
            outcome = jax.tree.map(np.asarray, halves_world(k, jax.random.key(1000 + seed), first, 0))
            boot = lppa_bootstrap.bootstrap(np.asarray(first), outcome, seed=seed, world=HALVES)
            params = learner.LearnerParams(**IN_PARAMS, strategy=IN_CONFIG.index(name))
            states.append(learner.init(jax.random.key(seed), IN_CONFIG, boot, params,
                                       {**PEER_PARAMS, "riac": riac_params}))
    batch = jax.tree.map(lambda *x: jnp.stack(x), *states)
    final, actions = in_learner_loop(batch, jax.random.split(jax.random.key(7), len(states)), jnp.int32(k))
    left = np.asarray(actions[..., 0] < 0)
    return {"riac": left[:SEEDS], "alpgmm": left[SEEDS:2 * SEEDS]}, final


def quarters(left):
    """(SEEDS, 4): the left half's share of each quarter of the loop."""
    return np.stack([w.mean(axis=1) for w in np.array_split(left, 4, axis=1)], axis=1)


@pytest.fixture(scope="module")
def noise_half():
    return in_learner_runs("noise")


@pytest.fixture(scope="module")
def constant_half():
    return in_learner_runs("constant")


@pytest.fixture(scope="module")
def moving_half():
    return in_learner_runs("moving")


def riac_replay(state, params=RiacParams()):
    """R-IAC's split rule replayed by hand from one run's record (its memory: which leaf each scored loop
    interaction was told to; its split log; its final tree): every node's history (the last ``history`` rows
    told to it or a descendant), a leaf due when its history holds more than ``max_region_size``; a due leaf
    either split as logged (its children then take their side of its history, time order kept) or, with no
    split logged at that time, forgot its ⌊max_region_size · discard_ratio⌋ oldest rows.  Returns the histories
    ({slot: rows}) and one event per trigger: (time, leaf, history size, rows told to the leaf since it was made,
    children's sizes or None for a forgetting)."""
    mem, reg, log = state.memory, state.regions, state.splits
    scored, told, latent = np.asarray(mem.scored), np.asarray(mem.region), np.asarray(mem.latent)
    parent = np.asarray(reg.parent)
    splits = {int(t): i for i, t in enumerate(np.asarray(log.t)[: int(log.n)])}
    hist = {r: [] for r in range(len(parent))}
    own = {r: 0 for r in range(len(parent))}
    nodes = int(np.sum(np.asarray(reg.used) & (parent < 0)))             # the initial regions
    drop = int(np.floor(np.float32(params.max_region_size) * np.float32(params.discard_ratio)))
    events = []
    for i in np.flatnonzero(scored):
        leaf = node = int(told[i])
        while node >= 0:
            hist[node] = (hist[node] + [int(i)])[-params.history:]
            node = int(parent[node])
        own[leaf] += 1
        if len(hist[leaf]) <= params.max_region_size or nodes + 2 > len(parent):
            assert int(i) not in splits, i
            continue
        if int(i) in splits:
            k = splits[int(i)]
            assert int(log.parent[k]) == leaf
            d, v = int(log.dim[k]), np.float32(log.value[k])
            lo_c, hi_c = (int(c) for c in np.asarray(log.children[k]))
            hist[lo_c] = [r for r in hist[leaf] if latent[r, d] < v]
            hist[hi_c] = [r for r in hist[leaf] if latent[r, d] >= v]
            events.append((int(i), leaf, len(hist[leaf]), own[leaf], (len(hist[lo_c]), len(hist[hi_c]))))
            nodes += 2
        else:
            events.append((int(i), leaf, len(hist[leaf]), own[leaf], None))
            hist[leaf] = hist[leaf][drop:]
    return hist, events


@pytest.mark.parametrize("kind", KINDS)
def test_in_the_learner_riac_splits_by_its_own_rule(kind, request):
    """Every R-IAC run's tree is the one its own rule grows, replayed by hand (``riac_replay``): the final
    histories of every node equal the replay's, entry for entry, so each split came when the told leaf's history
    reached 201 (> 200), inherited entries counted, and each due leaf without an admissible cut forgot its 50
    oldest.  Every split's children hold ≥ 10 entries and are ≥ 1/6 (``NARROW``: 0.3) of the initial regions'
    range wide; on each task some leaf split with fewer than 201 interactions of its own (its inherited ones
    counted), and only ``NARROW`` leaves forgot (its default's leaves here always find a cut)."""
    _, final = request.getfixturevalue(f"{kind}_half")
    inherited, forgot = [], []
    for r in [*range(SEEDS), *NARROW_ROWS]:
        params = NARROW if r in NARROW_ROWS else PEER_PARAMS["riac"]
        s = jax.tree.map(lambda x: x[r], final)
        hist, events = riac_replay(s, params)
        got = np.asarray(s.strategy_state["riac"].history)
        for slot, rows in hist.items():
            assert got[slot][got[slot] >= 0].tolist() == rows, (r, slot)
        splits = [e for e in events if e[4] is not None]
        assert len(splits) == int(s.splits.n) >= 2, events
        reg = s.regions
        span = np.asarray(riac.initial_span(reg.lo, reg.hi, reg.used, reg.parent))
        width = np.asarray(reg.hi - reg.lo)[np.asarray(s.splits.children)[: int(s.splits.n)]]   # (S, 2, L)
        assert np.all(width >= np.float32(params.min_range_ratio) * span - 1e-6), (r, width, span)
        for t, leaf, size, told, children in splits:
            assert size == 201 and min(children) >= 10 and sum(children) == 201, (r, t, children)
            inherited.append(told < 201)
        forgot += [r in NARROW_ROWS for e in events if e[4] is None]
    assert any(inherited), inherited
    assert all(forgot), forgot


def test_in_the_learner_riac_forgets_where_no_cut_is_admissible(noise_half, constant_half, moving_half):
    """Across the three tasks some ``NARROW`` leaf of R-IAC was due with no admissible cut and forgot its oldest
    50 inside the learner (replayed entry for entry by the test above)."""
    events = [e for _, final in (noise_half, constant_half, moving_half) for r in NARROW_ROWS
              for e in riac_replay(jax.tree.map(lambda x: x[r], final), NARROW)[1]]
    assert any(e[4] is None for e in events), events


def test_in_the_learner_both_peers_split_and_score_every_interaction(noise_half):
    """The peers' competence is the learner's own prediction error (every loop interaction scored, finite), and
    both trees grow: R-IAC's by its own rule, ALP-GMM's at LPPA's trigger (more than 100 interactions told to a
    leaf)."""
    _, final = noise_half
    error = np.asarray(final.memory.error)[:, IN_BOOT:]
    assert np.all(np.isfinite(error)) and np.all(np.asarray(final.memory.scored)[:, IN_BOOT:])
    assert np.all(np.asarray(final.splits.n) >= 2), np.asarray(final.splits.n)
    assert np.all(np.asarray(final.strategy_state["alpgmm"].n_fits)[SEEDS:2 * SEEDS] == IN_STEPS // 50)


def test_in_the_learner_riac_moves_to_the_learnable_half_and_away_from_noise(noise_half):
    """R-IAC (ζ = 200, its own split rule) against a noise half of the same amplitude: in the last quarter of the
    loop more than half of every seed's interactions are on the learnable half, and more than in the first quarter
    on average (measured 2026-12-25 on these seeds: 0.52 → 0.61 over the seeds' mean; each seed's last quarter
    0.57–0.67)."""
    q = quarters(noise_half[0]["riac"])
    assert np.all(q[:, 3] > 0.5) and q[:, 3].mean() > q[:, 0].mean() + 0.04, np.round(q, 2)


def test_in_the_learner_alpgmm_goes_to_the_noise(noise_half):
    """ALP-GMM against the same noise half does not prefer the learnable half (docs/design/peers.md: its ALP,
    |c − c of the nearest earlier draw|, is large between two noise draws whether or not anything is learnt):
    the learnable half's share over the second half of the loop stays below one half on the seeds' mean
    (measured 2026-12-25: 0.33–0.44 per seed)."""
    q = quarters(noise_half[0]["alpgmm"])
    assert q[:, 2:].mean() < 0.5, np.round(q, 2)


def test_in_the_learner_both_peers_leave_an_unlearnable_constant_half(constant_half):
    """Against a half whose effect is always 0 (learnt from the bootstrap, no progress left), both peers put more
    than 0.6 of their second-half interactions on the learnable half on the seeds' mean, and ALP-GMM more once its
    mixture is fitted than in the loop's first eighth (measured 2026-12-25, second half per seed: R-IAC 0.46–0.81,
    0.65 on the mean; ALP-GMM 0.69, 0.72, 0.79 and 0.50: one seed of four at even)."""
    left, _ = constant_half
    for name in ("riac", "alpgmm"):
        second = left[name][:, IN_STEPS // 2:].mean(axis=1)
        assert second.mean() > 0.6, (name, np.round(second, 2))
    a = left["alpgmm"]
    assert a[:, IN_STEPS // 2:].mean() > a[:, : IN_STEPS // 8].mean(), np.round(quarters(a), 2)


def test_in_the_learner_both_peers_turn_to_the_half_that_changed(moving_half):
    """Two linear maps learnt from the bootstrap; halfway through the loop the right half's map is replaced.  Its
    competence drops, which both peers' absolute progress counts, and every seed of both puts a smaller share on
    the unchanged left half in the last three eighths than in the two eighths before the change (measured
    2026-12-25: R-IAC 0.50 → 0.25, ALP-GMM 0.50 → 0.32 on the seeds' mean; R-IAC's closest seed 0.26 → 0.23)."""
    left, _ = moving_half
    for name in ("riac", "alpgmm"):
        e = np.stack([w.mean(axis=1) for w in np.array_split(left[name], 8, axis=1)], axis=1)
        before, after = e[:, 2:4].mean(axis=1), e[:, 5:].mean(axis=1)
        assert np.all(after < before), (name, np.round(e, 2))
