"""ALP-GMM's mixture refit: EM in JAX (``lppa_jax.peers.alpgmm.fit_best``) against scikit-learn on the host.

    python -m experiments.bench_peers [--runs 1,30] [--window 250] [--repeats 5] [--json FILE]

Data: the (parameters, ALP) rows ALP-GMM would fit at a refit point — standardised features (6-D) of
uniform actions of the reference world, with a competence that depends on the action plus noise, ALP
computed against the nearest earlier action by ``alpgmm.append`` — so N × 7 per run.  For each run count R
it times (median of --repeats, after one warm-up) one refit of all R runs: one jitted, vmapped
``fit_best`` call (k = 2..10, 100 EM iterations), and R × 9 ``sklearn.mixture.GaussianMixture`` fits (full
covariances, n_init 1, max_iter 100, AIC).  It also reports the compile time and how often both choose the
same k, and the mean log-likelihood per row of each choice.  Timings are for this machine only.
"""
from __future__ import annotations

import argparse
import json
import statistics
import sys
import time

import jax
import jax.numpy as jnp
import numpy as np


def refit_rows(key: jax.Array, runs: int, window: int) -> tuple[np.ndarray, np.ndarray]:
    from lppa_jax.peers import alpgmm
    from lppa_jax.worlds.robot.action import action_features, sample_actions

    key_a, key_n = jax.random.split(key)
    acts = sample_actions(key_a, runs * window).reshape(runs, window, 5)
    feats = action_features(acts)
    feats = (feats - feats.mean((0, 1))) / feats.std((0, 1))
    noise = jax.random.normal(key_n, (runs, window))
    competence = jnp.abs(2.0 * feats[..., 2] + feats[..., 3] ** 2) + 0.3 * noise * (feats[..., 0] > 0)

    def one(f, c):
        h = alpgmm.empty_history(window, f.shape[-1])
        h = jax.lax.fori_loop(0, window, lambda i, h: alpgmm.append(h, f[i], c[i]), h)
        return alpgmm.fit_data(h, window)

    data, mask = jax.jit(jax.vmap(one))(feats, competence)
    return np.asarray(data), np.asarray(mask)


def median_time(fn, repeats: int) -> float:
    fn()
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def main(argv=None) -> int:
    from sklearn.mixture import GaussianMixture

    from lppa_jax.peers import alpgmm

    parser = argparse.ArgumentParser(prog="python -m experiments.bench_peers", description=__doc__.split("\n\n")[0])
    parser.add_argument("--runs", default="1,30", help="comma-separated run counts R (default 1,30)")
    parser.add_argument("--window", type=int, default=250, help="rows per fit, N (default 250)")
    parser.add_argument("--repeats", type=int, default=5, help="timed repeats (default 5)")
    parser.add_argument("--json", default=None, help="write the results to this file")
    args = parser.parse_args(argv)
    try:
        run_counts = [int(r) for r in args.runs.split(",")]
        if min(run_counts) < 1 or args.window < 11 or args.repeats < 1:
            raise ValueError
    except ValueError:
        print("error: --runs must be positive integers, --window ≥ 11, --repeats ≥ 1", file=sys.stderr)
        return 2
    params = alpgmm.AlpGmmParams(fit_window=args.window).as_arrays()
    fit = jax.jit(jax.vmap(lambda k, d, m: alpgmm.fit_best(k, d, m, params)))
    results = {"device": str(jax.devices()[0]), "window": args.window, "dims": 7,
               "k_range": [params.k_min, params.k_max], "em_iters": params.em_iters, "by_runs": []}
    for runs in run_counts:
        data, mask = refit_rows(jax.random.key(runs), runs, args.window)
        keys = jax.random.split(jax.random.key(0), runs)
        t0 = time.perf_counter()
        mix, scores = jax.block_until_ready(fit(keys, jnp.asarray(data), jnp.asarray(mask)))
        compile_s = time.perf_counter() - t0
        jax_s = median_time(lambda: jax.block_until_ready(fit(keys, jnp.asarray(data), jnp.asarray(mask))), args.repeats)
        k_jax = np.asarray(mix.active).sum(-1)

        def sk_all():
            out = []
            for r in range(runs):
                fits = [GaussianMixture(k, covariance_type="full", n_init=1, max_iter=100, random_state=r).fit(data[r])
                        for k in range(params.k_min, params.k_max + 1)]
                out.append(min(fits, key=lambda g: g.aic(data[r])))
            return out

        sk_s = median_time(sk_all, max(1, min(args.repeats, 3)))
        best = sk_all()
        k_sk = np.array([g.n_components for g in best])
        ll_sk = np.array([g.score(data[r]) for r, g in enumerate(best)])
        ll_jax = []
        for r in range(runs):
            m = jax.tree.map(lambda a: np.asarray(a[r]), mix)
            logp = np.asarray(alpgmm.log_gaussian(jnp.asarray(data[r]), m.means, m.covariances))
            logp = np.where(m.active[None], logp + np.log(np.where(m.active, m.weights, 1.0))[None], -np.inf)
            ll_jax.append(float(np.mean(np.logaddexp.reduce(logp, axis=-1))))
        row = {"runs": runs, "jax_s": jax_s, "jax_compile_s": compile_s, "sklearn_s": sk_s,
               "sklearn_over_jax": sk_s / jax_s, "same_k_fraction": float(np.mean(k_jax == k_sk)),
               "k_jax": k_jax.tolist(), "k_sklearn": k_sk.tolist(),
               "loglik_per_row_jax": float(np.mean(ll_jax)), "loglik_per_row_sklearn": float(np.mean(ll_sk))}
        results["by_runs"].append(row)
        print(f"R={runs:3d}  JAX EM {jax_s * 1e3:8.1f} ms (compile {compile_s:.1f} s)   sklearn {sk_s * 1e3:8.1f} ms"
              f"   ratio {sk_s / jax_s:6.1f}   same k {row['same_k_fraction']:.2f}"
              f"   loglik/row jax {row['loglik_per_row_jax']:.3f} sklearn {row['loglik_per_row_sklearn']:.3f}")
    if args.json:
        with open(args.json, "w") as f:
            json.dump(results, f, indent=1)
    return 0


if __name__ == "__main__":
    sys.exit(main())
