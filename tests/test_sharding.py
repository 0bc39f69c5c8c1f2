"""The run axis sharded over several (CPU host) devices gives the same sweep as one device."""
import os
import subprocess
import sys
import textwrap

import jax
import numpy as np
import pytest

from lppa_jax.sharding import mesh_size, run_mesh, shard_runs, to_host

SCRIPT = textwrap.dedent("""
    import sys
    import jax, numpy as np
    sys.path.insert(0, "tests")
    from learner_fixtures import sharded_sweep_config
    from lppa_jax import experiment as ex
    from lppa_jax.worlds import toy

    assert len(jax.devices()) == 4, jax.devices()
    # A two-point hyper-parameter grid as the extra run axis: 2 seeds × 2 points × 2 strategies = 8 runs.
    cfg = sharded_sweep_config()
    # The fused-scan path on one device against the host-loop path sharded over four (the scan path sharded
    # across processes is the next test, against this run's one-device arrays; scan and host paths agree on
    # one device in test_experiment.py).
    runs = {"one_scan": ex.run_experiment(cfg, ex.JaxWorld(toy.execute), devices=jax.devices()[:1]),
            "four_host": ex.run_experiment(cfg, toy.host_world(ex.world_key(cfg)), devices=jax.devices())}
    assert runs["one_scan"].n_devices == 1 and runs["four_host"].n_devices == 4
    ref = ex.run_arrays(runs["one_scan"])
    np.savez(sys.argv[1], **{k: v for k, v in ref.items() if v.dtype.kind in "biuf"})
    for name in ("four_host",):
        got = ex.run_arrays(runs[name])
        for k in ref:
            if ref[k].dtype.kind in "biu":
                np.testing.assert_array_equal(ref[k], got[k], err_msg=f"{name}: {k}")
            elif ref[k].dtype.kind == "f":
                np.testing.assert_allclose(ref[k], got[k], rtol=1e-5, atol=1e-6, err_msg=f"{name}: {k}")
        np.testing.assert_allclose(runs[name].hand_error, runs["one_scan"].hand_error, rtol=1e-4, atol=1e-6)
    r = runs["one_scan"]
    seed, point, strategy = cfg.run_index()
    np.testing.assert_array_equal(r.run_point, point)
    np.testing.assert_allclose(np.asarray(r.states.params.epsilon), np.where(point == 0, 0.1, 0.5))
    np.testing.assert_array_equal(np.asarray(r.states.params.tau), np.where(point == 0, 5, 8))
    grid = ex.summarize(r)["grid"]
    assert [g["point"] for g in grid] == [{"epsilon": 0.1}, {"epsilon": 0.5, "tau": 8}]
    assert set(grid[1]["strategies"]) == {"lppa", "random"}
    # Placement is said, not guessed: a shared array is refused by shard_runs and replicated by replicate.
    from lppa_jax.sharding import replicate, run_mesh, shard_runs
    mesh = run_mesh(8, jax.devices())
    try:
        shard_runs({"shared": np.ones(3)}, mesh, 8)
        raise AssertionError("shard_runs accepted an array without the run axis")
    except ValueError as e:
        assert "no leading run axis of 8" in str(e)
    assert replicate(np.ones(8), mesh).sharding.is_fully_replicated
    assert not shard_runs(np.ones((8, 2)), mesh, 8).sharding.is_fully_replicated
    print("SHARDED-EQUALS-UNSHARDED", int(ref["split_n"].sum()))
""")


@pytest.fixture(scope="module")
def four_devices(tmp_path_factory):
    """SCRIPT in a process with 4 forced CPU host devices: (its completed process, the one-device run's arrays)."""
    single = tmp_path_factory.mktemp("sharding") / "single.npz"
    env = dict(os.environ, XLA_FLAGS=os.environ.get("XLA_FLAGS", "") + " --xla_force_host_platform_device_count=4",
               JAX_PLATFORMS="cpu")
    p = subprocess.run([sys.executable, "-c", SCRIPT, str(single)], capture_output=True, text=True, env=env,
                       timeout=900)
    return p, single


def test_sharded_sweep_equals_unsharded(four_devices):
    p, _ = four_devices
    assert p.returncode == 0, p.stderr[-3000:]
    assert "SHARDED-EQUALS-UNSHARDED" in p.stdout
    assert int(p.stdout.split("SHARDED-EQUALS-UNSHARDED")[1].split()[0]) > 0   # the runs did split regions


def test_two_processes_give_the_single_process_sweep(four_devices, tmp_path):
    """jax.distributed with two local CPU processes (gloo collectives): the run axis spans both, and the
    arrays equal the one-device run of the same config (written by the 4-device process)."""
    import socket

    p, single = four_devices
    assert p.returncode == 0, p.stderr[-3000:]
    with socket.socket() as sock:
        sock.bind(("localhost", 0))
        port = sock.getsockname()[1]
    base = dict(os.environ, JAX_PLATFORMS="cpu", JAX_CPU_COLLECTIVES_IMPLEMENTATION="gloo")
    script = os.path.join(os.path.dirname(__file__), "multiprocess_sweep.py")
    procs = [subprocess.Popen([sys.executable, script, str(tmp_path / "multi.npz"), "scan"], stdout=subprocess.PIPE,
                              stderr=subprocess.STDOUT, text=True,
                              env=dict(base, JAX_COORDINATOR_ADDRESS=f"localhost:{port}", JAX_NUM_PROCESSES="2",
                                       JAX_PROCESS_ID=str(i)))
             for i in range(2)]
    outs = [p.communicate(timeout=900)[0] for p in procs]
    assert all(p.returncode == 0 for p in procs), outs
    assert all("of 2 devices 2" in o for o in outs)
    a, b = np.load(single), np.load(tmp_path / "multi.npz")
    assert set(a.files) == set(b.files)
    for k in a.files:
        if a[k].dtype.kind in "biu":
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
        else:
            np.testing.assert_allclose(a[k], b[k], rtol=1e-5, atol=1e-6, err_msg=k)


def test_the_mesh_uses_the_most_devices_that_divide_the_runs():
    assert mesh_size(30, 8) == 6 and mesh_size(1000, 8) == 8 and mesh_size(7, 4) == 1
    assert run_mesh(8, jax.devices()[:1]) is None


def test_shard_runs_is_the_identity_on_one_device_and_to_host_gathers():
    x = {"runs": np.arange(12.0).reshape(4, 3), "shared": np.ones(5)}
    assert shard_runs(x, None, 4) is x
    mesh = run_mesh(4, jax.devices()[:1])
    assert mesh is None
    np.testing.assert_array_equal(to_host(jax.numpy.asarray(x["runs"])), x["runs"])


def test_tree_to_host_gives_numpy_leaves_in_one_copy():
    from lppa_jax.sharding import tree_to_host

    tree = {"a": jax.numpy.arange(6.0).reshape(2, 3), "b": (np.ones(2), jax.numpy.zeros((), jax.numpy.int32))}
    got = tree_to_host(tree)
    assert jax.tree.structure(got) == jax.tree.structure(tree)
    assert all(isinstance(x, np.ndarray) for x in jax.tree.leaves(got))
    np.testing.assert_array_equal(got["a"], np.arange(6.0).reshape(2, 3))
    assert got["b"][1].dtype == np.int32
