"""The learner's effect representation: tilt, not full rotation, in γ, splitting and error alike."""
import math

import jax
import jax.numpy as jnp
import numpy as np
from scipy.spatial.transform import Rotation

from learner_fixtures import ask, execute, one, state, tell
from lppa_jax import effects, evaluation, learner
from lppa_jax.worlds.robot import effect as reach_effect
from lppa_jax.worlds.robot.config import WorldConfig


def _spun(rotvec: np.ndarray, spin: np.ndarray) -> np.ndarray:
    """The same final axis with an extra spin about the object's own axis: R(r) · Rz(spin)."""
    spin_vec = np.stack([np.zeros_like(spin), np.zeros_like(spin), spin], -1)
    return (Rotation.from_rotvec(rotvec) * Rotation.from_rotvec(spin_vec)).as_rotvec().astype(np.float32)


def test_tilt_takes_z_to_the_final_axis_and_ignores_spin():
    rng = np.random.default_rng(0)
    r = rng.normal(size=(500, 3)).astype(np.float32)
    axis = Rotation.from_rotvec(r).apply([0.0, 0.0, 1.0])
    np.testing.assert_allclose(reach_effect.rotate_z(jnp.asarray(r)), axis, atol=1e-5)
    tilt = np.asarray(jax.jit(reach_effect.tilt_vector)(jnp.asarray(r)))
    assert np.all(tilt[:, 2] == 0.0)
    np.testing.assert_allclose(Rotation.from_rotvec(tilt).apply([0.0, 0.0, 1.0]), axis, atol=1e-5)
    np.testing.assert_allclose(np.linalg.norm(tilt, axis=1), np.arccos(np.clip(axis[:, 2], -1, 1)), atol=1e-4)
    spun = _spun(r, rng.uniform(-math.pi, math.pi, 500))
    np.testing.assert_allclose(reach_effect.tilt_vector(jnp.asarray(spun)), tilt, atol=1e-4)


def test_special_orientations():
    topple = jnp.asarray([0.0, math.pi / 2, 0.0])                      # fell over about the y axis
    np.testing.assert_allclose(reach_effect.tilt_vector(topple), topple, atol=1e-6)
    rolled = jnp.asarray(_spun(np.asarray(topple)[None], np.asarray([2.0]))[0])
    np.testing.assert_allclose(reach_effect.tilt_vector(rolled), topple, atol=1e-5)  # rolling on the table: invisible
    np.testing.assert_allclose(reach_effect.tilt_vector(jnp.asarray([0.0, 0.0, 2.5])), 0.0, atol=1e-6)  # pure spin
    np.testing.assert_allclose(reach_effect.tilt_vector(jnp.zeros(3)), 0.0)
    np.testing.assert_allclose(reach_effect.tilt_vector(jnp.asarray([1e-7, 0.0, 0.0])), [1e-7, 0.0, 0.0], atol=1e-9)
    np.testing.assert_allclose(reach_effect.tilt_vector(jnp.asarray([math.pi, 0.0, 0.0])), [math.pi, 0.0, 0.0], atol=1e-5)
    eff = jnp.asarray([0.1, -0.2, 0.3, 0.0, 0.0, 1.0])
    np.testing.assert_allclose(reach_effect.learner_effect(eff), [0.1, -0.2, 0.3, 0.0, 0.0, 0.0], atol=1e-6)


def test_object_units_and_tolerance():
    u = reach_effect.object_units(WorldConfig(object_radius=0.035, object_height=0.12))
    assert u.position == 0.035
    corner = math.hypot(0.035, 0.06)
    assert abs(2 * corner * math.sin(u.tilt / 2) - 0.035) < 1e-12   # the rim corner moves one radius
    zero = jnp.zeros(6)
    assert bool(effects.is_correct(zero.at[0].set(0.034), zero, u.position, u.tilt, u.n_rotation))
    assert not bool(effects.is_correct(zero.at[0].set(0.036), zero, u.position, u.tilt, u.n_rotation))
    assert bool(effects.is_correct(zero.at[3].set(u.tilt - 0.01), zero, u.position, u.tilt, u.n_rotation))
    assert not bool(effects.is_correct(zero.at[3].set(u.tilt + 0.01), zero, u.position, u.tilt, u.n_rotation))
    np.testing.assert_allclose(effects.scale(jnp.asarray([0.035, 0, 0, u.tilt, 0, 0]), u), [1, 0, 0, 1, 0, 0],
                               rtol=1e-6)


def test_jit_vmap_equals_loop():
    r = jax.random.normal(jax.random.key(0), (4, 7, 6))
    batched = jax.jit(jax.vmap(reach_effect.learner_effect))(r)
    for i in range(4):
        np.testing.assert_allclose(batched[i], reach_effect.learner_effect(r[i]), atol=1e-6)
    assert np.all(np.isfinite(np.asarray(batched)))


def _spin_memory(s, rng):
    eff = np.asarray(s.memory.effect).copy()
    eff[:, 3:] = _spun(eff[:, 3:], rng.uniform(-math.pi, math.pi, len(eff)))
    return s.replace(memory=s.memory.replace(effect=jnp.asarray(eff)))


def test_spin_about_the_object_axis_is_the_same_effect_in_gamma_splitting_and_error():
    rng = np.random.default_rng(1)
    s = state()
    spun = _spin_memory(s, rng)
    assert np.abs(np.asarray(spun.memory.effect - s.memory.effect)).max() > 1.0     # raw rotations differ
    r = jnp.asarray(0, jnp.int32)
    # forward-model target and prediction
    a = jnp.asarray(np.asarray(s.memory.actions[3]))
    predict = jax.jit(learner.predict)
    np.testing.assert_allclose(predict(spun, a, r), predict(s, a, r), atol=1e-4)
    # γ: the correctness of loop predictions of outcomes that differ only by spin
    keys = jax.random.split(jax.random.key(2), 40)
    verdicts = []
    for k in keys:
        a_k, r_k = ask(k, s)
        out = one(execute(jax.random.fold_in(k, 1), a_k[None]))
        spun_out = out.replace(effect=out.effect.at[3:].set(jnp.asarray(_spun(np.asarray(out.effect[3:])[None],
                                                                                np.asarray([2.0]))[0])))
        c, c_spun = (tell(s, a_k, r_k, o).memory.correct[s.t] for o in (out, spun_out))
        assert bool(c) == bool(c_spun)
        verdicts.append(bool(c))
    assert 0 < sum(verdicts) < len(verdicts)      # both kinds of prediction were compared
    # splitting: the 60 candidates score alike and the same cut wins
    best_split = jax.jit(learner.best_split)
    dim, value, ok = best_split(s, r)
    dim_s, value_s, ok_s = best_split(spun, r)
    assert (int(dim), float(value), bool(ok)) == (int(dim_s), float(value_s), bool(ok_s))
    # generalisation error
    n = 60
    test = evaluation.TestSet(actions=s.memory.actions[:n], effect=s.memory.effect[:n], valid=s.memory.valid[:n])
    test_spun = test.replace(effect=spun.memory.effect[:n])
    test_error = jax.jit(evaluation.test_error)
    np.testing.assert_allclose(test_error(s, test_spun), test_error(s, test), rtol=1e-4)
