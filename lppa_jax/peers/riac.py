"""R-IAC, Robust Intelligent Adaptive Curiosity (Baranes & Oudeyer 2009), as pure functions over the
learner's region buffers (docs/design/peers.md).

What differs from LPPA (thesis §6.3–§6.4):

* **interest** of a region = |mean competence of the older half − mean competence of the newer half| of
  its last ``window`` scored interactions: the *absolute* derivative of competence, so a region where the
  forward model gets worse is as interesting as one where it gets better;
* **split** where the two children's interests differ most (LPPA: where the children's models predict
  best; IAC / variance: where the children's effects vary least);
* **multi-resolution**: a split parent keeps its node, and every new interaction is added to its leaf
  *and to all that leaf's ancestors* (``record``); regions are then chosen among *all* nodes of the tree,
  parents included, in proportion to their interest;
* **three action-selection modes** (``choose_mode``): a region by interest, then uniformly in it;
  uniformly in the whole action space; a region by interest, then near the interaction of that region
  whose prediction was worst (``near_error_box``).

Layout: the tree is ``regions.Regions`` as the learner keeps it (slots, ``parent``, ``used``, ``leaf``,
boxes); a region's history is a right-aligned, time-ordered index buffer into the run's memory like
``Regions.gamma``; competence values are gathered from a per-interaction memory column (the prediction
error, ``peers.prediction_error``) by the caller.  Splits are applied with ``splitting.apply_split`` (the
children inherit the parent's history on their side of the cut, in time order).  Everything is written for
one run and one interaction; batch axes are added with ``vmap`` by the caller.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from lppa_jax.peers.common import proportional_choice
from lppa_jax.regions import append_index, keep_indices
from lppa_jax.config_error import ConfigError

INTEREST, RANDOM, NEAR_ERROR = 0, 1, 2  # action-selection modes ("mode 1, 2, 3" of the paper)
MIN_VALUES = 3          # fewest competence values with an interest (the reference code's compute_alp: 0 below 3)
RIAC_RULE, LPPA_RULE = "riac", "lppa"   # RiacParams.split_rule: R-IAC's own split rule, or LPPA's trigger and guard
SPLIT_RULES = (RIAC_RULE, LPPA_RULE)


@struct.dataclass
class RiacParams:
    """R-IAC's parameters: numeric ones traced (they may differ between the rows of a vmapped batch), the
    node history's length and the split rule static.

    Sources in docs/design/peers.md ("Parameters", "R-IAC's own split rule").  ``split_rule`` "riac" (the
    default): a leaf splits once its history holds more than ``max_region_size`` interactions, inherited
    ones counted; a cut is admissible when both children hold at least ``min_region_size`` of them and each
    child's box is at least ``min_range_ratio`` of the initial regions' latent range in every dimension; when
    no cut is admissible the leaf forgets its oldest ⌊``max_region_size`` · ``discard_ratio``⌋ interactions.
    "lppa": LPPA's trigger and smallest child (``LearnerParams.split_threshold`` / ``min_child``), no range
    rule, nothing forgotten.
    """

    window: jax.Array = 200          # ζ: last scored interactions per region in the interest (≤ buffer length)
    p_random: jax.Array = 0.20       # mode 2: uniform action in the whole space
    p_near_error: jax.Array = 0.10   # mode 3: near the worst-predicted interaction of a chosen region
    near_spread: jax.Array = 0.10    # mode 3: half-width of the box around that interaction (latent units)
    max_region_size: jax.Array = 200   # a leaf holding more interactions splits ("riac" rule)
    min_region_size: jax.Array = 10    # smallest child, interactions of its history ("riac" rule)
    min_range_ratio: jax.Array = 1 / 6   # smallest child box per dimension, share of the initial range ("riac")
    discard_ratio: jax.Array = 0.25    # share of max_region_size forgotten when no cut is admissible ("riac")
    history: int = struct.field(pytree_node=False, default=201)   # scored interactions kept per node (static)
    split_rule: str = struct.field(pytree_node=False, default=RIAC_RULE)   # "riac" or "lppa" (static)

    def as_arrays(self) -> "RiacParams":
        i32, f32 = (lambda v: jnp.asarray(v, jnp.int32)), (lambda v: jnp.asarray(v, jnp.float32))
        return RiacParams(window=i32(self.window), p_random=f32(self.p_random), p_near_error=f32(self.p_near_error),
                          near_spread=f32(self.near_spread), max_region_size=i32(self.max_region_size),
                          min_region_size=i32(self.min_region_size), min_range_ratio=f32(self.min_range_ratio),
                          discard_ratio=f32(self.discard_ratio), history=self.history, split_rule=self.split_rule)

    def validate(self) -> "RiacParams":
        """ValueError naming the first out-of-range field (host-side, concrete values)."""
        import numpy as np
        if not isinstance(self.history, (int, np.integer)) or isinstance(self.history, bool) or self.history < MIN_VALUES:
            raise ConfigError(f"{{}} out of range; must be an integer ≥ {MIN_VALUES}",
                              ("riac params: history", repr(self.history)))
        if self.split_rule not in SPLIT_RULES:
            raise ConfigError("{} out of range; must be " + " or ".join(map(repr, SPLIT_RULES)),
                              ("riac params: split_rule", repr(self.split_rule)))
        buffer_len = int(self.history)
        v = {k: np.asarray(getattr(self, k)) for k in ("window", "p_random", "p_near_error", "near_spread",
                                                        "max_region_size", "min_region_size", "min_range_ratio",
                                                        "discard_ratio")}
        whole = lambda a: np.all(np.isfinite(a) & (np.floor(a) == a))
        checks = [
            ("window", np.all((v["window"] >= MIN_VALUES) & (v["window"] <= buffer_len)),
             f"in [{MIN_VALUES}, history={buffer_len}]"),
            ("p_random", np.all((v["p_random"] >= 0) & (v["p_random"] <= 1)), "in [0, 1]"),
            ("p_near_error", np.all((v["p_near_error"] >= 0) & (v["p_random"] + v["p_near_error"] <= 1)),
             "≥ 0 with p_random + p_near_error ≤ 1"),
            ("near_spread", np.all(np.isfinite(v["near_spread"]) & (v["near_spread"] > 0)), "finite and > 0"),
            ("max_region_size", whole(v["max_region_size"]) and np.all((v["max_region_size"] >= 1)
                                                                      & (v["max_region_size"] < buffer_len)),
             f"a whole number in [1, history − 1 = {buffer_len - 1}] (a leaf splits when its history holds more)"),
            ("min_region_size", whole(v["min_region_size"]) and np.all(
                (v["min_region_size"] >= 1) & (2 * v["min_region_size"] <= v["max_region_size"] + 1)),
             "a whole number ≥ 1 with 2 · min_region_size ≤ max_region_size + 1"),
            ("min_range_ratio", np.all((v["min_range_ratio"] >= 0) & (v["min_range_ratio"] < 0.5)), "in [0, 0.5)"),
            ("discard_ratio", np.all((v["discard_ratio"] >= 0) & (v["discard_ratio"] < 1)), "in [0, 1)"),
        ]
        if self.split_rule == LPPA_RULE:          # the learner's trigger and guard: the four are not read
            checks = checks[:4]
        for name, ok, allowed in checks:
            if not ok:
                raise ConfigError(f"{{}} out of range; must be {allowed}", (f"riac params: {name}", repr(v[name].tolist())))
        return self


# ---------------------------------------------------------------------------------------------------
# interest

def interest(competence: jax.Array, mask: jax.Array, window: jax.Array | int) -> jax.Array:
    """R-IAC's interest of a sequence: |mean of its older half − mean of its newer half| over its last
    min(n, window) values.

    competence (..., L) in time order (newest last); mask (..., L) bool: the entries that belong to the
    sequence (a right-aligned buffer, or a child's share of its parent's buffer; the entries in between
    may hold anything, NaN included).  With n = min(count, window) values, the newer half is the newest
    ⌊n/2⌋ and the older half the n − ⌊n/2⌋ before them.  Returns (...,) float32; 0 for fewer than
    ``MIN_VALUES`` (3, as the authors' code: two values would make the progress one difference of noise).
    """
    competence = jnp.asarray(competence, jnp.float32)
    mask = jnp.asarray(mask, bool)
    m = mask.astype(jnp.int32)
    count = jnp.sum(m, axis=-1, keepdims=True)
    age = count - jnp.cumsum(m, axis=-1)                       # entries of the sequence after this one
    n = jnp.minimum(count, jnp.asarray(window, jnp.int32)[..., None])
    half = n // 2
    newer = mask & (age < half)
    older = mask & (age >= half) & (age < n)
    mean_new = jnp.sum(jnp.where(newer, competence, 0.0), -1) / jnp.maximum(half[..., 0], 1)
    mean_old = jnp.sum(jnp.where(older, competence, 0.0), -1) / jnp.maximum(n[..., 0] - half[..., 0], 1)
    return jnp.where(n[..., 0] >= MIN_VALUES, jnp.abs(mean_old - mean_new), 0.0)


# ---------------------------------------------------------------------------------------------------
# split

@struct.dataclass
class SplitScores:
    gap: jax.Array            # (K,) |interest(low child) − interest(high child)|: the split criterion
    interest_low: jax.Array   # (K,)
    interest_high: jax.Array  # (K,)
    n_low: jax.Array          # (K,) int32 scored interactions on the low side (< value)
    n_high: jax.Array         # (K,) int32 on the high side (≥ value)


def split_scores(dims: jax.Array, values: jax.Array, latent: jax.Array, competence: jax.Array,
                 mask: jax.Array, window: jax.Array | int) -> SplitScores:
    """Scores of K candidate cuts of one region in one batched computation.

    dims, values (K,) (e.g. ``splitting.split_candidates``); latent (L, 2), competence (L,), mask (L,):
    the region's history buffer gathered from memory (time order).  Each child's interest is computed on
    its own share of the parent's history, in time order (what it would inherit).
    """
    high = jnp.take(latent, dims, axis=-1).T >= values[:, None]        # (K, L)
    low_mask = mask[None] & ~high
    high_mask = mask[None] & high
    i_low = interest(competence[None], low_mask, window)
    i_high = interest(competence[None], high_mask, window)
    return SplitScores(gap=jnp.abs(i_low - i_high), interest_low=i_low, interest_high=i_high,
                       n_low=jnp.sum(low_mask, -1).astype(jnp.int32), n_high=jnp.sum(high_mask, -1).astype(jnp.int32))


def choose_split(scores: SplitScores, min_child: jax.Array | int,
                 allowed: jax.Array | None = None) -> tuple[jax.Array, jax.Array]:
    """(index of the admissible candidate with the largest interest gap, whether any is admissible).

    Admissible: both children hold at least ``min_child`` scored interactions, and the candidate is
    ``allowed`` (K,) bool where given (``wide_enough``).  Ties go to the first.
    """
    ok = (scores.n_low >= min_child) & (scores.n_high >= min_child)
    if allowed is not None:
        ok = ok & jnp.asarray(allowed, bool)
    best = jnp.argmax(jnp.where(ok, scores.gap, -jnp.inf)).astype(jnp.int32)
    return best, jnp.any(ok)


def initial_span(lo: jax.Array, hi: jax.Array, used: jax.Array, parent: jax.Array) -> jax.Array:
    """(L,) the latent range of the initial regions together (the used slots without a parent): R-IAC's
    "initial range of each dimension", the space its trees start from.  lo, hi (R, L); used, parent (R,)."""
    root = (jnp.asarray(used, bool) & (parent < 0))[:, None]
    return (jnp.max(jnp.where(root, hi, -jnp.inf), axis=0) - jnp.min(jnp.where(root, lo, jnp.inf), axis=0))


def wide_enough(dims: jax.Array, values: jax.Array, lo: jax.Array, hi: jax.Array, span: jax.Array,
                ratio: jax.Array | float) -> jax.Array:
    """(K,) bool: the cut latent[dims[k]] = values[k] of the box [lo, hi] (L,) leaves both children at least
    ``ratio`` · ``span`` (L,) wide in every dimension (the other dimensions keep the box's width)."""
    width = (hi - lo)[None, :]                                              # (1, L)
    cut = jnp.arange(lo.shape[-1])[None, :] == dims[:, None]                # (K, L)
    low = jnp.where(cut, values[:, None] - lo[None, :], width)
    high = jnp.where(cut, hi[None, :] - values[:, None], width)
    least = jnp.asarray(ratio, jnp.float32) * span[None, :]
    return jnp.all((low >= least) & (high >= least), axis=-1)


def forget_oldest(buffer: jax.Array, n: jax.Array | int) -> jax.Array:
    """(H,) a right-aligned, time-ordered index buffer without its ``n`` oldest entries (all of them when it
    holds fewer), still right-aligned, −1 elsewhere."""
    filled = buffer >= 0
    rank = jnp.cumsum(filled.astype(jnp.int32))                             # 1 for the oldest entry
    return keep_indices(buffer, filled & (rank > n))


# ---------------------------------------------------------------------------------------------------
# multi-resolution bookkeeping

def ancestors(parent: jax.Array, node: jax.Array) -> jax.Array:
    """(R,) bool: ``node`` and every ancestor of it (follows ``Regions.parent``; −1 ends a chain)."""
    slots = parent.shape[-1]
    index = jnp.arange(slots, dtype=jnp.int32)

    def up(_, carry):
        mark, at = carry
        at = jnp.where(at >= 0, parent[jnp.maximum(at, 0)], -1)
        return mark | ((index == at) & (at >= 0)), at

    mark, _ = jax.lax.fori_loop(0, slots, up, (index == node, jnp.asarray(node, jnp.int32)))
    return mark


def record(history: jax.Array, parent: jax.Array, leaf: jax.Array, index: jax.Array,
           valid: jax.Array | bool = True) -> jax.Array:
    """(R, H) history buffers with memory row ``index`` appended to ``leaf`` and all its ancestors (when
    ``valid``): every node of the tree keeps the scored interactions that fall in its box."""
    mark = ancestors(parent, leaf) & jnp.asarray(valid, bool)
    appended = jax.vmap(append_index, (0, None))(history, jnp.asarray(index, history.dtype))
    return jnp.where(mark[:, None], appended, history)


# ---------------------------------------------------------------------------------------------------
# action selection

def choose_mode(key: jax.Array, p_random: jax.Array, p_near_error: jax.Array) -> jax.Array:
    """int32 mode: RANDOM with probability p_random, NEAR_ERROR with p_near_error, INTEREST otherwise."""
    u = jax.random.uniform(key)
    return jnp.where(u < p_random, RANDOM, jnp.where(u < p_random + p_near_error, NEAR_ERROR, INTEREST)).astype(jnp.int32)


def choose_region(key: jax.Array, interests: jax.Array, used: jax.Array) -> jax.Array:
    """Node drawn among all ``used`` nodes of the tree (leaves *and* split parents) with probability ∝
    interest; uniformly when every interest is 0."""
    return proportional_choice(key, interests, used)


def near_error_box(latent: jax.Array, error: jax.Array, mask: jax.Array, lo: jax.Array, hi: jax.Array,
                   spread: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(lo, hi) of the box of half-width ``spread`` around the latent point of the region's worst-predicted
    interaction (largest ``error`` among ``mask``), cut to the region's box [lo, hi]; the region's box
    itself when its history is empty.  latent (H, 2), error (H,), mask (H,)."""
    worst = jnp.argmax(jnp.where(mask, error, -jnp.inf))
    centre = latent[worst]
    any_ = jnp.any(mask)
    return (jnp.where(any_, jnp.clip(centre - spread, lo, hi), lo),
            jnp.where(any_, jnp.clip(centre + spread, lo, hi), hi))


@struct.dataclass
class Plan:
    """Where R-IAC's next action is to be drawn: sample uniformly from the action distribution in the
    latent box [lo, hi] (``regions.sample_in_box``); the box is unbounded in RANDOM mode."""

    mode: jax.Array    # () int32 INTEREST / RANDOM / NEAR_ERROR
    region: jax.Array  # () int32 node drawn (−1 in RANDOM mode); may be a split parent
    lo: jax.Array      # (L,) float32
    hi: jax.Array      # (L,) float32


def plan(key: jax.Array, params: RiacParams, interests: jax.Array, used: jax.Array, lo: jax.Array,
         hi: jax.Array, history_latent: jax.Array, history_error: jax.Array, history_mask: jax.Array) -> Plan:
    """One R-IAC choice (mode, node, sampling box).

    interests (R,), used (R,), lo / hi (R, L): the tree; history_* (R, H, L) / (R, H) / (R, H): each
    node's history gathered from memory (latent points, prediction errors, valid entries).
    """
    key_mode, key_region = jax.random.split(key)
    mode = choose_mode(key_mode, params.p_random, params.p_near_error)
    region = choose_region(key_region, interests, used)
    near_lo, near_hi = near_error_box(history_latent[region], history_error[region], history_mask[region],
                                      lo[region], hi[region], params.near_spread)
    inf = jnp.full(lo.shape[-1:], jnp.inf, jnp.float32)
    box_lo = jnp.where(mode == RANDOM, -inf, jnp.where(mode == NEAR_ERROR, near_lo, lo[region]))
    box_hi = jnp.where(mode == RANDOM, inf, jnp.where(mode == NEAR_ERROR, near_hi, hi[region]))
    return Plan(mode=mode, region=jnp.where(mode == RANDOM, -1, region).astype(jnp.int32), lo=box_lo, hi=box_hi)
