"""Small dense linear algebra written out for ``vmap``."""
from __future__ import annotations

import jax
import jax.numpy as jnp


def small_matmul(a: jax.Array, b: jax.Array) -> jax.Array:
    """a (m, k) @ b, for b (k,) or (k, n), as a broadcast multiply and a sum over k.

    For the same reason as ``spd_solve``: under ``vmap`` a batch of tiny dots is lowered as a batched dot
    (per-matrix calls on a CPU, a kernel of its own on a GPU), while a multiply-and-sum fuses with the
    elementwise work around it.  The IK planner (6 chained 4×4 products and two 6×6 products per DLS
    iteration) at width 32 on a 2-core CPU: 35 → 9 ms (docs/DESIGN.md, "IK linear algebra").
    """
    if b.ndim == 1:
        return jnp.sum(a * b, axis=-1)
    return jnp.sum(a[:, :, None] * b[None, :, :], axis=1)


def spd_solve(a: jax.Array, b: jax.Array) -> jax.Array:
    """x with a x = b for a small symmetric positive-definite a (n, n) and b (n,) or (n, k).

    Cholesky written out element by element (n static steps of elementwise ops) rather than a LAPACK /
    cuSOLVER call: under ``vmap`` the solves are many and tiny — 120 systems of size 7 per run per step in
    the split scoring (≈ 25 µs per LAPACK 7×7 solve on a CPU against well under 1 µs here), six-by-six DLS
    normal equations per IK iteration — so per-matrix dispatch, not arithmetic, was their cost.
    """
    n = a.shape[-1]
    lower = [[None] * n for _ in range(n)]
    for j in range(n):
        d = a[j, j] - sum(lower[j][k] * lower[j][k] for k in range(j))
        ljj = jnp.sqrt(jnp.maximum(d, 1e-12))
        lower[j][j] = ljj
        for i in range(j + 1, n):
            lower[i][j] = (a[i, j] - sum(lower[i][k] * lower[j][k] for k in range(j))) / ljj
    y = [None] * n  # forward: L y = b
    for i in range(n):
        y[i] = (b[i] - sum(lower[i][k] * y[k] for k in range(i))) / lower[i][i]
    x = [None] * n  # backward: Lᵀ x = y
    for i in reversed(range(n)):
        x[i] = (y[i] - sum(lower[k][i] * x[k] for k in range(i + 1, n))) / lower[i][i]
    return jnp.stack(x)
