"""The robot world as one pure JAX function (lppa_jax/world/fused.py, ``--backend mjx-fused``): its outcome
against the host MJX path, invalid and diverged interactions flagged, and a tiny sweep through the scan
driver against the same sweep on the host driver."""
import json
import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from cli import as_typed
from lppa_jax.driver.worlds import call_world
from lppa_jax.protocols import JaxWorld, in_chunks
from lppa_jax.labels import Category
from lppa_jax.outcome import Outcome


@pytest.mark.slow
def test_fused_world_outcome_equals_the_host_mjx_path(mjx_runs):
    """A grasp, a push and an unreachable action: the same categories, contact times and flags, effects and
    hand paths to float precision (the plans are computed at the host planner's widths, so they are equal)."""
    r = np.load(mjx_runs / "parity.npz")
    n = r["host_category"].shape[0]
    assert r["host_category"].tolist() == [Category.GRASP, Category.PUSH, Category.INVALID]
    np.testing.assert_array_equal(r["fused_category"][:n], r["host_category"])
    for field in ("valid", "contact", "contact_time"):
        np.testing.assert_array_equal(r[f"fused_{field}"][:n], r[f"host_{field}"])
    np.testing.assert_allclose(r["fused_effect"][:n], r["host_effect"], atol=1e-5)
    np.testing.assert_allclose(r["fused_hand"][:n], r["host_hand"], atol=1e-5)
    np.testing.assert_allclose(r["fused_lifted"][:n], r["host_lifted"], atol=1e-5)
    assert not r["fused_valid"][2] and np.all(r["fused_effect"][2] == 0.0)      # the IK failure: flagged, zeroed


@pytest.mark.slow
def test_a_diverged_fused_interaction_is_flagged_never_averaged_in(mjx_runs):
    """A NaN action (the host path refuses it before planning; inside a program it runs): NaN plan, NaN
    physics, and the outcome says invalid with zero effect and hand, no NaN left to average in."""
    r = np.load(mjx_runs / "parity.npz")
    assert r["fused_category"][3] == Category.INVALID and not r["fused_valid"][3]
    assert np.all(r["fused_effect"][3] == 0.0) and np.all(r["fused_hand"][3] == 0.0)
    assert np.isfinite(r["fused_lifted"][3])


SWEEPS = pytest.mark.parametrize("suffix, k", [("", 1)])   # tests/mjx_runs.py's sweep: fused{suffix}/, …


@pytest.mark.slow
@SWEEPS
def test_tiny_fused_sweep_runs_through_the_scan_driver(mjx_runs, suffix, k):
    """``sweep --world robot --backend mjx-fused`` end to end: the loop is one jitted scan chunk
    (no host world phase), every output written, K interactions per run per loop step."""
    out = mjx_runs / f"fused{suffix}"
    summary = json.loads((out / "summary.json").read_text())
    assert summary["timing"]["backend"] == "mjx-fused (jax)"
    phases = summary["timing"]["phases"]
    assert "loop/scan chunk" in phases and "loop/world" not in phases
    assert (out / "stderr.txt").read_text().count("note: MJX on a CPU runs ≈ 25× slower than the C engine") == 1
    args = json.loads((out / "config.json").read_text())["args"]
    assert args["backend"] == "mjx-fused" and args["batch"] == k
    # --no-figures skips the figures and the report, never the verdicts (compare and robustness read them)
    assert (out / "verdicts.json").is_file() and not (out / "report.md").exists()
    assert "8.7a" in json.loads((out / "verdicts.json").read_text())
    runs = np.load(out / "runs.npz")
    assert runs["eval_t"].tolist() == [10, 10 + k, 10 + 2 * k]      # two loop steps of K, one per chunk
    n_runs = 2 // k                                                 # R·K = 2 rows per world call
    assert runs["test_error"].shape == (n_runs, 3) and np.all(np.isfinite(runs["test_error"]))
    assert runs["step_t"].tolist() == list(range(10, 10 + 2 * k))   # a record per interaction
    assert runs["memory_actions"].shape == (n_runs, 10 + 2 * k, 5)
    assert runs["step_region"].shape == (n_runs, 2 * k)


@pytest.mark.slow
@SWEEPS
def test_fused_sweep_resumed_from_its_first_checkpoint_ends_bit_identically(mjx_runs, suffix, k):
    """``sweep --resume`` on the fused path, from the state a kill after the first loop step's checkpoint
    leaves: every array of ``runs.npz`` equal to the uninterrupted sweep's, bit for bit."""
    fused = np.load(mjx_runs / f"fused{suffix}" / "runs.npz")
    resumed = np.load(mjx_runs / f"fused{suffix}_resumed" / "runs.npz")
    summary = json.loads((mjx_runs / f"fused{suffix}_resumed" / "summary.json").read_text())
    assert summary["timing"]["resumed_from"] == 10 + k and summary["timing"]["backend"] == "mjx-fused (jax)"
    assert sorted(fused.files) == sorted(resumed.files)
    for name in fused.files:
        np.testing.assert_array_equal(fused[name], resumed[name], err_msg=name)


@pytest.mark.slow
@SWEEPS
def test_fused_sweep_makes_the_host_paths_decisions(mjx_runs, suffix, k):
    """The same sweep on the host driver with the host MJX path (same keys, same width R·K): the same
    bootstrap, regions, actions, categories and learner decisions; floats to float precision."""
    fused, host = np.load(mjx_runs / f"fused{suffix}" / "runs.npz"), np.load(mjx_runs / f"host_runs{suffix}.npz")
    assert host["step_t"].tolist() == fused["step_t"].tolist() == list(range(10, 10 + 2 * k))
    assert sorted(fused.files) == sorted(host.files)
    for name in fused.files:
        a, b = fused[name], host[name]
        if a.dtype.kind == "f":
            np.testing.assert_allclose(a, b, atol=1e-4, rtol=1e-4, equal_nan=True, err_msg=name)
        else:
            np.testing.assert_array_equal(a, b, err_msg=name)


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


def test_the_fused_world_is_built_for_the_loops_width():
    """``--backend mjx-fused`` with K interactions per run per step: the robot world is built for R·K rows a
    call (the scan driver's world call), and its set-up calls go in chunks of that width (nothing compiled)."""
    from experiments import options
    from lppa_jax.driver import build

    args, _ = options.resolve_args(["--world", "robot", "--backend", "mjx-fused", "--seeds", "2", "--strategies",
                                  "lppa,random", "--batch", "3", "--interactions", "40", "--bootstrap", "10",
                                  "--chunk", "6", "--hand-interval", "0"])
    cfg = build.experiment_config(args, options.validate(args))
    world, _, engine = build.world(args, cfg)
    assert isinstance(world, JaxWorld) and engine == {"backend": "mjx-fused (jax)", "engine": "mjx (jax)",
                                                      "plans_on": "cpu"}
    assert cfg.n_runs == 4 and cfg.batch == 3 and world.setup_width == 12


def test_mjx_on_a_cpu_gets_one_note_pointing_to_the_c_engine():
    from lppa_jax.driver.build import mjx_on_cpu_note

    for backend in ("mjx", "mjx-fused (jax)"):
        note = mjx_on_cpu_note(backend, "cpu:cpu")
        assert "--backend mujoco" in note and "--xla_backend_optimization_level=2" in note and "\n" not in note
    assert mjx_on_cpu_note("mjx-fused (jax)", "gpu:NVIDIA H100 80GB HBM3") is None
    assert mjx_on_cpu_note("mujoco", "cpu:cpu") is None and mjx_on_cpu_note("auto", "cpu:cpu") is None


def test_backend_choice_and_help():
    """``auto`` keeps the host choice (the C engine on this CPU); mjx-fused is a sweep backend of the robot
    worlds only, explained by ``--help``."""
    from experiments import options
    from lppa_jax.world import choose_backend

    assert choose_backend(30) == "mujoco"
    assert "mjx-fused" in options.CHOICES["backend"]
    help_text = " ".join(options.build_parser().format_help().split())
    assert "mjx-fused (MJX inside the jitted loop" in help_text and "auto never picks mjx-fused" in help_text
    code, _, err = as_typed("experiments.sweep", ["--world", "toy", "--backend", "mjx-fused"],
                            env=dict(os.environ, PYTHONPATH=os.getcwd()))
    assert code == 2 and err.strip() == \
        "error: --backend mjx-fused applies to the robot worlds only (--world toy is pure JAX)"
