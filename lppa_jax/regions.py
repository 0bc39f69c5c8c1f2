"""Regions of the latent action space (thesis §6.1.2, §6.4).

A region is an axis-aligned box in the latent space made by bootstrapping (2-D in the thesis; L-D: every
shape follows from the bootstrap's boxes).  All regions of a run live
in one fixed-shape pytree with a static number of slots R: a split turns its parent slot into an inner
node and fills two fresh slots, so ``leaf`` marks the current partition and the rest is the split tree.

Per region, two index buffers point into the run's global interaction memory (see ``learner.Memory``):

* ``members`` (R, C): the interactions the region owns (its forward model's data), newest last;
* ``gamma``   (R, G): the interactions whose prediction was scored in this region (its γ history).

Both are right-aligned and time-ordered (memory index = time), −1 where empty.  Appending shifts left;
when full the oldest entry falls out.  Inheriting on a split keeps the entries on the child's side of
the cut, still in time order (a sort of the surviving indices does it: −1 sorts first).
"""
from __future__ import annotations

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax.task import Task

__all__ = ["LatentMap", "to_latent", "Regions", "make_regions", "append_index", "keep_indices", "box_distance",
           "in_box", "assign", "subtree", "sample_in_box"]


@struct.dataclass
class LatentMap:
    """The bootstrap transform f: latent = task.action_features(a) @ matrix + offset (a linear map)."""

    matrix: jax.Array  # (F, L) float32 (the reach: (6, 2))
    offset: jax.Array  # (L,) float32


def to_latent(latent_map: LatentMap, actions: jax.Array, task: Task) -> jax.Array:
    """(..., L) latent image of actions (..., A) of ``task``."""
    return task.action_features(actions) @ latent_map.matrix + latent_map.offset


@struct.dataclass
class Regions:
    lo: jax.Array        # (R, L) float32 box lower corner (latent)
    hi: jax.Array        # (R, L) float32 box upper corner
    leaf: jax.Array      # (R,) bool: slot is a current leaf
    used: jax.Array      # (R,) bool: slot holds a node (leaf or split parent)
    family: jax.Array    # (R,) int32: labels.Family (inherited from the initial region), −1 unused
    parent: jax.Array    # (R,) int32: parent slot, −1 for the initial regions and unused slots
    born: jax.Array      # (R,) int32: memory time at which the region was created
    members: jax.Array   # (R, C) int32 memory indices owned, right-aligned, −1 empty
    n_owned: jax.Array   # (R,) int32 interactions owned (inherited ones included; may exceed C)
    n_sampled: jax.Array  # (R,) int32 valid interactions sampled from this region since it was made (§6.4's
                          # split count: bootstrap and inherited interactions are not counted)
    gamma: jax.Array     # (R, G) int32 memory indices of scored interactions, right-aligned, −1 empty
    n_nodes: jax.Array   # () int32 slots in use

    @property
    def max_regions(self) -> int:
        return self.lo.shape[-2]


def make_regions(
    lo: np.ndarray, hi: np.ndarray, family: np.ndarray, members: list[np.ndarray],
    max_regions: int, capacity: int, gamma_len: int, born: int = 0,
) -> Regions:
    """Host-side constructor: the initial regions (k boxes) in the first k of ``max_regions`` slots.

    members[i] are memory indices of region i in time order; only the newest ``capacity`` are kept.
    """
    k = len(members)
    if k > max_regions:
        raise ValueError(f"regions: {k} initial regions exceed max_regions={max_regions}")
    lo_a = np.zeros((max_regions, np.shape(lo)[-1]), np.float32)
    hi_a = np.zeros((max_regions, np.shape(lo)[-1]), np.float32)
    lo_a[:k], hi_a[:k] = lo, hi
    mem = np.full((max_regions, capacity), -1, np.int32)
    n_owned = np.zeros(max_regions, np.int32)
    for i, m in enumerate(members):
        m = np.asarray(m, np.int32)[-capacity:]
        if len(m):
            mem[i, capacity - len(m):] = m
        n_owned[i] = len(members[i])
    fam = np.full(max_regions, -1, np.int32)
    fam[:k] = family
    used = np.arange(max_regions) < k
    return Regions(
        lo=jnp.asarray(lo_a), hi=jnp.asarray(hi_a), leaf=jnp.asarray(used), used=jnp.asarray(used),
        family=jnp.asarray(fam), parent=jnp.full((max_regions,), -1, jnp.int32),
        born=jnp.where(jnp.asarray(used), born, -1).astype(jnp.int32),
        members=jnp.asarray(mem), n_owned=jnp.asarray(n_owned), n_sampled=jnp.zeros((max_regions,), jnp.int32),
        gamma=jnp.full((max_regions, gamma_len), -1, jnp.int32), n_nodes=jnp.asarray(k, jnp.int32),
    )


# ---------------------------------------------------------------------------------------------------
# index buffers

def append_index(buffer: jax.Array, index: jax.Array) -> jax.Array:
    """(L,) right-aligned buffer with ``index`` appended as newest (the oldest falls out when full)."""
    return jnp.roll(buffer, -1).at[-1].set(index)


def keep_indices(buffer: jax.Array, keep: jax.Array) -> jax.Array:
    """(L,) the entries of ``buffer`` where ``keep``, right-aligned and time-ordered, −1 elsewhere."""
    return jnp.sort(jnp.where(keep & (buffer >= 0), buffer, -1))


# ---------------------------------------------------------------------------------------------------
# assignment

def box_distance(z: jax.Array, lo: jax.Array, hi: jax.Array) -> jax.Array:
    """Euclidean distance from latent point(s) z (..., L) to box(es) (..., L); 0 inside."""
    gap = jnp.maximum(jnp.maximum(lo - z, z - hi), 0.0)
    return jnp.linalg.norm(gap, axis=-1)


def in_box(z: jax.Array, lo: jax.Array, hi: jax.Array) -> jax.Array:
    return jnp.all((z >= lo) & (z <= hi), axis=-1)


def assign(regions: Regions, z: jax.Array, among: jax.Array | None = None) -> jax.Array:
    """Leaf slot (int32) for one latent point z (L,).

    A point inside one leaf goes there.  Leaves can overlap only where the two initial bounding boxes do;
    there the point goes to the leaf in which it is most central (smallest box-normalised L∞ distance to
    the centre).  A point outside every leaf goes to the nearest leaf box (Euclidean distance).
    ``among``: (R,) bool, consider only these slots' leaves (e.g. ``subtree``'s).
    """
    out = box_distance(z[None], regions.lo, regions.hi)                      # (R,)
    centre = 0.5 * (regions.lo + regions.hi)
    half = jnp.maximum(0.5 * (regions.hi - regions.lo), 1e-9)
    central = jnp.max(jnp.abs(z[None] - centre) / half, axis=-1)            # ≤ 1 inside
    rank = jnp.where(out > 0, 2.0 + out, central)
    leaf = regions.leaf if among is None else regions.leaf & among
    return jnp.argmin(jnp.where(leaf, rank, jnp.inf)).astype(jnp.int32)


def subtree(regions: Regions, node: jax.Array) -> jax.Array:
    """(R,) bool: the slots in ``node``'s subtree, ``node`` included (walks every slot's parent chain)."""
    slots = regions.parent.shape[0]

    def up(_, carry):
        inside, at = carry
        at = jnp.where(at >= 0, regions.parent[jnp.maximum(at, 0)], -1)
        return inside | (at == node), at

    start = jnp.arange(slots, dtype=jnp.int32)
    inside, _ = jax.lax.fori_loop(0, slots, up, (start == node, start))
    return inside & regions.used


# ---------------------------------------------------------------------------------------------------
# sampling

def sample_in_box(
    key: jax.Array, lo: jax.Array, hi: jax.Array, latent_map: LatentMap, task: Task, attempts: int,
    latent_uniform: jax.Array | bool = False,
) -> tuple[jax.Array, jax.Array]:
    """One action (A,) of ``task`` drawn for the box [lo, hi]
    (§6.1.2 "direct parameter sampling from the desired region"), from ``attempts`` candidates of the uniform
    action distribution drawn at once.

    ``latent_uniform`` False (the default reading): the uniform action distribution conditioned on its
    latent image lying in the box — the first candidate inside is returned (rejection sampling).
    ``latent_uniform`` True (traced; docs/design/learner.md, "Open readings"): the box's latent point is
    drawn first, uniformly in the box, and the candidate inside the box whose latent image is nearest to it
    is returned — latent points spread evenly over the box instead of following the action density.
    If no candidate is inside (a tiny box), the candidate whose latent image is nearest the box is
    returned instead and the second output is False: sampling never stalls, and the action still belongs
    to the region it was drawn for (the learner counts these fallbacks).
    """
    candidates = task.sample_actions(key, attempts)
    z = to_latent(latent_map, candidates, task)
    dist = box_distance(z, lo[None], hi[None])
    inside = dist <= 0.0
    first = jnp.argmax(inside)
    if latent_uniform is not False:      # a Python False (the default reading, static) traces no alternative
        target = lo + jax.random.uniform(jax.random.fold_in(key, 1), lo.shape) * (hi - lo)
        closest = jnp.argmin(jnp.where(inside, jnp.sum((z - target[None]) ** 2, axis=-1), jnp.inf))
        first = jnp.where(jnp.asarray(latent_uniform, bool), closest, first)
    nearest = jnp.argmin(dist)
    found = jnp.any(inside)
    return candidates[jnp.where(found, first, nearest)], found
