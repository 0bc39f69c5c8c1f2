"""ALP-GMM, Absolute-Learning-Progress Gaussian Mixture Model (Portelas, Colas, Hofmann & Oudeyer 2019),
as pure functions over fixed-shape state (docs/design/peers.md).

No regions.  Each new interaction, with parameters p (the standardised action features: θ as cos/sin,
the forward model's design without its bias column) and competence c (the prediction error,
``peers.prediction_error``), gets an *absolute learning progress* |c − c'|, where c' is the competence of
the nearest earlier interaction in parameter space (``nearest_alp``).  Every N interactions a Gaussian
mixture is fitted on the (p, ALP) pairs of the last N, for every k in [k_min, k_max], and the k with the
lowest information criterion is kept (``fit_best``: EM written in JAX, fixed iterations, all k in one
vmapped computation).  An action is then drawn from a component chosen in proportion to its mean ALP
(``choose_component``), except for a share of uniformly random actions (``use_random``), and always
uniformly before the first fit.

Drawing "from a component" on the action manifold: candidates drawn uniformly from the action
distribution (as ``regions.sample_in_box`` draws them) are resampled with weights ∝ the component's
density over the parameter dimensions (``choose_candidate``): a sample from the uniform action
distribution reweighted by the Gaussian, the manifold analogue of the paper's draw-and-clip to a box.

State: ``History`` is a ring buffer of the last H interactions (parameters, competence, ALP, write
time); the nearest neighbour is searched among all H entries (H ≥ the loop's length makes this "all
earlier interactions", as in the paper).  ``Mixture`` holds k_max component slots, ``active`` marking the
fitted k.  Everything is written for one run; batch axes are added with ``vmap`` by the caller.
"""
from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from lppa_jax.peers.common import proportional_choice
from lppa_jax.config_error import ConfigError

AIC, BIC = "aic", "bic"


@struct.dataclass
class AlpGmmParams:
    """ALP-GMM's parameters.  ``random_share`` and ``reg_covar`` are traced (vmappable); the fit window,
    the k range, the EM iterations and the criterion are structure (static).  Sources in
    docs/design/peers.md ("Parameters")."""

    random_share: jax.Array = 0.20                                      # p_rnd: uniformly random actions
    reg_covar: jax.Array = 1e-6                                         # added to covariance diagonals (sklearn's default)
    fit_window: int = struct.field(pytree_node=False, default=250)      # N: refit every N, on the last N
    k_min: int = struct.field(pytree_node=False, default=2)
    k_max: int = struct.field(pytree_node=False, default=3)           # sized_k_max(250, 7): see there
    criterion: str = struct.field(pytree_node=False, default=AIC)
    em_iters: int = struct.field(pytree_node=False, default=100)        # sklearn's max_iter

    def as_arrays(self) -> "AlpGmmParams":
        return self.replace(random_share=jnp.asarray(self.random_share, jnp.float32),
                            reg_covar=jnp.asarray(self.reg_covar, jnp.float32))

    def validate(self, history_len: int) -> "AlpGmmParams":
        """ValueError naming the first out-of-range field (host-side, concrete values)."""
        share, reg = np.asarray(self.random_share), np.asarray(self.reg_covar)
        checks = [
            ("random_share", np.all((share >= 0) & (share <= 1)), "in [0, 1]"),
            ("reg_covar", np.all(np.isfinite(reg) & (reg > 0)), "finite and > 0"),
            ("fit_window", 2 <= self.fit_window <= history_len, f"in [2, history length={history_len}]"),
            ("k_max", 1 <= self.k_max <= self.fit_window, f"in [1, fit_window={self.fit_window}]"),
            ("k_min", 1 <= self.k_min <= self.k_max, f"in [1, k_max={self.k_max}]"),
            ("criterion", self.criterion in (AIC, BIC), "'aic' or 'bic'"),
            ("em_iters", self.em_iters >= 1, "≥ 1"),
        ]
        for name, ok, allowed in checks:
            if not ok:
                raise ConfigError(f"{{}} out of range; must be {allowed}", (f"alpgmm params: {name}", repr(getattr(self, name))))
        return self


# ---------------------------------------------------------------------------------------------------
# history and absolute learning progress

@struct.dataclass
class History:
    params: jax.Array      # (H, D) float32 parameter vectors
    competence: jax.Array  # (H,) float32 competence (prediction error)
    alp: jax.Array         # (H,) float32 absolute learning progress at the time the entry was added
    time: jax.Array        # (H,) int32 write order (0, 1, …), −1 empty
    n: jax.Array           # () int32 entries written so far (next slot = n mod H)


def empty_history(capacity: int, dims: int) -> History:
    return History(params=jnp.zeros((capacity, dims), jnp.float32), competence=jnp.zeros((capacity,), jnp.float32),
                   alp=jnp.zeros((capacity,), jnp.float32), time=jnp.full((capacity,), -1, jnp.int32),
                   n=jnp.zeros((), jnp.int32))


def nearest_alp(history: History, params: jax.Array, competence: jax.Array) -> tuple[jax.Array, jax.Array]:
    """(ALP, slot of the nearest earlier entry): |competence − competence of the entry nearest to
    ``params`` (Euclidean)| among the filled entries; (0, −1) when there is none."""
    filled = history.time >= 0
    d2 = jnp.sum((history.params - params) ** 2, axis=-1)
    slot = jnp.argmin(jnp.where(filled, d2, jnp.inf)).astype(jnp.int32)
    found = jnp.any(filled)
    alp = jnp.where(found, jnp.abs(jnp.asarray(competence, jnp.float32) - history.competence[slot]), 0.0)
    return alp, jnp.where(found, slot, -1)


def append(history: History, params: jax.Array, competence: jax.Array, valid: jax.Array | bool = True) -> History:
    """The history with (params, competence, its ALP against the earlier entries) written as the newest
    entry (the oldest falls out when full); unchanged when not ``valid``."""
    alp, _ = nearest_alp(history, params, competence)
    slot = history.n % history.time.shape[0]
    valid = jnp.asarray(valid, bool)
    put = lambda buffer, value: buffer.at[slot].set(jnp.where(valid, value, buffer[slot]))   # in place
    return History(params=put(history.params, params), competence=put(history.competence, competence),
                   alp=put(history.alp, alp), time=put(history.time, history.n),
                   n=history.n + valid.astype(jnp.int32))


def fit_data(history: History, window: int) -> tuple[jax.Array, jax.Array]:
    """((window, D + 1) rows (params, ALP) of the last ``window`` entries, oldest first; (window,) mask of
    the rows that exist)."""
    capacity = history.time.shape[0]
    order = history.n - window + jnp.arange(window, dtype=jnp.int32)      # write times wanted
    slot = order % capacity
    mask = (order >= 0) & (history.time[slot] == order)
    data = jnp.concatenate([history.params[slot], history.alp[slot, None]], axis=-1)
    return jnp.where(mask[:, None], data, 0.0), mask


def refit_due(n: jax.Array, window: int) -> jax.Array:
    """True when the n-th entry completes a fit window (every ``window`` interactions)."""
    return (n > 0) & (n % window == 0)


# ---------------------------------------------------------------------------------------------------
# Gaussian mixture by EM

@struct.dataclass
class Mixture:
    weights: jax.Array      # (K,) float32, 0 for inactive slots
    means: jax.Array        # (K, D + 1) float32; the last coordinate is the component's mean ALP
    covariances: jax.Array  # (K, D + 1, D + 1) float32 (identity for inactive slots)
    active: jax.Array       # (K,) bool: slots in use (the first k)
    fitted: jax.Array       # () bool: a fit has been made


def empty_mixture(k_max: int, dims: int) -> Mixture:
    d = dims + 1
    return Mixture(weights=jnp.zeros((k_max,), jnp.float32), means=jnp.zeros((k_max, d), jnp.float32),
                   covariances=jnp.broadcast_to(jnp.eye(d, dtype=jnp.float32), (k_max, d, d)),
                   active=jnp.zeros((k_max,), bool), fitted=jnp.zeros((), bool))


def log_gaussian(x: jax.Array, means: jax.Array, covariances: jax.Array) -> jax.Array:
    """(N, K) log N(x_n | mean_k, cov_k); x (N, D), means (K, D), covariances (K, D, D) SPD.

    The Cholesky factor and the forward substitution are written out element by element (D static
    steps of elementwise work over all K components and N rows), as ``linalg.spd_solve`` does: a LAPACK /
    cuSOLVER call per tiny matrix under ``vmap`` costs dispatch, not arithmetic (docs/design/peers.md).
    """
    d = x.shape[-1]
    diff = jnp.moveaxis(x[None] - means[:, None], -1, 0)                      # (D, K, N)
    chol = [[None] * d for _ in range(d)]                                      # chol[i][j]: (K,)
    for j in range(d):
        pivot = covariances[:, j, j] - sum(chol[j][k] ** 2 for k in range(j))
        chol[j][j] = jnp.sqrt(jnp.maximum(pivot, 1e-30))
        for i in range(j + 1, d):
            chol[i][j] = (covariances[:, i, j] - sum(chol[i][k] * chol[j][k] for k in range(j))) / chol[j][j]
    y = []                                                                     # L y = diff, y[i]: (K, N)
    for i in range(d):
        y.append((diff[i] - sum(chol[i][k][:, None] * y[k] for k in range(i))) / chol[i][i][:, None])
    maha = sum(yi**2 for yi in y)                                              # (K, N)
    logdet = 2.0 * sum(jnp.log(chol[j][j]) for j in range(d))                  # (K,)
    return (-0.5 * (maha + logdet[:, None] + d * math.log(2.0 * math.pi))).T


def _seed_means(key: jax.Array, x: jax.Array, w: jax.Array, slots: int) -> jax.Array:
    """k-means++ seeds for all ``slots`` (seed j depends only on seeds < j, so the first k seeds are the
    same whatever k is): the first uniform among the rows with w > 0, then ∝ squared distance."""
    keys = jax.random.split(key, slots)
    first = proportional_choice(keys[0], w, w > 0)
    centres = jnp.zeros((slots, x.shape[-1]), x.dtype).at[0].set(x[first])
    d2 = jnp.sum((x - x[first]) ** 2, -1)

    def body(j, carry):
        centres, d2 = carry
        pick = proportional_choice(keys[j], d2, w > 0)
        c = x[pick]
        return centres.at[j].set(c), jnp.minimum(d2, jnp.sum((x - c) ** 2, -1))

    centres, _ = jax.lax.fori_loop(1, slots, body, (centres, d2))
    return centres


def _m_step(x, w, resp, active, reg):
    r = resp * w[:, None]                                                      # (N, K)
    nk = jnp.sum(r, 0) + 10 * jnp.finfo(jnp.float32).eps
    means = (r.T @ x) / nk[:, None]
    diff = x[None] - means[:, None]                                            # (K, N, D)
    eye = jnp.eye(x.shape[-1], dtype=x.dtype)
    cov = jnp.einsum("nk,knd,kne->kde", r, diff, diff) / nk[:, None, None] + reg * eye
    cov = jnp.where(active[:, None, None], cov, eye)
    weights = jnp.where(active, nk, 0.0)
    return weights / jnp.sum(weights), means, cov


def _e_step(x, w, weights, means, cov, active):
    logp = log_gaussian(x, means, cov) + jnp.log(jnp.where(active, weights, 1.0))[None]
    logp = jnp.where(active[None], logp, -jnp.inf)
    norm = jax.scipy.special.logsumexp(logp, axis=-1)                          # (N,)
    return jnp.exp(logp - norm[:, None]), jnp.sum(jnp.where(w > 0, w * norm, 0.0))


def fit_mixture(key: jax.Array, data: jax.Array, mask: jax.Array, k: jax.Array, slots: int, iters: int,
                reg_covar: jax.Array) -> tuple[Mixture, jax.Array]:
    """(mixture with the first k of ``slots`` components active, total log-likelihood): EM with full
    covariances from k-means++ seeds (hard assignment to the nearest seed, then M-step), ``iters`` fixed
    iterations.  data (N, D'), mask (N,) rows that count; k may be traced."""
    w = mask.astype(jnp.float32)
    x = jnp.where(mask[:, None], data, 0.0)
    active = jnp.arange(slots) < k
    seeds = _seed_means(key, x, w, slots)
    d2 = jnp.sum((x[:, None] - seeds[None]) ** 2, -1)                          # (N, K)
    nearest = jnp.argmin(jnp.where(active[None], d2, jnp.inf), -1)
    resp = jax.nn.one_hot(nearest, slots, dtype=jnp.float32)
    params = _m_step(x, w, resp, active, reg_covar)

    def body(_, params):
        resp, _ = _e_step(x, w, *params, active)
        return _m_step(x, w, resp, active, reg_covar)

    weights, means, cov = jax.lax.fori_loop(0, iters, body, params)
    _, loglik = _e_step(x, w, weights, means, cov, active)
    return Mixture(weights=weights, means=means, covariances=cov, active=active, fitted=jnp.ones((), bool)), loglik


def n_parameters(k: jax.Array, dims: int) -> jax.Array:
    """Free parameters of a k-component full-covariance mixture in ``dims`` dimensions."""
    return k * (dims + dims * (dims + 1) // 2) + k - 1


def sized_k_max(fit_window: int, dims: int) -> int:
    """The largest k whose mixture in ``dims`` dimensions has at most fit_window / 2 free parameters (at least
    two fitted points per parameter; the rule of docs/design/peers.md, "Like for like", written before the
    reruns).  The reference's k ≤ 10 was made for its own tasks; here (N = 250, 6 action features + ALP =
    7 dimensions, 36 k − 1 parameters) it gives 3, ``AlpGmmParams``' default."""
    k = 1
    while n_parameters(k + 1, dims) <= fit_window / 2:
        k += 1
    return k


def information_criterion(loglik: jax.Array, k: jax.Array, dims: int, n: jax.Array, criterion: str) -> jax.Array:
    """AIC = 2p − 2 log L, or BIC = p log n − 2 log L (lower is better)."""
    p = jnp.asarray(n_parameters(k, dims), jnp.float32)
    penalty = 2.0 * p if criterion == AIC else p * jnp.log(jnp.maximum(n, 1).astype(jnp.float32))
    return penalty - 2.0 * loglik


def fit_best(key: jax.Array, data: jax.Array, mask: jax.Array, params: AlpGmmParams) -> tuple[Mixture, jax.Array]:
    """(the mixture of the best k in [k_min, k_max] by ``params.criterion``, (k_max − k_min + 1,) criterion
    values): one fit per k, all in one vmapped computation (same seeds for every k)."""
    ks = jnp.arange(params.k_min, params.k_max + 1, dtype=jnp.int32)
    fits, logliks = jax.vmap(lambda k: fit_mixture(key, data, mask, k, params.k_max, params.em_iters,
                                                   params.reg_covar))(ks)
    scores = information_criterion(logliks, ks, data.shape[-1], jnp.sum(mask), params.criterion)
    scores = jnp.where(jnp.isfinite(scores), scores, jnp.inf)
    best = jnp.argmin(scores)
    return jax.tree.map(lambda a: a[best], fits), scores


# ---------------------------------------------------------------------------------------------------
# choosing the next action

def component_alp(mixture: Mixture) -> jax.Array:
    """(K,) mean ALP of each component (the last coordinate of its mean); 0 for inactive slots."""
    return jnp.where(mixture.active, mixture.means[:, -1], 0.0)


def choose_component(key: jax.Array, mixture: Mixture) -> jax.Array:
    """Component drawn with probability ∝ its mean ALP among the active ones (uniformly if all are 0)."""
    return proportional_choice(key, component_alp(mixture), mixture.active)


def use_random(key: jax.Array, random_share: jax.Array, mixture: Mixture) -> jax.Array:
    """True when the next action is uniformly random: with probability ``random_share``, and always
    before the first fit."""
    return (jax.random.uniform(key) < random_share) | ~mixture.fitted


def choose_candidate(key: jax.Array, candidates: jax.Array, mixture: Mixture, component: jax.Array) -> jax.Array:
    """Index of one of A candidates (A, D) (uniform draws of the action distribution, in parameter space),
    drawn with probability ∝ the component's density over the D parameter dimensions (ALP marginalised
    out): importance resampling of the uniform action distribution by the Gaussian."""
    d = candidates.shape[-1]
    mean = mixture.means[component, :d]
    cov = mixture.covariances[component, :d, :d]
    logp = log_gaussian(candidates, mean[None], cov[None])[:, 0]
    return jax.random.categorical(key, logp).astype(jnp.int32)


@struct.dataclass
class Plan:
    index: jax.Array      # () int32 candidate to execute
    component: jax.Array  # () int32 component drawn (−1 for a random action)
    random: jax.Array     # () bool


def plan(key: jax.Array, params: AlpGmmParams, mixture: Mixture, candidates: jax.Array) -> Plan:
    """One ALP-GMM choice among A uniform candidates (A, D): candidate 0 (a uniform draw) for a random
    action, else a component by mean ALP and a candidate by its density."""
    key_random, key_component, key_candidate = jax.random.split(key, 3)
    random = use_random(key_random, params.random_share, mixture)
    component = choose_component(key_component, mixture)
    index = choose_candidate(key_candidate, candidates, mixture, component)
    return Plan(index=jnp.where(random, 0, index).astype(jnp.int32),
                component=jnp.where(random, -1, component).astype(jnp.int32), random=random)
