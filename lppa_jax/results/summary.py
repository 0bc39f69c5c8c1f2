"""What a sweep writes: summary.json's numbers (``summarize``) and runs.npz's arrays
(``run_arrays``), both from an ``experiment.ExperimentResult``; keys are documented in
docs/design/learner.md ("runs.npz") and read by ``lppa_jax.results.plots`` and ``lppa_jax.results.verdicts``."""
from __future__ import annotations

import warnings
from typing import TYPE_CHECKING

import jax
import numpy as np

from lppa_jax import formats
from lppa_jax.hand import model as hand_model
from lppa_jax.labels import FAMILY_NAMES, Family
from lppa_jax.registry import strategy_id

if TYPE_CHECKING:
    from lppa_jax.driver.state import ExperimentResult


def _window_bounds(n_steps: int, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(starts, ends) of consecutive windows of ``width`` steps (the last may be shorter)."""
    ends = np.arange(width, n_steps + width, width).clip(max=n_steps)
    return np.concatenate([[0], ends[:-1]]), ends


def _windows(values: np.ndarray, width: int) -> tuple[np.ndarray, np.ndarray]:
    """(index of window ends, window means) along the last-but-trailing time axis (axis 1)."""
    starts, ends = _window_bounds(values.shape[1], width)
    means = np.stack([values[:, a:b].mean(axis=1) for a, b in zip(starts, ends)], axis=1)
    return ends, means


def _none_for_nan(values) -> list:
    return [None if not np.isfinite(v) else float(v) for v in np.asarray(values, float)]


def gamma_summary(result: ExperimentResult, rows: np.ndarray) -> dict:
    """γ along the loop: per window of ``chunk`` steps and family, the share of the loop's
    predictions (valid interactions, scored before execution) that were correct; mean and std over the
    runs ``rows`` (null where no run drew that family in a window).  Also the share correct over the whole
    loop per family (pooled and per run), the share of selection steps at which some leaf's LP was
    non-zero, and the tolerances in force."""
    cfg = result.config
    t0, n_steps = cfg.n_bootstrap, len(result.step_t)
    mem = jax.tree.map(lambda x: np.asarray(x)[rows, t0:t0 + n_steps], result.states.memory)
    starts, ends = _window_bounds(n_steps, cfg.chunk)
    out = {"t": (result.step_t[0] + ends).tolist()}
    shares = {}
    for f in (Family.GRASP, Family.PUSH):
        name = FAMILY_NAMES[f]
        drawn = mem.scored & (mem.family == f)
        hits = drawn & mem.correct
        n = np.stack([drawn[:, a:b].sum(1) for a, b in zip(starts, ends)], 1).astype(float)   # (S, W)
        k = np.stack([hits[:, a:b].sum(1) for a, b in zip(starts, ends)], 1).astype(float)
        with np.errstate(invalid="ignore", divide="ignore"), warnings.catch_warnings():
            warnings.simplefilter("ignore", RuntimeWarning)        # all-NaN windows: null below
            ratio = k / n
            out[name], out[f"{name}_std"] = _none_for_nan(np.nanmean(ratio, 0)), _none_for_nan(np.nanstd(ratio, 0))
            per_run = hits.sum(1) / drawn.sum(1)
        shares[name] = None if drawn.sum() == 0 else float(hits.sum() / drawn.sum())
        shares[f"per_seed_{name}"] = _none_for_nan(per_run)
        shares[f"n_{name}"] = int(drawn.sum())
    out["correct_share"] = shares
    nonzero = np.asarray(result.records.lp_nonzero)[rows]
    out["lp_nonzero_share"] = float(nonzero.mean()) if nonzero.size else None
    out["lp_nonzero_per_seed"] = nonzero.mean(1).tolist() if nonzero.size else []
    # the sign of the chosen region's LP at selection: how often LP, not a tie-break, made the choice
    chosen = np.asarray(result.records.lp_chosen)[rows]
    out["lp_chosen_sign"] = ({"positive": float((chosen > 0).mean()), "zero": float((chosen == 0).mean()),
                              "negative": float((chosen < 0).mean())} if chosen.size else None)
    params = result.states.params
    out["tolerance"] = {"pos_tol_m": float(np.asarray(params.pos_tol)[rows[0]]),
                        "tilt_tol_rad": float(np.asarray(params.tilt_tol)[rows[0]])}
    return out


def _hand_summary(result: ExperimentResult, rows: np.ndarray) -> dict:
    if result.hand_error is None:
        return {"t": [], "grasp": [], "push": [], "grasp_std": [], "push_std": [], "per_seed_grasp": [],
                "per_seed_push": []}
    err = result.hand_error[rows]                                         # (S, P, 2)
    return hand_model.hand_error_summary(result.hand_t, grasp=err[..., Family.GRASP], push=err[..., Family.PUSH])


def summarize(result: ExperimentResult) -> dict:
    cfg = result.config
    fr = [b.fractions for b in result.boots]
    boot = {k: float(np.mean([f[k] for f in fr])) for k in fr[0]}
    boot["cluster_sizes"] = {
        "grasp": [b.cluster_sizes["grasp"] for b in result.boots],
        "push": [b.cluster_sizes["push"] for b in result.boots],
        "grasp_mean": float(np.mean([b.cluster_sizes["grasp"] for b in result.boots])),
        "push_mean": float(np.mean([b.cluster_sizes["push"] for b in result.boots])),
    }
    boot["notes"] = [b.note for b in result.boots]
    out = {"format": formats.FORMAT, "bootstrap": boot, "strategies": {}}
    rec = result.records
    point = result.run_point
    if cfg.grid:
        # One entry per grid point and strategy: the final held-out error over seeds.  The per-strategy
        # curves below (and the figures) are those of grid point 0.
        out["grid"] = [{"point": dict(p), "strategies": {
            name: {"final_test_error_mean": float(result.test_error[rows, -1].mean()),
                   "final_test_error_std": float(result.test_error[rows, -1].std()),
                   "splits_mean": float(np.asarray(result.states.splits.n)[rows].mean())}
            for name in cfg.strategies
            for rows in [np.flatnonzero((result.run_strategy == strategy_id(name)) & (point == g))]}}
            for g, p in enumerate(cfg.points)]
    for name in cfg.strategies:
        rows = np.flatnonzero((result.run_strategy == strategy_id(name)) & (point == 0))
        err = result.test_error[rows]
        ends, grasp_share = _windows((rec.family[rows] == 1).astype(float), cfg.chunk)
        _, push_share = _windows((rec.family[rows] == 0).astype(float), cfg.chunk)
        _, lp_push = _windows(rec.lp[rows, :, 0], cfg.chunk)
        _, lp_grasp = _windows(rec.lp[rows, :, 1], cfg.chunk)
        t_win = (result.step_t[0] + ends).tolist()
        splits = []
        for r in rows:
            log = jax.tree.map(lambda x: np.asarray(x[r]), result.states.splits)
            splits.append([{"t": int(log.t[i]) + 1, "family": FAMILY_NAMES[int(log.family[i])], "dim": int(log.dim[i]),
                            "value": float(log.value[i]), "parent": int(log.parent[i])} for i in range(int(log.n))])
        out["strategies"][name] = {
            "test_error": {"t": result.eval_t.tolist(), "mean": err.mean(0).tolist(), "std": err.std(0).tolist(),
                           "per_seed": err.tolist()},
            "family_share": {"t": t_win, "grasp": grasp_share.mean(0).tolist(), "push": push_share.mean(0).tolist(),
                             "grasp_std": grasp_share.std(0).tolist(), "push_std": push_share.std(0).tolist()},
            "lp": {"t": t_win, "grasp": lp_grasp.mean(0).tolist(), "push": lp_push.mean(0).tolist(),
                   "grasp_std": lp_grasp.std(0).tolist(), "push_std": lp_push.std(0).tolist()},
            "splits": splits,
            "hand_error": _hand_summary(result, rows),
            "gamma": gamma_summary(result, rows),
            "counts": {"invalid": np.asarray(result.states.n_invalid)[rows].tolist(),
                       "fallback": np.asarray(result.states.n_fallback)[rows].tolist(),
                       "leaves": np.asarray(result.states.regions.leaf)[rows].sum(-1).tolist()},
        }
        if result.states.memory.error is not None:
            out["strategies"][name]["peers"] = peer_summary(result, rows)
    return out


def peer_summary(result: ExperimentResult, rows: np.ndarray) -> dict:
    """In a sweep with peer strategies (docs/design/peers.md), for the runs ``rows``: the competence both peers read
    (the loop's scaled prediction error, ``memory.error`` over scored rows; mean per run) and, where the
    sweep has ALP-GMM, its refits (count, last memory time) and the active components of the last fit."""
    t0 = result.config.n_bootstrap
    mem = result.states.memory
    scored = np.asarray(mem.scored)[rows, t0:]
    error = np.asarray(mem.error)[rows, t0:]
    with np.errstate(invalid="ignore", divide="ignore"):
        per_run = np.where(scored, error, 0.0).sum(1) / scored.sum(1)
    out = {"prediction_error_per_seed": _none_for_nan(per_run)}
    g = result.states.strategy_state.get("alpgmm")
    if g is not None:
        out["alpgmm_fits"] = np.asarray(g.n_fits)[rows].tolist()
        out["alpgmm_last_fit_t"] = np.asarray(g.fit_t)[rows].tolist()
        out["alpgmm_components"] = np.asarray(g.mixture.active)[rows].sum(-1).tolist()
    return out


def run_arrays(result: ExperimentResult) -> dict[str, np.ndarray]:
    """Every per-run array the figures need (runs.npz; documented in docs/design/learner.md)."""
    s = jax.tree.map(np.asarray, result.states.replace(key=jax.random.key_data(result.states.key)))
    r = result.records
    return {
        "strategy_names": np.asarray(result.config.strategies),
        "run_seed": result.run_seed, "run_strategy": result.run_strategy,
        "run_point": result.run_point,
        "eval_t": result.eval_t, "test_error": result.test_error,
        "step_t": result.step_t, "step_region": r.region, "step_family": r.family, "step_lp": r.lp,
        "step_valid": r.valid, "step_lp_nonzero": r.lp_nonzero, "step_lp_chosen": r.lp_chosen,
        "memory_actions": s.memory.actions, "memory_latent": s.memory.latent, "memory_effect": s.memory.effect,
        "memory_valid": s.memory.valid, "memory_scored": s.memory.scored, "memory_correct": s.memory.correct,
        "memory_region": s.memory.region, "memory_family": s.memory.family,
        "region_lo": s.regions.lo, "region_hi": s.regions.hi, "region_leaf": s.regions.leaf,
        "region_used": s.regions.used, "region_family": s.regions.family, "region_parent": s.regions.parent,
        "region_born": s.regions.born, "region_n_owned": s.regions.n_owned,
        "region_n_sampled": s.regions.n_sampled,
        "split_t": s.splits.t, "split_parent": s.splits.parent, "split_dim": s.splits.dim,
        "split_value": s.splits.value, "split_family": s.splits.family, "split_children": s.splits.children,
        "split_n": s.splits.n,
        "latent_matrix": s.latent_map.matrix, "latent_offset": s.latent_map.offset,
        "feature_mean": s.scaler.mean, "feature_std": s.scaler.std,
        "n_invalid": s.n_invalid, "n_fallback": s.n_fallback,
        **({} if s.memory.error is None else {"memory_error": s.memory.error}),   # sweeps with peers only
        **({} if s.memory.gamma is None else {"memory_gamma": s.memory.gamma}),   # a traced γ estimator only
        "bootstrap_labels": np.stack([b.labels for b in result.boots]),
        "bootstrap_categories": np.stack([b.categories for b in result.boots]),
        **_hand_arrays(result),
    }


def _hand_arrays(result: ExperimentResult) -> dict[str, np.ndarray]:
    """runs.npz keys of the hand models: ``hand_t`` (P,), ``hand_error`` (R, P, 2) metres ([..., 0] push,
    [..., 1] grasp; NaN: no test point of that family), ``hand_models`` (the slot granularity)."""
    if result.hand_error is None:
        return {"hand_t": np.zeros((0,), np.int64), "hand_error": np.zeros((result.run_seed.shape[0], 0, 2), np.float32),
                "hand_models": np.asarray("off")}
    return {"hand_t": result.hand_t, "hand_error": result.hand_error, "hand_models": np.asarray(result.config.hand_models)}
