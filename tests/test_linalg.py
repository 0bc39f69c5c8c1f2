"""The written-out Cholesky solve shared by the split scoring (7×7, matrix right-hand side) and the IK
planner (6×6 damped normal equations, vector right-hand side), and the IK planner's written-out products."""
import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.linalg import small_matmul, spd_solve


def _spd(rng, n, batch=()):
    m = rng.normal(size=(*batch, 3 * n, n))
    return np.swapaxes(m, -1, -2) @ m + np.eye(n)


def test_spd_solve_matches_numpy_for_matrix_and_vector_right_hand_sides():
    rng = np.random.default_rng(0)
    a7, b7 = _spd(rng, 7), rng.normal(size=(7, 6))
    np.testing.assert_allclose(spd_solve(jnp.asarray(a7, jnp.float32), jnp.asarray(b7, jnp.float32)),
                               np.linalg.solve(a7, b7), rtol=1e-4, atol=1e-5)
    a6, b6 = _spd(rng, 6), rng.normal(size=6)
    np.testing.assert_allclose(spd_solve(jnp.asarray(a6, jnp.float32), jnp.asarray(b6, jnp.float32)),
                               np.linalg.solve(a6, b6), rtol=1e-4, atol=1e-5)


def test_spd_solve_under_jit_and_vmap():
    rng = np.random.default_rng(1)
    a, b = _spd(rng, 6, (4,)), rng.normal(size=(4, 6))
    got = jax.jit(jax.vmap(spd_solve))(jnp.asarray(a, jnp.float32), jnp.asarray(b, jnp.float32))
    assert got.shape == (4, 6)
    np.testing.assert_allclose(got, np.linalg.solve(a, b[..., None])[..., 0], rtol=1e-4, atol=1e-5)


def test_small_matmul_matches_matmul_for_matrices_and_vectors_under_jit_and_vmap():
    rng = np.random.default_rng(2)
    a, b, v = (jnp.asarray(rng.normal(size=s), jnp.float32) for s in ((3, 4, 6), (3, 6, 5), (3, 6)))
    mat = jax.jit(jax.vmap(small_matmul))(a, b)
    vec = jax.jit(jax.vmap(small_matmul))(a, v)
    assert mat.shape == (3, 4, 5) and vec.shape == (3, 4)
    np.testing.assert_allclose(mat, np.asarray(a) @ np.asarray(b), rtol=1e-5, atol=1e-5)
    np.testing.assert_allclose(vec, np.einsum("bij,bj->bi", np.asarray(a), np.asarray(v)), rtol=1e-5, atol=1e-5)
