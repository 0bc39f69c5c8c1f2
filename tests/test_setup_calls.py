"""A pure world's set-up calls in chunks of a fixed width (``JaxWorld.setup_width``, ``in_chunks``), and the
robot world's ``--backend`` choices: auto, mjx, mujoco (the fused MJX path was withdrawn, docs/DESIGN.md)."""
import os

import jax
import jax.numpy as jnp
import numpy as np

from cli import as_typed
from lppa_jax.driver.worlds import call_world
from lppa_jax.protocols import JaxWorld, in_chunks
from lppa_jax.outcome import Outcome


def _counting_world():
    """A deterministic pure world whose outcome is a function of each row alone."""
    def execute(key, actions):
        n = actions.shape[0]
        return Outcome(effect=jnp.tile(actions[:, :1], (1, 6)) * 2.0, hand=jnp.zeros((n, 60, 3)),
                       contact=actions[:, 0] > 0, contact_time=jnp.zeros((n,), jnp.int32),
                       valid=jnp.ones((n,), bool), lifted=actions[:, 1])
    return execute


def test_set_up_calls_in_chunks_equal_one_call():
    """``JaxWorld(setup_width=W)``: set-up calls in chunks of W (last chunk padded, padding cut) give what one
    call of the whole width gives, for a world whose rows are independent."""
    a = np.asarray(jax.random.normal(jax.random.key(1), (7, 5)), np.float32)
    execute = _counting_world()
    whole = call_world(JaxWorld(execute), jax.random.key(0), 3, a)
    for w in (1, 3, 7, 16):
        chunked = call_world(JaxWorld(execute, setup_width=w), jax.random.key(0), 3, a)
        for x, y in zip(jax.tree.leaves(whole), jax.tree.leaves(chunked)):
            assert x.shape == y.shape
            np.testing.assert_array_equal(np.asarray(x), np.asarray(y))


def test_in_chunks_calls_only_its_width():
    """``in_chunks``: every call of ``fn`` sees exactly ``width`` rows of every row array, and the joined
    output is ``fn`` of all rows (a jitted two-argument ``fn`` with a pytree output)."""
    seen = []

    @jax.jit
    def fn(x, y):
        return {"sum": x + y, "first": x[:, 0]}

    def counted(x, y):
        seen.append((x.shape[0], y.shape[0]))
        return fn(x, y)

    x, y = np.arange(14.0).reshape(7, 2), np.ones((7, 2))
    for width in (1, 3, 7, 16):
        seen.clear()
        out = in_chunks(counted, width, x, y)
        assert set(seen) == {(width, width)} and len(seen) == -(-7 // width)
        np.testing.assert_array_equal(out["sum"], x + y)
        np.testing.assert_array_equal(out["first"], x[:, 0])


def test_mjx_on_a_cpu_gets_one_note_pointing_to_the_c_engine():
    from lppa_jax.driver.build import mjx_on_cpu_note

    note = mjx_on_cpu_note("mjx", "cpu:cpu")
    assert "--backend mujoco" in note and "--xla_backend_optimization_level=2" in note and "\n" not in note
    assert mjx_on_cpu_note("mjx", "gpu:NVIDIA H100 80GB HBM3") is None
    assert mjx_on_cpu_note("mujoco", "cpu:cpu") is None and mjx_on_cpu_note("auto", "cpu:cpu") is None


def test_backend_choice_and_help():
    """``auto`` keeps the host choice (the C engine on this CPU); the backends are auto, mjx and mujoco, for the
    robot worlds only; the withdrawn mjx-fused is refused in one line."""
    from experiments import options
    from lppa_jax.worlds.robot.execute import choose_backend

    assert choose_backend(30) == "mujoco"
    assert options.CHOICES["backend"] == ("auto", "mjx", "mujoco")
    help_text = " ".join(options.build_parser().format_help().split())
    assert "mjx-fused" not in help_text
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    code, _, err = as_typed("experiments.sweep", ["--world", "toy", "--backend", "mjx"], env=env)
    assert code == 2 and err.strip() == "error: --backend mjx applies to the robot worlds only (--world toy is pure JAX)"
    code, _, err = as_typed("experiments.sweep", ["--backend", "mjx-fused"], env=env)
    assert code == 2 and "mjx-fused" in err and "\n" not in err.strip()
