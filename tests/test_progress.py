import jax
import jax.numpy as jnp
import numpy as np

import lppa_jax
from lppa_jax.progress import learning_progress


def direct_lp(history, tau, omega):
    """Eq. 6.1 literally, on a plain list (newest last)."""
    t1 = len(history)  # γ(t+1) is history[-1]
    if t1 < tau + omega + 1:
        return 0.0
    g = lambda t: history[t - 1]  # 1-based time
    mean = lambda t: sum(g(t - j) for j in range(omega + 1)) / (omega + 1)
    return mean(t1) - mean(t1 - tau)


def test_matches_eq_6_1_on_random_histories():
    rng = np.random.default_rng(0)
    length = 64
    for _ in range(200):
        tau, omega = int(rng.integers(1, 10)), int(rng.integers(0, 30))
        count = int(rng.integers(0, length + 1))
        hist = rng.integers(0, 2, count).astype(np.float32)
        buf = np.full(length, np.nan, np.float32)  # invalid entries are NaN: must be masked, not used
        if count:
            buf[length - count:] = hist
        got = float(learning_progress(jnp.asarray(buf), tau, omega, count))
        want = direct_lp(list(hist), tau, omega) if tau + omega + 1 <= length else 0.0
        assert abs(got - want) < 1e-6, (tau, omega, count, got, want)


def test_exported_and_defaults():
    assert lppa_jax.learning_progress is learning_progress
    hist = np.r_[np.zeros(20), np.ones(20)].astype(np.float32)
    assert abs(float(lppa_jax.learning_progress(hist)) - direct_lp(list(hist), 5, 25)) < 1e-6
    assert float(learning_progress(np.ones(30, np.float32))) == 0.0  # 30 < τ + ω + 1 = 31


def test_jit_vmap_traced_tau_omega():
    rng = np.random.default_rng(1)
    g = rng.integers(0, 2, (8, 48)).astype(np.float32)
    tau = np.arange(1, 9)
    omega = np.arange(8) * 3
    count = rng.integers(0, 49, 8)
    f = jax.jit(jax.vmap(learning_progress))
    got = np.asarray(f(g, tau, omega, count))
    for i in range(8):
        want = direct_lp(list(g[i, 48 - count[i]:]), int(tau[i]), int(omega[i]))
        assert abs(got[i] - want) < 1e-6
    # batch axes in front without vmap
    assert learning_progress(g.reshape(2, 4, 48)).shape == (2, 4)
