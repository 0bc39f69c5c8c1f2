"""Is γ informative?  The forward models' in-sample accuracy per family on the bootstrap's own data.

    python -m experiments.gamma_check [--world robot|toy|…] [--seeds 3] [--bootstrap 500] [--backend auto]
        [--seed 0] [--pos-tol M] [--tilt-tol RAD] [--json FILE]

For every seed, the bootstrap is made exactly as a sweep makes it (``experiment.bootstrap_seed``: the
sweep's world, its learner configuration and action space, the same keys), the learner is initialised
from it, and each initial region's ridge model is scored on the interactions it was fitted to under γ's
tolerance rule (``lppa_jax.effects``; default: the object-size rule).  The rule is informative on a
world when at least one family's accuracy lies in [0.1, 0.9] (the project's rule, docs/design/learner.md):
at 0, LP ≡ 0 and LPPA is a random tie-break; at 1, nothing is left to learn.  The same numbers are also
given per physical category of the world (``outcome.categorize``), which tells a rule that does not fit
the world from clusters that do not match the physics.
"""
from __future__ import annotations

import argparse
import json
import sys

from experiments.cli import fail

INFORMATIVE = (0.1, 0.9)


def parse(argv):
    from experiments.options import CHOICES, OPTIONS

    p = argparse.ArgumentParser(prog="python -m experiments.gamma_check", description=__doc__.splitlines()[0])
    p.add_argument("--world", default=OPTIONS["world"][0], choices=CHOICES["world"],
                   help=f"the sweep's world (default: {OPTIONS['world'][0]})")
    p.add_argument("--backend", default="auto", choices=CHOICES["backend"], help="robot physics engine")
    p.add_argument("--seeds", type=int, default=3, help="bootstraps (seeds 0 … N − 1 of the sweep; default 3)")
    p.add_argument("--bootstrap", type=int, default=OPTIONS["bootstrap"][0], help="interactions per bootstrap")
    p.add_argument("--seed", type=int, default=0, help="the sweep's master seed (default 0)")
    p.add_argument("--pos-tol", type=float, default=None, help="position tolerance in m (default: the rule's)")
    p.add_argument("--tilt-tol", type=float, default=None, help="tilt tolerance in rad (default: the rule's)")
    p.add_argument("--rot-tol", dest="tilt_tol", type=float, default=argparse.SUPPRESS, help=argparse.SUPPRESS)  # its name before format 2
    p.add_argument("--json", default=None, help="also write the numbers to this file")
    args = p.parse_args(argv)
    if args.seeds < 1 or args.bootstrap < 10:
        p.error("--seeds must be ≥ 1 and --bootstrap ≥ 10")
    values = {name: spec[0] for name, spec in OPTIONS.items()}
    values.update(world=args.world, backend=args.backend, seeds=args.seeds, bootstrap=args.bootstrap,
                  seed=args.seed, interactions=max(values["interactions"], args.bootstrap + 1))
    return args, argparse.Namespace(**values)


def family_accuracy(state) -> dict:
    """Per family of the initial regions: members, in-sample accuracy, the shares within each tolerance
    alone and the median errors (host numbers)."""
    import numpy as np

    from lppa_jax.evaluation import in_sample_errors
    from lppa_jax.labels import FAMILY_NAMES

    out = {}
    for r in np.flatnonzero(np.asarray(state.regions.leaf)):
        pos, tilt, mask = (np.asarray(x) for x in in_sample_errors(state, r))
        name = FAMILY_NAMES[int(state.regions.family[r])]
        if name in out:            # a degenerate bootstrap: two regions of one family
            name = f"{name}#{r}"
        out[name] = _shares(pos[mask], tilt[mask], state.params)
    return out


def _shares(pos, tilt, params) -> dict:
    """Members, accuracy, shares within each tolerance alone, median errors of in-sample errors (host)."""
    import numpy as np

    from lppa_jax import effects
    from lppa_jax.worlds.robot import effect as reach_effect

    pos_tol, tilt_tol = float(params.pos_tol), float(params.tilt_tol)
    ok = np.asarray(effects.within_tolerance(pos, tilt, pos_tol, tilt_tol))
    return {"n": int(len(pos)), "accuracy": float(ok.mean()), "position_ok": float(np.mean(pos < pos_tol)),
            "tilt_ok": float(np.mean(tilt < tilt_tol)), "median_position_error_m": float(np.median(pos)),
            "median_tilt_error_rad": float(np.median(tilt))}


def category_accuracy(state, boot) -> dict:
    """The same numbers per *physical* category of the world (``outcome.categorize``: grasp / push), one
    ridge model per category on its contacts: what γ would give if the clusters matched the physics."""
    import jax.numpy as jnp
    import numpy as np

    from lppa_jax import effects
    from lppa_jax.worlds.robot import effect as reach_effect
    from lppa_jax import forward_model as fm
    from lppa_jax.labels import CATEGORY_NAMES, Category

    design = fm.design_matrix(jnp.asarray(boot.actions), state.scaler, state.config.task)
    target = reach_effect.learner_effect(jnp.asarray(boot.effects))
    out = {}
    for cat in (Category.GRASP, Category.PUSH):
        mask = np.asarray(boot.categories) == cat
        if mask.sum() < 2:
            continue
        model = fm.fit(design, target, jnp.asarray(mask), state.params.ridge)
        pos, tilt = (np.asarray(x)[mask] for x in effects.prediction_errors(fm.predict(model, design), target,
                                                                              reach_effect.UNITS.n_rotation))
        out[CATEGORY_NAMES[cat]] = _shares(pos, tilt, state.params)
    return out


def _line(fam: dict) -> str:
    return "; ".join(f"{name} n={v['n']} acc={v['accuracy']:.3f} (pos {v['position_ok']:.3f}, "
                     f"tilt {v['tilt_ok']:.3f}; median {v['median_position_error_m'] * 100:.1f} cm, "
                     f"{v['median_tilt_error_rad']:.3f} rad)" for name, v in fam.items())


def _mean_std(seeds: list, key: str, report, label: str) -> dict:
    import numpy as np

    summary = {}
    for name in sorted({n for s in seeds for n in s[key]}):
        acc = np.asarray([s[key][name]["accuracy"] for s in seeds if name in s[key]])
        summary[name] = {"accuracy_mean": float(acc.mean()), "accuracy_std": float(acc.std()), "seeds": len(acc)}
        report(f"{label} {name:6s} in-sample accuracy {acc.mean():.3f} ± {acc.std():.3f} over {len(acc)} seed(s)")
    return summary


def run(args, sweep_args, report=print) -> dict:
    import dataclasses

    import jax

    from experiments.options import validate
    from lppa_jax import experiment, learner
    from lppa_jax.driver import build

    strategies = validate(sweep_args)
    cfg = build.experiment_config(sweep_args, strategies[:1])
    params = dataclasses.replace(cfg.params, **{k: v for k, v in (("pos_tol", args.pos_tol),
                                                                     ("tilt_tol", args.tilt_tol)) if v is not None})
    cfg = dataclasses.replace(cfg, params=params)
    world, device, engine = build.world(sweep_args)
    backend = engine["backend"]
    lcfg = cfg.resolved_learner()
    resolved = params.resolve(lcfg)
    report(f"world {args.world} ({backend}, {device}); {cfg.n_seeds} bootstrap(s) of {cfg.n_bootstrap}; "
           f"γ tolerance: position {float(resolved.pos_tol) * 100:.2f} cm, tilt {float(resolved.tilt_tol):.3f} rad")
    seeds = []
    for s in range(cfg.n_seeds):
        boot, _ = experiment.bootstrap_seed(cfg, world, s)
        state = learner.init(jax.random.key(0), lcfg, boot, params)   # the key is never drawn from here
        seeds.append({"seed": s, "families": family_accuracy(state), "categories": category_accuracy(state, boot),
                      "note": boot.note, "fractions": boot.fractions})
        report(f"seed {s} clusters:   {_line(seeds[-1]['families'])}" + (f"  [{boot.note}]" if boot.note else ""))
        report(f"seed {s} categories: {_line(seeds[-1]['categories'])}")
    summary = _mean_std(seeds, "families", report, "cluster ")
    by_category = _mean_std(seeds, "categories", report, "category")
    lo, hi = INFORMATIVE
    informative = [n for n, v in summary.items() if lo <= v["accuracy_mean"] <= hi]
    physical = [n for n, v in by_category.items() if lo <= v["accuracy_mean"] <= hi]
    report(f"informative (some cluster family's mean accuracy in [{lo}, {hi}]): "
           f"{'yes: ' + ', '.join(informative) if informative else 'NO'}; by physical category: "
           f"{'yes: ' + ', '.join(physical) if physical else 'NO'}")
    return {"world": args.world, "backend": backend, "device": device, "n_bootstrap": cfg.n_bootstrap,
            "pos_tol": float(resolved.pos_tol), "tilt_tol": float(resolved.tilt_tol), "per_seed": seeds,
            "families": summary, "categories": by_category, "informative": bool(informative)}


def main(argv=None) -> int:
    args, sweep_args = parse(argv)
    try:
        result = run(args, sweep_args)
    except (ValueError, RuntimeError) as err:
        return fail(err)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(result, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
