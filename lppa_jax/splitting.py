"""Region partitioning (thesis §6.4): 60 candidate cuts scored in one batched computation.

When more interactions were sampled from a region than the split threshold (``Regions.n_sampled``), 30
cut values are drawn uniformly inside its box in each of the 2 latent dimensions (each of the L, for a latent
space of another dimension).  For each candidate the
parent's interactions (all it owns, bootstrap and inherited ones included) are divided by the cut, one
ridge model is fitted per child on its share, and the pair is scored by the accuracy over all the parent's
interactions, each predicted by its own child's model (on the data it was fitted to, §6.4).
Ties in accuracy (it is a count) are broken by the lower mean squared scaled error.  The variance
strategy instead minimises the size-weighted variance of the children's scaled effects (IAC).

A candidate is admissible only if both children own at least ``min_child`` interactions (a fit on fewer
samples than that is degenerate: with the reach's 7 parameters it would trivially fit its own data).  If no candidate
is admissible the region is not split now; it is tried again, with fresh cuts, at its next interaction.
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
from flax import struct

from lppa_jax import effects
from lppa_jax.linalg import spd_solve
from lppa_jax.regions import Regions, keep_indices

__all__ = ["N_CUTS", "SplitLog", "empty_log", "CandidateScores", "split_candidates", "score_candidates",
           "score_candidate", "choose_cut", "apply_split"]

N_CUTS = 30  # §8.1.3: 30 cut values per latent dimension → 60 candidates


@struct.dataclass
class SplitLog:
    """Record of every split of a run (Fig. 8.2/8.3), in order; rows ≥ n are unused (−1 / NaN)."""

    t: jax.Array         # (S,) int32 memory time of the interaction that triggered the split
    parent: jax.Array    # (S,) int32 parent slot
    dim: jax.Array       # (S,) int32 latent dimension cut (0 … L − 1)
    value: jax.Array     # (S,) float32 cut value (latent units)
    family: jax.Array    # (S,) int32 family of the parent (labels.Family)
    children: jax.Array  # (S, 2) int32 slots of the low (< value) and high (≥ value) child
    n: jax.Array         # () int32 splits recorded


def empty_log(max_splits: int) -> SplitLog:
    minus = jnp.full((max_splits,), -1, jnp.int32)
    return SplitLog(t=minus, parent=minus, dim=minus, value=jnp.full((max_splits,), jnp.nan, jnp.float32),
                    family=minus, children=jnp.full((max_splits, 2), -1, jnp.int32), n=jnp.zeros((), jnp.int32))


@struct.dataclass
class CandidateScores:
    accuracy: jax.Array  # (K,) fraction of the parent's interactions predicted correctly by their child
    error: jax.Array     # (K,) mean squared scaled prediction error (tie-break)
    variance: jax.Array  # (K,) size-weighted variance of the children's scaled effects (IAC criterion)
    n_low: jax.Array     # (K,) int32 interactions in the low child
    n_high: jax.Array    # (K,) int32 interactions in the high child


def split_candidates(key: jax.Array, lo: jax.Array, hi: jax.Array, n_cuts: int = N_CUTS) -> tuple[jax.Array, jax.Array]:
    """(dims (L·n_cuts,), values (L·n_cuts,)): n_cuts values uniform in [lo_d, hi_d] for d = 0, then d = 1, …
    (lo, hi (L,): the box; L = 2 in the thesis)."""
    n_dims = lo.shape[-1]
    u = jax.random.uniform(key, (n_dims, n_cuts))
    values = lo[:, None] + u * (hi - lo)[:, None]
    dims = jnp.repeat(jnp.arange(n_dims, dtype=jnp.int32), n_cuts)
    return dims, values.reshape(-1)


def score_candidates(dims, values, latent, design, targets, mask, pos_tol, tilt_tol, ridge,
                     units: effects.EffectUnits) -> CandidateScores:
    """Scores of all K candidate cuts in one batched computation.

    dims, values (K,); latent (C, L), design (C, F + 1), targets (C, E), mask (C,) over the parent's rows: bool,
    or non-negative weights (``learner.region_weights``: the fits and the accuracy are weighted, a row of
    weight > 0 counts once towards ``n_low`` / ``n_high``);
    targets are learner effects (the task's ``learner_effect``), scored with ``effects.is_correct`` against
    the tolerances pos_tol (m) and tilt_tol (tilt, rad) and scaled by ``units`` (their layout too).
    The 2K children's Gram matrices are one matrix product of the (K·2, C) child weights with the C
    per-row outer products, the 2K solves are an unrolled Cholesky over the batch, and all predictions
    are one product of the design with the 2K weight matrices.
    """
    n_rows, n_par = design.shape
    n_out = targets.shape[-1]
    weight = jnp.asarray(mask, jnp.float32)                              # (C,) 1.0 where a bool mask is True
    mask = weight > 0
    x = jnp.where(mask[:, None], design, 0.0)
    y = jnp.where(mask[:, None], targets, 0.0)
    high = latent[:, dims].T >= values[:, None]                          # (K, C)
    w_low = mask[None] & ~high
    w_high = mask[None] & high
    weights = jnp.concatenate([jnp.where(w_low, weight[None], 0.0),
                               jnp.where(w_high, weight[None], 0.0)], 0)  # (2K, C)
    xx = (x[:, :, None] * x[:, None, :]).reshape(n_rows, n_par * n_par)
    xy = (x[:, :, None] * y[:, None, :]).reshape(n_rows, n_par * n_out)
    penalty = jnp.concatenate([jnp.full((n_par - 1,), 1.0), jnp.full((1,), 1e-4)]) * ridge
    gram = (weights @ xx).reshape(-1, n_par, n_par) + jnp.diag(penalty)
    rhs = (weights @ xy).reshape(-1, n_par, n_out)
    coef = jax.vmap(spd_solve)(gram, rhs)                                # (2K, F + 1, E)
    pred_all = jnp.einsum("ci,bie->bce", x, coef)                        # (2K, C, E)
    k = dims.shape[0]
    pred = jnp.where(high[..., None], pred_all[k:], pred_all[:k])        # (K, C, E)
    total = jnp.sum(weight)
    n = jnp.where(total > 0, total, 1.0)
    correct = effects.is_correct(pred, targets[None], pos_tol, tilt_tol, units.n_rotation) & mask[None]
    sq_err = jnp.sum(effects.scale(pred - targets[None], units) ** 2, axis=-1)
    scaled = effects.scale(y, units)                                     # (C, E)

    def child_sse(w):                                                    # w (K, C) bool
        wf = jnp.where(w, weight[None], 0.0)
        cnt = jnp.maximum(jnp.sum(wf, -1), jnp.finfo(jnp.float32).tiny)
        s1 = wf @ scaled                                                 # (K, E)
        s2 = wf @ jnp.sum(scaled**2, -1)                                 # (K,)
        return s2 - jnp.sum(s1**2, -1) / cnt

    return CandidateScores(
        accuracy=jnp.sum(jnp.where(correct, weight[None], 0.0), -1) / n,
        error=jnp.sum(jnp.where(mask[None], weight[None] * sq_err, 0.0), -1) / n,
        variance=(child_sse(w_low) + child_sse(w_high)) / n,
        n_low=jnp.sum(w_low, -1).astype(jnp.int32),
        n_high=jnp.sum(w_high, -1).astype(jnp.int32),
    )


def score_candidate(dim, value, latent, design, targets, mask, pos_tol, tilt_tol, ridge,
                    units: effects.EffectUnits) -> CandidateScores:
    """Scores of one cut (the batched computation with K = 1; scalar fields)."""
    out = score_candidates(jnp.asarray(dim)[None], jnp.asarray(value)[None], latent, design, targets, mask,
                           pos_tol, tilt_tol, ridge, units)
    return jax.tree.map(lambda a: a[0], out)


def choose_cut(scores: CandidateScores, min_child: jax.Array, by_variance: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(index of the best admissible candidate, whether any is admissible).

    LPPA: highest accuracy, ties to the lowest error.  Variance: lowest size-weighted variance.
    """
    ok = (scores.n_low >= min_child) & (scores.n_high >= min_child)
    primary = jnp.where(by_variance, -scores.variance, scores.accuracy)
    primary = jnp.where(ok, primary, -jnp.inf)
    top = ok & (primary >= jnp.max(primary))
    secondary = jnp.where(by_variance, -scores.variance, -scores.error)
    best = jnp.argmax(jnp.where(top, secondary, -jnp.inf)).astype(jnp.int32)
    return best, jnp.any(ok)


def apply_split(
    regions: Regions, log: SplitLog, region: jax.Array, dim: jax.Array, value: jax.Array,
    memory_latent: jax.Array, t: jax.Array,
) -> tuple[Regions, SplitLog]:
    """Replace leaf ``region`` by two children cut at latent[dim] = value (low: <, high: ≥).

    Children take the next two free slots, inherit the parent's family, the parent's interactions and its
    γ history on their side of the cut (time order kept); their split counts start at 0 (nothing has been
    sampled from them yet, §6.4).  The caller checks there are two free slots.
    """
    a = regions.n_nodes
    b = a + 1
    lo, hi = regions.lo[region], regions.hi[region]
    lo_high = lo.at[dim].set(value)
    hi_low = hi.at[dim].set(value)

    def sides(buffer):
        z = memory_latent[jnp.maximum(buffer, 0), dim]
        return keep_indices(buffer, z < value), keep_indices(buffer, z >= value)

    mem_low, mem_high = sides(regions.members[region])
    gam_low, gam_high = sides(regions.gamma[region])
    owned_low = jnp.sum(mem_low >= 0).astype(jnp.int32)
    owned_high = jnp.sum(mem_high >= 0).astype(jnp.int32)
    fam = regions.family[region]
    new = regions.replace(
        lo=regions.lo.at[a].set(lo).at[b].set(lo_high),
        hi=regions.hi.at[a].set(hi_low).at[b].set(hi),
        leaf=regions.leaf.at[region].set(False).at[a].set(True).at[b].set(True),
        used=regions.used.at[a].set(True).at[b].set(True),
        family=regions.family.at[a].set(fam).at[b].set(fam),
        parent=regions.parent.at[a].set(region).at[b].set(region),
        born=regions.born.at[a].set(t).at[b].set(t),
        members=regions.members.at[a].set(mem_low).at[b].set(mem_high),
        n_owned=regions.n_owned.at[a].set(owned_low).at[b].set(owned_high),
        n_sampled=regions.n_sampled.at[a].set(0).at[b].set(0),
        gamma=regions.gamma.at[a].set(gam_low).at[b].set(gam_high),
        n_nodes=regions.n_nodes + 2,
    )
    k = log.n
    new_log = log.replace(
        t=log.t.at[k].set(t), parent=log.parent.at[k].set(region), dim=log.dim.at[k].set(dim),
        value=log.value.at[k].set(value), family=log.family.at[k].set(fam),
        children=log.children.at[k].set(jnp.stack([a, b])), n=k + 1,
    )
    return new, new_log
