"""Data quality: how good is the data a strategy collected, scored by learners that are no strategy's own.

A sweep's test error (``evaluation.test_error``, Fig. 8.8) scores a strategy and the forward model its own
tree partitions together.  Here each run's collected interactions (the valid rows of its memory: the
bootstrap, which every strategy of a seed shares, and the loop's) are handed to the same learners, fitted per
run on the forward model's inputs (the task's action features) to the task's learner effect in tolerance
units, and scored on the sweep's held-out test set by the error ``test_error`` uses: the mean over the valid
test points of ‖scale(predicted − observed)‖ (``scaled_error``).  The learners:

* ``knn``: k-nearest neighbours, k = ``KNN_K`` (15), on the features standardised by the run's own scaler
  (the forward model's ``FeatureScaler``), uniform weights;
* ``forest``: a random forest (scikit-learn, ``FOREST`` settings, fixed ``random_state``);
* ``lppa_tree``: LPPA's own learner regrown on the run's data: the run's bootstrap state (``learner.init``
  with the run's seed's key), then every recorded loop interaction told in memory order to the leaf that now
  holds it (``regions.assign``) with ``params.strategy`` = LPPA's index (``replay``), so the tree is grown by
  LPPA's predictability split (§6.4) at LPPA's trigger; scored by ``evaluation.test_error``.

``contrasts`` pairs each strategy with LPPA by seed (difference of the errors, strategy − LPPA): the mean, a
percentile bootstrap interval, the Student-t interval, and both again Bonferroni-corrected over the family of
the contrasts against LPPA of one learner (m = the strategies other than LPPA).

scikit-learn is imported inside the functions that use it, so importing this module stays light.
"""
from __future__ import annotations

import math

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax import effects

__all__ = ["KNN_K", "FOREST", "LEARNERS", "collected", "scaled_error", "knn_error", "forest_error",
           "bootstrap_result", "replay", "contrasts", "bootstrap_interval"]

KNN_K = 15
FOREST = {"n_estimators": 100, "random_state": 0}
LEARNERS = ("knn", "forest", "lppa_tree")
BOOTSTRAP_RESAMPLES = 10000
BOOTSTRAP_SEED = 0


def collected(arrays: dict, run: int) -> tuple[np.ndarray, np.ndarray]:
    """(actions (n, A), raw effects (n, E)) of run ``run``'s valid memory rows, bootstrap included."""
    keep = np.asarray(arrays["memory_valid"][run], bool)
    return np.asarray(arrays["memory_actions"][run])[keep], np.asarray(arrays["memory_effect"][run])[keep]


def scaled_error(predicted: jax.Array, observed: jax.Array, valid: jax.Array, units: effects.EffectUnits) -> jax.Array:
    """() mean over the valid rows of ‖scale(predicted − observed)‖, both (T, E) learner effects in the task's
    own units (``evaluation.test_error``'s error; 0 where no row is valid)."""
    err = jnp.linalg.norm(effects.scale(predicted - observed, units), axis=-1)
    return jnp.sum(jnp.where(valid, err, 0.0)) / jnp.maximum(jnp.sum(valid), 1)


def _targets(task, effect) -> np.ndarray:
    return np.asarray(task.learner_effect(jnp.asarray(effect, jnp.float32)), np.float64)


def _fit_predict(model, task, units, train_x, train_effect, test_x, test_effect, test_valid) -> float:
    """Fit ``model`` on scaled learner effects, predict the test set, return ``scaled_error`` (the targets are
    scaled so that the learners fit the quantity the error measures; the error is computed unscaled back)."""
    scale = np.asarray(effects.scale(jnp.ones((1, _targets(task, train_effect[:1]).shape[-1])), units))[0]
    model.fit(train_x, _targets(task, train_effect) * scale)
    predicted = model.predict(test_x) / scale
    return float(scaled_error(jnp.asarray(predicted, jnp.float32), jnp.asarray(_targets(task, test_effect), jnp.float32),
                              jnp.asarray(test_valid, bool), units))


def knn_error(task, units, train_actions, train_effect, test_actions, test_effect, test_valid,
              mean: np.ndarray, std: np.ndarray, k: int = KNN_K) -> float:
    """The k-nearest-neighbour learner's test error; features standardised by (``mean``, ``std``)."""
    from sklearn.neighbors import KNeighborsRegressor

    feats = lambda a: (task.bootstrap_features(np.asarray(a)) - np.asarray(mean, np.float64)) / np.asarray(std, np.float64)
    return _fit_predict(KNeighborsRegressor(n_neighbors=min(k, len(train_actions))), task, units,
                        feats(train_actions), train_effect, feats(test_actions), test_effect, test_valid)


def forest_error(task, units, train_actions, train_effect, test_actions, test_effect, test_valid,
                 settings: dict | None = None) -> float:
    """The random forest's test error (``FOREST`` settings unless ``settings``)."""
    from sklearn.ensemble import RandomForestRegressor

    feats = lambda a: task.bootstrap_features(np.asarray(a))
    return _fit_predict(RandomForestRegressor(**(settings or FOREST)), task, units, feats(train_actions),
                        train_effect, feats(test_actions), test_effect, test_valid)


def bootstrap_result(arrays: dict, run: int, n_bootstrap: int):
    """The ``bootstrap.BootstrapResult`` of run ``run``, read back from a sweep's arrays (memory rows
    0..n−1, the run's scaler and latent map, its seed's labels and categories, its initial regions: the slots
    born at n with no parent)."""
    from lppa_jax.bootstrap import BootstrapResult

    n = n_bootstrap
    seed = int(arrays["run_seed"][run])
    parent, born = np.asarray(arrays["region_parent"][run]), np.asarray(arrays["region_born"][run])
    used = np.asarray(arrays["region_used"][run], bool)
    initial = np.flatnonzero(used & (parent < 0) & (born == n))
    return BootstrapResult(
        actions=np.asarray(arrays["memory_actions"][run, :n], np.float32),
        effects=np.asarray(arrays["memory_effect"][run, :n], np.float32),
        valid=np.asarray(arrays["memory_valid"][run, :n], bool),
        feature_mean=np.asarray(arrays["feature_mean"][run], np.float32),
        feature_std=np.asarray(arrays["feature_std"][run], np.float32),
        matrix=np.asarray(arrays["latent_matrix"][run], np.float32),
        offset=np.asarray(arrays["latent_offset"][run], np.float32),
        labels=np.asarray(arrays["bootstrap_labels"][seed], np.int32),
        region_family=np.asarray(arrays["region_family"][run][initial], np.int32),
        lo=np.asarray(arrays["region_lo"][run][initial], np.float32),
        hi=np.asarray(arrays["region_hi"][run][initial], np.float32),
        categories=np.asarray(arrays["bootstrap_categories"][seed], np.int32),
        cluster_sizes={})


def replay(state, actions: jax.Array, effect: jax.Array, valid: jax.Array, regions: jax.Array | None = None):
    """The learner state after telling it ``actions`` (T, A) with outcomes (``effect`` (T, E), ``valid``
    (T,)) in order, one ``learner.tell`` each (a ``lax.scan``); each goes to the leaf that holds it when it
    is told (``regions.assign`` of its latent image), or to ``regions`` (T,) where given.  For one run; vmap
    it over runs."""
    from lppa_jax import learner
    from lppa_jax.outcome import Outcome
    from lppa_jax.regions import assign, to_latent

    task = state.config.task

    def step(st, row):
        action, eff, ok, given = row
        z = to_latent(st.latent_map, action[None], task)[0]
        region = assign(st.regions, z) if regions is None else given
        return learner.tell(st, action, region, Outcome(effect=eff, valid=ok)), None

    given = jnp.zeros(actions.shape[:1], jnp.int32) if regions is None else jnp.asarray(regions, jnp.int32)
    out, _ = jax.lax.scan(step, state, (jnp.asarray(actions, jnp.float32), jnp.asarray(effect, jnp.float32),
                                        jnp.asarray(valid, bool), given))
    return out


def bootstrap_interval(values, level: float = 0.95, resamples: int = BOOTSTRAP_RESAMPLES,
                       seed: int = BOOTSTRAP_SEED) -> tuple[float, float] | None:
    """Percentile bootstrap interval of the mean of ``values`` (the finite ones; None below 2)."""
    v = np.asarray(values, np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size < 2:
        return None
    rng = np.random.default_rng(seed)
    means = v[rng.integers(0, v.size, (resamples, v.size))].mean(axis=1)
    alpha = 1.0 - level
    return float(np.quantile(means, alpha / 2)), float(np.quantile(means, 1 - alpha / 2))


def _t_interval(values, level: float) -> tuple[float, float] | None:
    from scipy import stats

    v = np.asarray(values, np.float64).ravel()
    v = v[np.isfinite(v)]
    if v.size < 2:
        return None
    half = float(stats.t.ppf(1 - (1 - level) / 2, v.size - 1)) * float(v.std(ddof=1)) / math.sqrt(v.size)
    return float(v.mean() - half), float(v.mean() + half)


def contrasts(errors: np.ndarray, run_seed: np.ndarray, run_strategy: np.ndarray, names, reference: str = "lppa",
              level: float = 0.95, family_size: int | None = None) -> dict:
    """Per strategy other than ``reference``: the seed-paired differences of ``errors`` (R,) (strategy −
    reference), their mean, bootstrap and t intervals at ``level`` and Bonferroni-corrected at 1 − (1 − level)
    / m, m = ``family_size``, by default the number of contrasts here (the family: every strategy against
    ``reference``; a larger family, e.g. contrasts of several sweeps reported together, gives its size;
    ValueError below the contrasts here).  ``names``: the strategy name of each id in ``run_strategy``."""
    names = list(names)
    ref = names.index(reference)
    others = [i for i in sorted(set(np.asarray(run_strategy).tolist())) if i != ref]
    m = max(len(others), 1)
    if family_size is not None:
        if int(family_size) != family_size or family_size < m:
            raise ValueError(f"family size {family_size!r}: a whole number ≥ the {m} contrasts against {reference}")
        m = int(family_size)
    corrected = 1.0 - (1.0 - level) / m
    by = lambda i: {int(s): float(e) for s, e, k in zip(run_seed, errors, run_strategy) if k == i}
    base = by(ref)
    out = {}
    for i in others:
        mine = by(i)
        paired = sorted(set(mine) & set(base))
        diff = np.asarray([mine[s] - base[s] for s in paired])
        out[names[i]] = {
            "n_seeds": len(paired), "mean": float(diff.mean()) if diff.size else float("nan"),
            "bootstrap": bootstrap_interval(diff, level), "t": _t_interval(diff, level),
            "bonferroni_bootstrap": bootstrap_interval(diff, corrected),
            "bonferroni_t": _t_interval(diff, corrected),
            "per_seed": {str(s): float(d) for s, d in zip(paired, diff)},
        }
    return {"reference": reference, "level": level, "family_size": m, "corrected_level": corrected,
            "contrasts": out}
