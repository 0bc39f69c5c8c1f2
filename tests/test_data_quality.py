"""lppa_jax.results.data_quality and python -m experiments.data_quality: the shared learners' error is the sweep's test
error (jit, vmap), the bootstrap state read back from a sweep's arrays is the one the sweep built, the replay of a
run's interactions told to their recorded regions regrows that run's tree and error exactly, the paired contrasts
and their corrected intervals; the command on a tiny toy sweep of its own, and its one-line refusals."""
import dataclasses
import json
import os

import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax.results import data_quality as dq
from lppa_jax import effects

UNITS = effects.EffectUnits(position=0.5, tilt=0.25, n_rotation=1)
TINY = ["--world", "toy", "--seeds", "2", "--interactions", "260", "--bootstrap", "120", "--test", "60",
        "--chunk", "70", "--hand-interval", "0", "--strategies", "lppa,variance", "--no-figures"]


def test_scaled_error_is_the_test_errors_norm_under_jit_and_vmap():
    key = jax.random.key(0)
    pred, obs = jax.random.normal(key, (2, 3, 7, 3))
    valid = jnp.array([[True] * 5 + [False] * 2, [True, False] * 3 + [True], [False] * 7])
    want = []
    for p, o, v in zip(np.asarray(pred), np.asarray(obs), np.asarray(valid)):
        d = p - o
        e = np.sqrt((d[:, 0] / 0.5) ** 2 + (d[:, 1] / 0.5) ** 2 + (d[:, 2] / 0.25) ** 2)
        want.append(e[v].mean() if v.any() else 0.0)
    f = lambda p, o, v: dq.scaled_error(p, o, v, UNITS)
    np.testing.assert_allclose([float(f(*a)) for a in zip(pred, obs, valid)], want, rtol=1e-6)
    np.testing.assert_allclose(jax.jit(jax.vmap(f))(pred, obs, valid), want, rtol=1e-6)


def test_contrasts_pair_by_seed_and_bonferroni_widens():
    rng = np.random.default_rng(0)
    seeds = np.repeat(np.arange(10), 3)
    strategy = np.tile([0, 1, 2], 10)
    base = rng.normal(size=10)
    errors = np.stack([base, base + 0.5 + 0.1 * rng.normal(size=10), base - 0.2 + 0.1 * rng.normal(size=10)], 1).ravel()
    out = dq.contrasts(errors, seeds, strategy, ["lppa", "random", "variance"])
    assert out["family_size"] == 2 and out["corrected_level"] == pytest.approx(0.975)
    for name, shift in (("random", 0.5), ("variance", -0.2)):
        c = out["contrasts"][name]
        diff = errors[strategy == (1 if name == "random" else 2)] - base
        assert c["n_seeds"] == 10 and c["mean"] == pytest.approx(diff.mean())
        for kind in ("bootstrap", "t"):
            lo, hi = c[kind]
            wlo, whi = c["bonferroni_" + kind]
            assert wlo < lo < c["mean"] < hi < whi
        assert c["t"][0] < shift < c["t"][1]
    wider = dq.contrasts(errors, seeds, strategy, ["lppa", "random", "variance"], family_size=5)
    assert wider["family_size"] == 5 and wider["corrected_level"] == pytest.approx(0.99)
    for name in ("random", "variance"):
        c, w = out["contrasts"][name], wider["contrasts"][name]
        assert w["t"] == c["t"] and w["bonferroni_t"][0] < c["bonferroni_t"][0] < c["bonferroni_t"][1] < w["bonferroni_t"][1]
    with pytest.raises(ValueError, match="family size 1: a whole number ≥ the 2 contrasts against lppa"):
        dq.contrasts(errors, seeds, strategy, ["lppa", "random", "variance"], family_size=1)
    assert dq.bootstrap_interval([1.0]) is None and dq.bootstrap_interval([1.0, 1.0]) == (1.0, 1.0)
    assert dq.bootstrap_interval([0.0, 1.0, 2.0, 3.0]) == dq.bootstrap_interval([0.0, 1.0, 2.0, 3.0])


def test_knn_and_forest_learn_a_smooth_map():
    """On data from a smooth map, both learners beat predicting 0, k = 1 on the test points themselves is exact,
    and the forest is the same on a second fit (fixed random_state)."""
    from lppa_jax.task import Task

    class Flat(Task):
        def sample_actions(self, key, n):
            return jax.random.uniform(key, (n, 2), minval=-1.0)

        def units(self):
            return effects.EffectUnits(position=0.1, tilt=1.0, n_rotation=0)

        def family_score(self, e):
            return e[:, 0]

    flat = Flat()
    rng = np.random.default_rng(1)
    a = rng.uniform(-1, 1, (400, 2)).astype(np.float32)
    e = np.stack([np.sin(3 * a[:, 0]), a[:, 0] * a[:, 1]], 1).astype(np.float32)
    test_a, test_e, valid = a[:60], e[:60], np.ones(60, bool)
    units = flat.units()
    zero = float(dq.scaled_error(jnp.zeros_like(test_e), test_e, valid, units))
    mean, std = a.mean(0), a.std(0)
    knn = dq.knn_error(flat, units, a[60:], e[60:], test_a, test_e, valid, mean, std)
    forest = dq.forest_error(flat, units, a[60:], e[60:], test_a, test_e, valid)
    assert knn < 0.3 * zero and forest < 0.3 * zero, (knn, forest, zero)
    assert dq.knn_error(flat, units, a, e, test_a, test_e, valid, mean, std, k=1) == pytest.approx(0.0, abs=1e-5)
    assert dq.forest_error(flat, units, a[60:], e[60:], test_a, test_e, valid) == forest


@pytest.fixture(scope="module")
def tiny_sweep(tmp_path_factory):
    from experiments import sweep

    out = str(tmp_path_factory.mktemp("dq") / "toy")
    assert sweep.main([*TINY, "--out", out]) == 0
    return out


def test_the_bootstrap_state_and_lppas_tree_are_rebuilt_exactly(tiny_sweep):
    """From the sweep's runs.npz and config.json: the rebuilt test set and bootstrap state give the sweep's first
    test error, and LPPA's runs retold to their recorded regions (``replay`` under jit, vmapped) its last; the
    vmapped replay equals replaying each run alone.  (Told to the leaf that holds each action instead, as the
    lppa_tree learner tells every strategy's data, LPPA's own runs grow another tree: an action sampled in its
    region's box may lie outside it, and the two initial boxes overlap.)"""
    from experiments import data_quality as cmd
    from lppa_jax import learner
    from lppa_jax.registry import learner_strategies

    with np.load(os.path.join(tiny_sweep, "runs.npz")) as z:
        arrays = {k: z[k] for k in z.files}
    cfg, world, _ = cmd.sweep_setup(tiny_sweep)
    test = cmd.test_set(tiny_sweep, cfg, world, os.path.join(tiny_sweep, "cache", "t.npz"))
    errors, check = cmd.lppa_tree_errors(cfg, arrays, test, lambda msg: None)
    assert check["bootstrap_max_abs_diff"] < 1e-6 and check["lppa_retold_max_abs_diff"] < 1e-6, check
    assert errors.shape == (4,) and np.all(np.isfinite(errors))
    lcfg = dataclasses.replace(cfg.resolved_learner(), strategies=learner_strategies(["lppa"]))
    n = cfg.n_bootstrap
    boot = dq.bootstrap_result(arrays, 0, n)
    np.testing.assert_array_equal(boot.actions, arrays["memory_actions"][0, :n])
    assert len(boot.region_family) == int(np.sum((arrays["region_parent"][0] < 0) & arrays["region_used"][0]))
    states = [learner.init(jax.random.key(r), lcfg, dq.bootstrap_result(arrays, r, n), cfg.params) for r in (0, 1)]
    loop = lambda k, r: jnp.asarray(arrays[k][r, n:])
    one = jax.jit(dq.replay)
    each = [one(s, loop("memory_actions", r), loop("memory_effect", r), loop("memory_valid", r))
            for r, s in enumerate(states)]
    batch = jax.tree.map(lambda *x: jnp.stack(x), *states)
    both = jax.jit(jax.vmap(dq.replay))(batch, loop("memory_actions", slice(0, 2)), loop("memory_effect", slice(0, 2)),
                                         loop("memory_valid", slice(0, 2)))
    for r, s in enumerate(each):
        np.testing.assert_array_equal(np.asarray(s.regions.leaf), np.asarray(both.regions.leaf[r]))
        np.testing.assert_array_equal(np.asarray(s.memory.region), np.asarray(both.memory.region[r]))
        assert int(s.t) == cfg.n_interactions


def test_the_command_writes_its_table(tiny_sweep, tmp_path, capsys):
    from experiments import data_quality as cmd

    out = str(tmp_path / "dq")
    assert cmd.main([tiny_sweep, "--out", out, "--learners", "knn,forest"]) == 0
    table = json.load(open(os.path.join(out, "table.json")))
    res = table["results"][0]
    assert set(res["learners"]) == {"own_tree", "knn", "forest"}
    for lr in res["learners"].values():
        c = lr["contrasts"]["variance"]       # run_strategy holds registry ids: variance is 2, its second row
        assert c["n_seeds"] == 2 and np.isfinite(c["mean"]) and lr["family_size"] == 1
        assert len(lr["per_run"]) == 4
    md = open(os.path.join(out, "table.md")).read()
    assert "| knn | variance |" in md and "Bonferroni" in md
    assert res["strategies"] == ["lppa", "variance"]
    assert os.path.isfile(os.path.join(out, "cache", "toy-test_set.npz"))
    wide = str(tmp_path / "dq5")             # the same sweep as one of a family of 5 contrasts
    assert cmd.main([tiny_sweep, "--out", wide, "--learners", "knn", "--family-size", "5"]) == 0
    lr = json.load(open(os.path.join(wide, "table.json")))["results"][0]["learners"]["knn"]
    assert lr["family_size"] == 5 and lr["corrected_level"] == pytest.approx(0.99)
    assert lr["contrasts"]["variance"]["t"] == res["learners"]["knn"]["contrasts"]["variance"]["t"]
    assert "m = 5, given" in open(os.path.join(wide, "table.md")).read()
    capsys.readouterr()
    assert cmd.main([tiny_sweep, "--out", wide, "--family-size", "0"]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "--family-size 0:" in err and "give at least 1" in err


def test_bad_input_in_one_line(tmp_path, capsys):
    from experiments import data_quality as cmd

    record = tmp_path / "record"
    record.mkdir()
    np.savez(record / "evidence.npz", run_seed=np.zeros(1))
    assert cmd.main([str(record), "--out", str(tmp_path / "o")]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "git show f07f3f3:" in err and "evidence.npz" in err
    empty = tmp_path / "empty"
    empty.mkdir()
    assert cmd.main([str(empty), "--out", str(tmp_path / "o")]) == 2
    assert "no runs.npz" in capsys.readouterr().err
    assert cmd.main([str(empty), "--out", str(tmp_path / "o"), "--learners", "svm"]) == 2
    assert "choose from knn, forest, lppa_tree" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cmd.main([str(empty)])                       # --out is required
    assert "--out" in capsys.readouterr().err
    with pytest.raises(SystemExit):
        cmd.main(["--help"])
    assert "git show f07f3f3" in " ".join(capsys.readouterr().out.split())
