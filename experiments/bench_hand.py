"""Hand-model training throughput against the matrix products it is made of.

    python -m experiments.bench hand [--models 60] [--steps 100] [--rows 3000] [--json FILE]

Times ``hand_model.train`` for a stack of ``--models`` LSTMs (the sweep retrains 30 runs × 2 families =
60 at every retraining point) over ``--steps`` Adam steps, compile excluded, and converts it to GFLOP/s
with the count of the LSTM's recurrent products (forward ≈ 2·T·B·(F+H)·4H per model and step, backward
twice that).  Beside it, on the same device in the same run: one large matmul (what the cores give at
best) and the batched product of one LSTM step (``models`` × (B × (F+H)) @ ((F+H) × 4H), the shape that
training repeats).  The gap between the training figure and the batched product bounds what a better
formulation could win (the bound leaves out the gates' elementwise work and the backward's transposed
products, so it is not a target).
"""
from __future__ import annotations

import argparse
import json
import sys
import time


def _rate(fn, args, flops: float, repeat: int) -> float:
    import jax

    jax.block_until_ready(fn(*args))
    t = time.perf_counter()
    for _ in range(repeat):
        jax.block_until_ready(fn(*args))
    return flops * repeat / (time.perf_counter() - t) / 1e9


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(prog="python -m experiments.bench hand", description=__doc__.splitlines()[0])
    p.add_argument("--models", type=int, default=60, help="LSTMs trained together (default 60: 30 runs × 2)")
    p.add_argument("--steps", type=int, default=100, help="Adam steps timed (default 100)")
    p.add_argument("--rows", type=int, default=3000, help="buffer rows per model (default 3000)")
    p.add_argument("--json", default=None, help="write the figures as JSON")
    args = p.parse_args(argv)
    if args.models < 1 or args.steps < 1 or args.rows < 1:
        print("error: --models, --steps and --rows must be ≥ 1", file=sys.stderr)
        return 2

    import jax
    import jax.numpy as jnp

    from lppa_jax.hand import model as hm

    cfg = hm.HandModelConfig(steps=args.steps)
    M, B, T, F, H = args.models, cfg.batch_size, hm.N_OBSERVED, hm.N_FEATURES, cfg.hidden_size
    params = hm.init_params(jax.random.key(0), cfg, (M,))
    traj = 0.1 * jax.random.normal(jax.random.key(1), (M, args.rows, hm.N_OBSERVED + hm.N_PREDICTED, 3))
    mask = jnp.ones((M, args.rows), bool)
    train = jax.jit(lambda p_, k, x, m: hm.train(p_, k, x, m, cfg))
    t = time.perf_counter()
    jax.block_until_ready(train(params, jax.random.key(2), traj, mask))
    compile_s = time.perf_counter() - t
    t = time.perf_counter()
    jax.block_until_ready(train(params, jax.random.key(3), traj, mask))
    step_s = (time.perf_counter() - t) / args.steps
    step_flops = 3 * M * T * 2 * B * (F + H) * 4 * H        # forward + backward (≈ 2×) recurrent products
    train_gflops = step_flops / step_s / 1e9

    n = 2048
    big = jnp.ones((n, n), jnp.float32)
    big_gflops = _rate(jax.jit(jnp.dot), (big, big), 2.0 * n ** 3, 10)
    a = jnp.ones((M, B, F + H), jnp.float32)
    w = jnp.ones((M, F + H, 4 * H), jnp.float32)
    batched = jax.jit(lambda x, y: jnp.einsum("mbk,mkn->mbn", x, y))
    batched_gflops = _rate(batched, (a, w), 2.0 * M * B * (F + H) * 4 * H, 200)

    sweep_steps = hm.HandModelConfig().steps           # Adam steps of one retraining point in the sweep
    device = jax.devices()[0]
    where = f"{getattr(device, 'device_kind', device.platform)} ({device.platform})"
    print(f"hand-model training on {where}: {M} models, batch {B}, {T} observed steps, hidden {H}")
    print(f"  training:       {1e3 * step_s:8.1f} ms per Adam step = {train_gflops:6.1f} GFLOP/s "
          f"(compile + first {args.steps} steps {compile_s:.1f} s)")
    print(f"  batched product {M} × ({B}×{F + H} @ {F + H}×{4 * H}): {batched_gflops:6.1f} GFLOP/s")
    print(f"  one {n}² matmul:  {big_gflops:6.1f} GFLOP/s")
    print(f"  training reaches {train_gflops / batched_gflops:.2f} of the batched product, "
          f"{train_gflops / big_gflops:.2f} of the large matmul; a {sweep_steps}-step retraining point ≈ "
          f"{sweep_steps * step_s:.0f} s (products alone at that rate ≈ "
          f"{sweep_steps * step_flops / batched_gflops / 1e9:.0f} s)")
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"device": where, "models": M, "batch": B, "hidden": H, "step_ms": 1e3 * step_s,
                       "compile_s": compile_s, "train_gflops": train_gflops, "batched_gflops": batched_gflops,
                       "matmul_gflops": big_gflops}, f, indent=2)
    return 0


if __name__ == "__main__":
    sys.exit(main())
