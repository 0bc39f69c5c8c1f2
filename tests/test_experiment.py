import json

import numpy as np
import pytest

from learner_fixtures import CONFIG, PARAMS
from lppa_jax import experiment as ex
from lppa_jax.worlds import toy
from lppa_jax.hand import model as hand_model
from lppa_jax.worlds.robot import effect as reach_effect
from lppa_jax.hand.model import HandModelConfig

HAND = HandModelConfig(hidden_size=8, steps=10, batch_size=8, retrain_interval=40)
CFG = ex.ExperimentConfig(n_seeds=2, strategies=("lppa", "random"), n_interactions=200, n_bootstrap=120,
                          n_test=100, chunk=40, learner=CONFIG, params=PARAMS, hand=HAND)
HAND_CALLS = []


@pytest.fixture(scope="module")
def scan_result():
    """Also records every call of the vmapped hand retraining (model axes of its parameters)."""
    original = hand_model.retrain_and_evaluate

    def counting(params, *args, **kwargs):
        HAND_CALLS.append(tuple(params["scale"].shape))
        return original(params, *args, **kwargs)

    hand_model.retrain_and_evaluate = counting
    try:
        return ex.run_experiment(CFG, ex.JaxWorld(toy.execute))
    finally:
        hand_model.retrain_and_evaluate = original


def test_hand_models_train_vmapped_once_per_point(scan_result):
    """One batched call per retraining point over all runs × family slots — no Python loop over models."""
    assert scan_result.hand_t.tolist() == [120, 160, 200]
    assert HAND_CALLS == [(CFG.n_runs, 2)] * 3
    assert scan_result.hand_error.shape == (CFG.n_runs, 3, 2) and np.all(np.isfinite(scan_result.hand_error))
    he = ex.summarize(scan_result)["strategies"]["lppa"]["hand_error"]
    assert he["t"] == [120, 160, 200] and np.shape(he["per_seed_grasp"]) == (CFG.n_seeds, 3)


def test_schedule_bounds_include_hand_points_and_not_checkpoints():
    import dataclasses
    cfg = dataclasses.replace(CFG, hand=dataclasses.replace(HAND, retrain_interval=30), checkpoint_every=50)
    sch = ex.schedule(cfg)
    assert sch.bounds == (120, 150, 160, 180, 200) and sch.hand_t == (120, 150, 180, 200)
    assert sch.checkpoint_t == (120, 180, 200)
    assert ex.schedule(dataclasses.replace(cfg, checkpoint_every=0)).bounds == sch.bounds


def _assert_phases(phases, names, steps):
    assert names <= set(phases), set(phases)
    for name in names:
        row = phases[name]
        assert row["count"] >= 1 and 0.0 <= row["first_s"] <= row["total_s"]
    loop = [n for n in names if n.startswith("loop/") and n != "loop/scan chunk"]
    assert all(phases[n]["count"] == steps for n in loop)          # once per loop step


def test_scan_path_equals_host_path(scan_result):
    host = ex.run_experiment(CFG, toy.host_world(ex.world_key(CFG)))
    # Each result carries its own wall time per phase (lppa_jax.timing): the fused scan times its chunks,
    # the host loop each of its four steps.
    steps = CFG.n_interactions - CFG.n_bootstrap
    _assert_phases(scan_result.phases, {"setup/test set", "setup/bootstrap world", "setup/state",
                                        "loop/scan chunk", "boundary/test error", "boundary/hand models"}, steps)
    _assert_phases(host.phases, {"setup/test set", "loop/ask", "loop/world", "loop/tell", "loop/records",
                                 "boundary/hand models"}, steps)
    assert "loop/ask" not in scan_result.phases
    a, b = ex.run_arrays(scan_result), ex.run_arrays(host)
    for k in a:
        if a[k].dtype.kind in "biu":
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)          # every discrete decision identical
        elif a[k].dtype.kind == "f":
            np.testing.assert_allclose(a[k], b[k], rtol=1e-5, atol=1e-6, err_msg=k)
        else:
            assert np.array_equal(a[k], b[k]), k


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


def test_sweep_cli_rejects_bad_input_in_one_line(capsys):
    # (as a user types them, in fresh processes: tests/test_bad_inputs.py)
    from cli import assert_one_line_refusal, in_process
    from experiments import sweep

    for args in (["--seeds", "0"], ["--strategies", "lppa,nope"], ["--interactions", "100", "--bootstrap", "500"]):
        assert_one_line_refusal(in_process(sweep.main, ["--world", "toy", *args], capsys), args)


def test_batch_k_keeps_one_record_per_interaction_and_both_paths_agree(scan_result, tmp_path):
    """K = 4 interactions per run per step from one LP snapshot: the fused scan and the host loop still
    give identical decisions, every interaction has its record and hand row, and the groups are real (the
    regions drawn within a group come from one snapshot, so K = 4 differs from K = 1)."""
    import dataclasses

    cfg = dataclasses.replace(CFG, batch=4)
    scan = ex.run_experiment(cfg, ex.JaxWorld(toy.execute))
    host = ex.run_experiment(cfg, toy.host_world(ex.world_key(cfg)))
    a, b = ex.run_arrays(scan), ex.run_arrays(host)
    for k in a:
        if a[k].dtype.kind == "f":
            np.testing.assert_allclose(a[k], b[k], rtol=1e-5, atol=1e-6, err_msg=k)
        else:
            np.testing.assert_array_equal(a[k], b[k], err_msg=k)
    steps = cfg.n_interactions - cfg.n_bootstrap
    assert scan.records.region.shape == (cfg.n_runs, steps)
    assert host.phases["loop/ask"]["count"] == steps // 4          # one ask and one world call per group
    assert np.all(np.asarray(scan.states.t) == cfg.n_interactions)  # memory time advanced per interaction
    lp = scan.records.lp.reshape(cfg.n_runs, steps // 4, 4, 2)
    np.testing.assert_array_equal(lp, np.broadcast_to(lp[:, :, :1], lp.shape))   # one snapshot per group
    assert scan_result.records.region.shape == scan.records.region.shape
    assert not np.array_equal(scan_result.records.region, scan.records.region)
    assert np.all(np.isfinite(scan.hand_error)) and np.all(np.isfinite(scan.test_error))
    # An action whose region split earlier in its group is credited to the child that holds it.
    t0 = cfg.n_bootstrap
    credited, drawn, valid = a["memory_region"][:, t0:], a["step_region"], a["memory_valid"][:, t0:]
    moved = valid & (credited != drawn)
    assert moved.any()
    for run, slot, root in zip(np.nonzero(moved)[0], credited[moved], drawn[moved]):
        while slot != root and slot >= 0:
            slot = a["region_parent"][run, slot]
        assert slot == root
    k1 = ex.run_arrays(scan_result)
    assert np.all((k1["memory_region"][:, t0:] == k1["step_region"])[k1["memory_valid"][:, t0:]])

    # Killed after the first chunk and resumed: the host world continues at the right call (one per group).
    class Killed(Exception):
        pass

    def kill(done):
        if done >= 40:
            raise Killed

    ckpt = dataclasses.replace(cfg, checkpoint_every=40)
    with pytest.raises(Killed):
        ex.run_experiment(ckpt, toy.host_world(ex.world_key(cfg)), progress=kill, checkpoint_dir=str(tmp_path))
    resumed = ex.run_arrays(ex.run_experiment(ckpt, toy.host_world(ex.world_key(cfg)),
                                              checkpoint_dir=str(tmp_path), resume=True, report=lambda line: None))
    for k in b:
        np.testing.assert_array_equal(resumed[k], b[k], err_msg=k)


def test_batch_must_divide_every_stretch_between_boundaries():
    import dataclasses

    with pytest.raises(ValueError, match="batch=3 must divide"):
        dataclasses.replace(CFG, batch=3).validate()
    with pytest.raises(ValueError, match="batch=0 out of range"):
        dataclasses.replace(CFG, batch=0).validate()


def test_gamma_summary_is_the_loop_predictions_correctness(scan_result):
    """summary.json's γ per family recomputed from the memory; LP-non-zero share from records."""
    from lppa_jax import effects
    from lppa_jax.labels import Family

    s = ex.summarize(scan_result)["strategies"]["lppa"]
    g = s["gamma"]
    assert g["t"] == s["family_share"]["t"]
    rows = np.flatnonzero(scan_result.run_strategy == 0)
    mem = scan_result.states.memory
    t0 = CFG.n_bootstrap
    for f, name in ((Family.GRASP, "grasp"), (Family.PUSH, "push")):
        drawn = np.asarray(mem.scored)[rows, t0:] & (np.asarray(mem.family)[rows, t0:] == f)
        hits = drawn & np.asarray(mem.correct)[rows, t0:]
        assert g["correct_share"][f"n_{name}"] == drawn.sum()
        if drawn.sum():
            assert abs(g["correct_share"][name] - hits.sum() / drawn.sum()) < 1e-12
        first = drawn[:, :CFG.chunk].sum(1)
        ratio = hits[:, :CFG.chunk].sum(1)[first > 0] / first[first > 0]
        assert (g[name][0] is None) == (ratio.size == 0)
        if ratio.size:
            assert abs(g[name][0] - ratio.mean()) < 1e-12 and abs(g[f"{name}_std"][0] - ratio.std()) < 1e-12
    nonzero = np.asarray(scan_result.records.lp_nonzero)[rows]
    assert g["lp_nonzero_share"] == nonzero.mean() and len(g["lp_nonzero_per_seed"]) == CFG.n_seeds
    assert g["tolerance"] == {"pos_tol_m": np.float32(reach_effect.UNITS.position).item(),
                              "tilt_tol_rad": np.float32(reach_effect.UNITS.tilt).item()}
    json.dumps(g, allow_nan=False)                       # nulls, never NaN
