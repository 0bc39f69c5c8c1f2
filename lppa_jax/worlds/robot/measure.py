"""What a batch of reach actions did to the object: effect statistics (thesis §7.2, Fig. 7.2) and how two
runs of the same actions agree (engine parity and its floor, docs/design/physics-cut.md)."""
from __future__ import annotations

import jax
import numpy as np

from lppa_jax.labels import CATEGORY_NAMES, Category
from lppa_jax.outcome import categorize
from lppa_jax.worlds.robot.execute import finalize, ik_statistics


def effect_statistics(outcome, plans) -> dict:
    """Fractions of miss / push / grasp / invalid, the grasp share of contacts (thesis ≈ 1/3), push
    displacements, grasp lift and the IK residuals of ``plans``."""
    cat = np.asarray(categorize(outcome))
    counts = np.bincount(cat, minlength=len(CATEGORY_NAMES))
    effect = np.asarray(outcome.effect)
    valid = np.asarray(outcome.valid)
    push = cat == 1
    stats = {
        "n": int(cat.size),
        **{f"{name}_fraction": float(c / cat.size) for name, c in zip(CATEGORY_NAMES, counts)},
        "grasp_to_push_ratio": float(counts[2] / max(counts[1], 1)),
        "grasp_share_of_contacts": float(counts[2] / max(counts[1] + counts[2], 1)),
        "contact_fraction": float(np.mean(np.asarray(outcome.contact))),
        "toppled_fraction_of_push": float(np.mean(np.abs(effect[push, 2]) > 0.01)) if push.any() else 0.0,
        "push_displacement_m": {
            "median": float(np.median(np.linalg.norm(effect[push, :2], axis=1))) if push.any() else 0.0,
            "p90": float(np.percentile(np.linalg.norm(effect[push, :2], axis=1), 90)) if push.any() else 0.0,
        },
        "grasp_lift_m_median": float(np.median(np.asarray(outcome.lifted)[cat == 2])) if counts[2] else 0.0,
        "ik": ik_statistics(plans),
        "nan_in_valid": bool(np.any(~np.isfinite(effect[valid]))),
    }
    return stats


def c_engine_outcome(engine, plans, config, eps: float = 0.0, seed: int = 0):
    """(category, effect) of ``plans`` on the C engine ``engine``, with every arm target moved by N(0, eps²)
    rad (noise from ``seed``; eps 0: as planned)."""
    arm = np.asarray(plans.arm, np.float64)
    if eps:
        arm = arm + np.random.default_rng(seed).normal(0.0, eps, arm.shape)
    out = finalize(np, engine.run(arm, np.asarray(plans.fingers)), np.asarray(plans.reachable), config)
    return np.asarray(categorize(jax.tree.map(jax.numpy.asarray, out))), np.asarray(out.effect)


def grasp_end_spread(category_a, effect_a, category_b, effect_b) -> dict:
    """How two runs of the same actions agree: categories, and where the objects both grasped end (mm)."""
    both = (category_a == Category.GRASP) & (category_b == Category.GRASP)
    d = np.linalg.norm(effect_a[both, :3] - effect_b[both, :3], axis=-1) * 1e3
    q = (lambda f: float(f(d)) if d.size else None)
    return {"category_agreement": float(np.mean(category_a == category_b)), "grasps_in_both": int(both.sum()),
            "grasp_end_mm": {"median": q(np.median), "p90": q(lambda x: np.percentile(x, 90)), "max": q(np.max)},
            "grasps_over_10mm": int(np.sum(d > 10.0))}
