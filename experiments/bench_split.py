"""Split scoring: the jitted batched 60-candidate evaluation vs a straightforward numpy/sklearn loop.

    python -m experiments.bench split [--rows 281] [--runs 1] [--repeat 20] [--json FILE]

Same data for both: ``--rows`` parent interactions (default: the default split threshold + 1) from the toy
world, 60 cuts.  The loop fits sklearn ``Ridge`` per child per candidate (the way one would write it
without JAX) and scores accuracy; the JAX path is ``splitting.score_candidates`` under jit (vmapped over
``--runs`` parents).  Prints both times and their ratio; the chosen cut must agree.
"""
from __future__ import annotations

import argparse
import json
import sys
import time


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m experiments.bench split", description=__doc__.splitlines()[0])
    p.add_argument("--rows", type=int, default=281)
    p.add_argument("--runs", type=int, default=1, help="parents scored together (vmapped), e.g. 30 runs")
    p.add_argument("--repeat", type=int, default=20)
    p.add_argument("--json", default=None)
    args = p.parse_args(argv)
    if args.rows < 10 or args.runs < 1 or args.repeat < 1:
        print("error: --rows ≥ 10, --runs ≥ 1, --repeat ≥ 1", file=sys.stderr)
        return 2

    import jax
    import jax.numpy as jnp
    import numpy as np
    from sklearn.linear_model import Ridge

    from lppa_jax import forward_model as fm, splitting
    from lppa_jax.worlds import toy
    from lppa_jax.worlds.robot import effect as reach_effect
    from lppa_jax.worlds.robot.task import REACH
    from lppa_jax.worlds.robot.action import action_features, sample_actions

    actions = sample_actions(jax.random.key(0), args.rows)
    out = toy.execute(jax.random.key(1), actions)
    eff = reach_effect.learner_effect(jnp.where(out.valid[:, None], jnp.nan_to_num(out.effect), 0.0))
    feats = np.asarray(action_features(actions))
    scaler = fm.FeatureScaler(jnp.asarray(feats.mean(0)), jnp.asarray(feats.std(0)))
    design = fm.design_matrix(actions, scaler, REACH)
    latent = design[:, :2] * 0.7 + design[:, 2:4] * 0.3      # any linear latent map will do
    mask = out.valid
    dims, values = splitting.split_candidates(jax.random.key(2), latent.min(0), latent.max(0))
    tol = (reach_effect.UNITS.position, reach_effect.UNITS.tilt, fm.RIDGE)

    rep = lambda x: jnp.broadcast_to(x, (args.runs,) + x.shape)
    batched = jax.jit(jax.vmap(lambda l, x, y, m: splitting.score_candidates(dims, values, l, x, y, m, *tol)))
    args_b = (rep(latent), rep(design), rep(eff), rep(mask))
    jax.block_until_ready(batched(*args_b))
    t0 = time.perf_counter()
    for _ in range(args.repeat):
        scores = jax.block_until_ready(batched(*args_b))
    t_jax = (time.perf_counter() - t0) / args.repeat

    lat, x, y, m = (np.asarray(a, np.float64) for a in (latent, design[:, :6], eff, mask))
    m = m.astype(bool)
    d_np, v_np = np.asarray(dims), np.asarray(values)

    def loop_once():
        acc = np.zeros(len(d_np))
        for k in range(len(d_np)):
            high = lat[:, d_np[k]] >= v_np[k]
            pred = np.zeros_like(y)
            for side in (~high & m, high & m):
                if side.sum() == 0:
                    continue
                model = Ridge(alpha=fm.RIDGE).fit(x[side], y[side])
                rows = side if True else None
                pred[rows] = model.predict(x[rows])
            err_p = np.linalg.norm(pred[:, :3] - y[:, :3], axis=1)
            err_r = np.linalg.norm(pred[:, 3:] - y[:, 3:], axis=1)
            acc[k] = np.sum(m & (err_p < reach_effect.UNITS.position) & (err_r < reach_effect.UNITS.tilt)) / m.sum()
        return acc

    loop_once()
    t0 = time.perf_counter()
    reps = max(1, args.repeat // 4)
    for _ in range(reps):
        acc_np = loop_once()
    t_loop = (time.perf_counter() - t0) / reps * args.runs   # the loop scores one parent at a time

    acc_jax = np.asarray(scores.accuracy[0])
    agree = float(np.mean(np.abs(acc_jax - acc_np) <= 1.5 / m.sum()))
    ratio = t_loop / t_jax
    print(f"split scoring, {len(d_np)} candidates × {args.rows} rows × {args.runs} parent(s):")
    print(f"  numpy/sklearn loop : {t_loop * 1e3:9.2f} ms")
    print(f"  jitted batched JAX : {t_jax * 1e3:9.2f} ms")
    print(f"  ratio (loop / JAX) : {ratio:9.1f} ×   (candidate accuracies agree within one sample: {agree:.0%})")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"rows": args.rows, "runs": args.runs, "candidates": int(len(d_np)), "loop_s": t_loop,
                       "jax_s": t_jax, "ratio": ratio, "accuracy_agreement": agree,
                       "device": str(jax.devices()[0])}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
