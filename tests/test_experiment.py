import json
import subprocess
import sys

import numpy as np
import pytest

from learner_fixtures import CONFIG, PARAMS
from lppa_jax import experiment as ex, toy_world

CFG = ex.ExperimentConfig(n_seeds=2, strategies=("lppa", "random"), n_interactions=200, n_bootstrap=120,
                          n_test=100, chunk=40, learner=CONFIG, params=PARAMS)


@pytest.fixture(scope="module")
def scan_result():
    return ex.run_experiment(CFG, ex.JaxWorld(toy_world.execute))


def test_scan_path_equals_host_path(scan_result):
    host = ex.run_experiment(CFG, toy_world.HostToyWorld(ex.world_key(CFG)))
    a, b = ex.run_arrays(scan_result), ex.run_arrays(host)
    for k in a:
        if a[k].dtype.kind in "biu":
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)          # every discrete decision identical
        elif a[k].dtype.kind == "f":
            np.testing.assert_allclose(a[k], b[k], rtol=1e-5, atol=1e-6, err_msg=k)


def test_summary_keys(scan_result):
    s = ex.summarize(scan_result)
    assert set(s["bootstrap"]) >= {"grasp_fraction", "push_fraction", "miss_fraction", "invalid_fraction", "cluster_sizes"}
    for name in CFG.strategies:
        st = s["strategies"][name]
        assert set(st) >= {"test_error", "family_share", "lp", "splits", "hand_error"}
        assert len(st["test_error"]["t"]) == len(st["test_error"]["mean"]) == len(st["test_error"]["std"])
        assert len(st["test_error"]["per_seed"]) == CFG.n_seeds
        assert set(st["family_share"]) == {"t", "grasp", "push", "grasp_std", "push_std"}
        assert set(st["lp"]) == {"t", "grasp", "push", "grasp_std", "push_std"}
        assert all(set(x) == {"t", "family", "dim", "value", "parent"} for seed in st["splits"] for x in seed)
    json.dumps(s)
    assert np.all(np.isfinite(scan_result.test_error))


def test_sweep_cli_rejects_bad_input_in_one_line():
    for args in (["--seeds", "0"], ["--strategies", "lppa,nope"], ["--interactions", "100", "--bootstrap", "500"]):
        p = subprocess.run([sys.executable, "-m", "experiments.sweep", "--world", "toy", *args],
                           capture_output=True, text=True, timeout=60)
        assert p.returncode == 2 and p.stderr.startswith("error:") and "Traceback" not in p.stderr
        assert len(p.stderr.strip().splitlines()) == 1
