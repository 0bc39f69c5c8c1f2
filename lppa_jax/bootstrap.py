"""Bootstrapping (thesis §6.1, §8.1.1–§8.1.2): effect clustering, latent space, initial regions.

Runs once per run, on the host, with scikit-learn and numpy (off the hot path).  Its result is a plain
``BootstrapResult`` of numpy arrays that ``learner.init`` turns into the learner's pytree; the latent
transform is a linear map ``latent = task.action_features(a) @ matrix + offset`` usable in JAX.  What it
knows of the world is the ``task.Task`` given as ``world`` (the robot's: ``lppa_jax.worlds.robot.task.ReachTask``); below,
the reach's reading of each step.

Steps:
1. Interactions without contact (misses) and invalid ones are counted and left out (§6.1;
   ``Task.categorize``: the interactions of category PUSH or GRASP are clustered).
2. Effects are taken in the learner's representation (Δposition, tilt: ``Task.learner_effect``), scaled
   per component by the task's units (``Task.units``; the reach: the object's size: the prediction
   tolerances, so 1 unit = 1 tolerance) and spectrally clustered into 2 clusters (components standardised;
   the affinity chosen by the Calinski–Harabasz index: ``cluster_effects``).
3. The cluster whose mean raises the object (mean Δz above ``outcome.GRASP_LIFT_M``) is *grasp*
   (``Task.family_score`` and ``family_threshold``).
4. Latent axis 1: Fisher's LDA discriminant of the two clusters on the standardised 6 action features
   (θ as cos/sin).  Latent axis 2 (2-class LDA has only one): the action direction along which the
   (scaled) effects change fastest *within* the clusters — the leading left singular vector of the
   within-cluster least-squares map from standardised features to scaled effects — made orthogonal to
   axis 1.  Both axes are centred and scaled to unit variance over the contact interactions.  (A latent
   space of ``latent_dims`` L > 2: axes 3 … L are the next such directions, orthogonal to those before.)
5. The initial regions are the latent bounding boxes of the two clusters (Fig. 8.1).

Degenerate data is reported in ``note`` (and ``degenerate=True``), never hidden:
* fewer than ``min_contacts`` contact interactions: one region (family by its mean lift) over all valid
  interactions, latent axes = the two leading within-data effect-regression directions;
* clustering yields a cluster with fewer than 2 members: one region, as above, over the contacts;
* no cluster raises the object (only push-like effects) or both do: the two clusters are kept as two
  regions and both get the same family name.
"""
from __future__ import annotations

import dataclasses
import warnings

import numpy as np

from lppa_jax import effects as fx
from lppa_jax.labels import Category, Family
from lppa_jax.task import Task, as_task

__all__ = ["BootstrapResult", "AFFINITIES", "bootstrap", "cluster_effects", "scale_effects"]


@dataclasses.dataclass
class BootstrapResult:
    actions: np.ndarray          # (N, A) float32 bootstrap actions (memory rows 0..N−1); the reach: A = 5
    effects: np.ndarray          # (N, E) float32 the world's raw effects (outcome.py), 0 where invalid
    valid: np.ndarray            # (N,) bool
    feature_mean: np.ndarray     # (F,) float32 standardisation of action features (valid interactions)
    feature_std: np.ndarray      # (F,) float32
    matrix: np.ndarray           # (F, L) float32 latent = features @ matrix + offset; the reach: (6, 2)
    offset: np.ndarray           # (L,) float32
    labels: np.ndarray           # (N,) int32 initial region of each interaction, −1 excluded
    region_family: np.ndarray    # (k,) int32 Family.PUSH / Family.GRASP per initial region (k = 1 or 2)
    lo: np.ndarray               # (k, L) float32 latent boxes
    hi: np.ndarray               # (k, L) float32
    categories: np.ndarray       # (N,) int32 categories (Task.categorize; the reach: outcome.categorize)
    cluster_sizes: dict          # {"grasp": n, "push": n} (contact interactions per named cluster)
    degenerate: bool = False
    note: str = ""

    @property
    def fractions(self) -> dict:
        n = max(len(self.categories), 1)
        return {
            "grasp_fraction": float(np.sum(self.categories == Category.GRASP) / n),
            "push_fraction": float(np.sum(self.categories == Category.PUSH) / n),
            "miss_fraction": float(np.sum(self.categories == Category.MISS) / n),
            "invalid_fraction": float(np.sum(self.categories == Category.INVALID) / n),
        }


def scale_effects(effects: np.ndarray, units: fx.EffectUnits, task: Task) -> np.ndarray:
    """(N, E) float64 world effects → learner effects of ``task`` in scaled units (the clustering's space)."""
    return np.asarray(fx.scale(task.learner_effect(np.asarray(effects, np.float32)), units), np.float64)




# The affinities cluster_effects chooses among: k-nearest-neighbour graphs (k; "sqrt" = ⌈√N⌉) and Gaussian
# kernels (width as a fraction of the median pairwise distance).
AFFINITIES = (("knn", 10), ("knn", "sqrt"), ("knn", 40), ("knn", 60), ("rbf", 0.25), ("rbf", 1 / 3), ("rbf", 0.5))


def cluster_effects(scaled: np.ndarray, seed: int) -> np.ndarray:
    """Spectral clustering of effects (N, D) into 2 clusters (0/1 labels).

    Each component is standardised over the clustered set, and the affinity is chosen without looking at
    any label: of the ``AFFINITIES`` family, the one whose 2-cluster partition has the highest
    Calinski–Harabasz index (between- over within-cluster variance) in the standardised space
    (docs/DESIGN.md, "Effect clustering").  Both kinds of effect spread over tens of centimetres in Δx, Δy
    (the object is carried or pushed across) while what tells them apart — Δz and tilt — spans a few
    units, and which affinity separates them depends on the world; a fixed-width Gaussian in physical
    units found no grasp cluster in any of 10 robot bootstraps.  Discrete label assignment (cluster_qr),
    so the result does not depend on a k-means restart."""
    from sklearn.cluster import SpectralClustering
    from sklearn.metrics import calinski_harabasz_score

    n = len(scaled)
    spread = scaled.std(axis=0)
    z = (scaled - scaled.mean(axis=0)) / np.where(spread > 1e-9, spread, 1.0)
    if n < 3:
        return np.arange(n, dtype=np.int32) % 2
    diff = z[:, None, :] - z[None, :, :]
    median = float(np.median(np.sqrt(np.sum(diff * diff, axis=-1))[np.triu_indices(n, 1)]))
    best, best_score = None, -np.inf
    for kind, value in AFFINITIES:
        if kind == "knn":
            k = int(np.ceil(np.sqrt(n))) if value == "sqrt" else int(value)
            kwargs = dict(affinity="nearest_neighbors", n_neighbors=max(1, min(k, n - 1)))
        else:
            kwargs = dict(affinity="rbf", gamma=1.0 / (2.0 * (value * max(median, 1e-9)) ** 2))
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")  # "graph is not fully connected": a partition is still returned
            labels = SpectralClustering(n_clusters=2, assign_labels="cluster_qr", random_state=seed,
                                        **kwargs).fit_predict(z).astype(np.int32)
        score = calinski_harabasz_score(z, labels) if len(np.unique(labels)) == 2 else -np.inf
        if score > best_score:
            best, best_score = labels, score
    return best


def _unit(v: np.ndarray) -> np.ndarray:
    return v / max(np.linalg.norm(v), 1e-12)


def _effect_directions(z: np.ndarray, y: np.ndarray, groups: np.ndarray) -> np.ndarray:
    """(F, F) feature-space directions ordered by how fast the effects change along them (within groups)."""
    zc, yc = z.copy(), y.copy()
    for g in np.unique(groups):
        m = groups == g
        zc[m] -= zc[m].mean(0)
        yc[m] -= yc[m].mean(0)
    b = np.linalg.solve(zc.T @ zc + 1e-3 * len(zc) * np.eye(z.shape[1]), zc.T @ yc)  # (F feat, E effect)
    u, _, _ = np.linalg.svd(b)
    return u.T


def _next_axis(axes: list[np.ndarray], directions: np.ndarray) -> np.ndarray:
    """The first of ``directions`` with a part orthogonal to every axis of ``axes`` (Gram–Schmidt), unit."""
    for d in directions:
        v = d
        for a in axes:
            v = v - (v @ a) * a
        if np.linalg.norm(v) > 1e-3:
            return _sign(_unit(v))
    return _sign(_unit(np.linalg.svd(np.eye(len(axes[0])) - sum(np.outer(a, a) for a in axes))[0][:, 0]))


def _axes(first: np.ndarray, directions: np.ndarray, count: int) -> list[np.ndarray]:
    """``count`` latent axes: ``first``, then each next one from ``directions`` (``_next_axis``)."""
    axes = [first]
    while len(axes) < count:
        axes.append(_next_axis(axes, directions))
    return axes


def _sign(v: np.ndarray) -> np.ndarray:
    return v if v[np.argmax(np.abs(v))] >= 0 else -v


def bootstrap(actions, outcome, seed: int = 0, min_contacts: int = 10, world: Task | None = None,
              latent_dims: int = 2) -> BootstrapResult:
    """Bootstrap from N uniform interactions: ``actions`` (N, A), ``outcome`` an Outcome (numpy or jax);
    ``world`` the task (features, effects, units, family rule; the robot's reach measures effects in the
    object's size); ``latent_dims``: L, the latent space's dimension."""
    task = as_task(world)
    actions = np.asarray(actions, np.float32)
    categories = task.categorize(outcome)
    valid = np.asarray(outcome.valid, bool)
    effects = np.where(valid[:, None], np.nan_to_num(np.asarray(outcome.effect, np.float32)), 0.0).astype(np.float32)
    n = len(actions)
    if n < 2 or not valid.any():
        raise ValueError(f"bootstrap: {int(valid.sum())} valid interactions of {n}; need at least 2")
    feats = task.bootstrap_features(actions)
    if not 1 <= latent_dims <= feats.shape[1]:
        raise ValueError(f"bootstrap: latent_dims={latent_dims} must be in [1, {feats.shape[1]}] (the action features)")
    mean = feats[valid].mean(0)
    std = np.maximum(feats[valid].std(0), 1e-6)
    z_all = (feats - mean) / std
    units = task.units()
    scaled = scale_effects(effects, units, task)
    score = task.family_score(effects)
    contact = (categories == Category.PUSH) | (categories == Category.GRASP)
    notes, degenerate = [], False

    labels_c = None
    if contact.sum() >= min_contacts:
        labels_c = cluster_effects(scaled[contact], seed)
        if min(np.sum(labels_c == 0), np.sum(labels_c == 1)) < 2:
            notes.append("spectral clustering put fewer than 2 interactions in one cluster: one region")
            labels_c = None
    else:
        notes.append(f"only {int(contact.sum())} contact interactions (< {min_contacts}): one region over all valid ones")

    if labels_c is None:  # one region
        degenerate = True
        member = contact if contact.sum() >= 2 else valid
        z, y = z_all[member], scaled[member]
        dirs = _effect_directions(z, y, np.zeros(len(z), int))
        axes = _axes(_sign(_unit(dirs[0])), dirs[1:], latent_dims)
        lifted = score[member].mean() > task.family_threshold
        region_family = np.asarray([Family.GRASP if lifted else Family.PUSH], np.int32)
        labels = np.where(member, 0, -1).astype(np.int32)
        notes.append(f"the single region is named {'grasp' if lifted else 'push'} by its mean lift")
    else:
        lift = np.asarray([score[contact][labels_c == c].mean() for c in (0, 1)])
        grasp_cluster = int(np.argmax(lift))
        family_of_cluster = np.where(np.arange(2) == grasp_cluster, Family.GRASP, Family.PUSH)
        raises = lift > task.family_threshold
        if not raises.any():
            degenerate = True
            family_of_cluster[:] = Family.PUSH
            notes.append("no cluster raises the object: only push-like effects were seen; both regions are push")
        elif raises.all():
            degenerate = True
            family_of_cluster[:] = Family.GRASP
            notes.append("both clusters raise the object: only grasp-like effects were seen; both regions are grasp")
        # region 0 = push cluster, region 1 = grasp cluster (when named apart)
        order = [1 - grasp_cluster, grasp_cluster]
        region_family = family_of_cluster[order].astype(np.int32)
        labels = np.full(n, -1, np.int32)
        lab_region = np.where(labels_c == order[0], 0, 1)
        labels[np.flatnonzero(contact)] = lab_region
        z, y = z_all[contact], scaled[contact]
        m0, m1 = z[lab_region == 0].mean(0), z[lab_region == 1].mean(0)
        zc = np.where((lab_region == 0)[:, None], z - m0, z - m1)
        sw = zc.T @ zc / len(z) + 1e-3 * np.eye(z.shape[1])
        first = _unit(np.linalg.solve(sw, m1 - m0))  # region 1 (grasp) on the positive side
        axes = _axes(first, _effect_directions(z, y, lab_region), latent_dims)

    member = labels >= 0
    w = np.stack(axes, axis=1)                               # (F, L) in standardised space
    proj = z_all[member] @ w
    centre, spread = proj.mean(0), np.maximum(proj.std(0), 1e-6)
    matrix = (w / std[:, None]) / spread[None, :]
    offset = (-(mean / std) @ w - centre) / spread
    latent = (feats @ matrix + offset)
    k = len(region_family)
    lo = np.stack([latent[labels == r].min(0) for r in range(k)]) - 1e-4
    hi = np.stack([latent[labels == r].max(0) for r in range(k)]) + 1e-4
    names = {Family.PUSH: "push", Family.GRASP: "grasp"}
    sizes = {"grasp": 0, "push": 0}
    for r in range(k):
        sizes[names[int(region_family[r])]] += int(np.sum(labels == r))
    if labels_c is not None and min(np.sum(labels == 0), np.sum(labels == 1)) < 10:
        notes.append("one cluster has fewer than 10 interactions")
    return BootstrapResult(
        actions=actions, effects=effects, valid=valid,
        feature_mean=mean.astype(np.float32), feature_std=std.astype(np.float32),
        matrix=matrix.astype(np.float32), offset=offset.astype(np.float32), labels=labels,
        region_family=region_family, lo=lo.astype(np.float32), hi=hi.astype(np.float32),
        categories=categories.astype(np.int32), cluster_sizes=sizes, degenerate=degenerate,
        note="; ".join(notes),
    )
