"""experiments.sweep: SIGKILL + --resume gives the uninterrupted result; damaged checkpoint fallback; hand error
in the summary; a resume refuses another configuration's checkpoints.  Every other rejected input:
tests/test_bad_inputs.py."""
import json
import os
import shutil

import numpy as np
import pytest

from conftest import steps as _steps
from experiments import sweep
from experiments import options
from lppa_jax import host
from lppa_jax.driver import build

def _load(out):
    with open(os.path.join(out, "summary.json")) as f:
        summary = json.load(f)
    summary.pop("timing")
    with np.load(os.path.join(out, "runs.npz")) as z:
        arrays = {k: z[k] for k in z.files}
    return summary, arrays


def _assert_identical(a, b):
    (sa, ra), (sb, rb) = a, b
    assert sa == sb
    assert set(ra) == set(rb)
    for k in ra:
        assert ra[k].dtype == rb[k].dtype and ra[k].shape == rb[k].shape, k
        assert np.array_equal(ra[k], rb[k], equal_nan=ra[k].dtype.kind == "f"), k


def test_killed_and_resumed_sweep_equals_uninterrupted(sweeps):
    """One command run twice, in two processes (one of them killed and resumed): runs.npz and summary.json
    bit for bit (results depend on the config and the seed only)."""
    out_a, out_b, killed_at = sweeps
    assert killed_at["steps"][-1] < 200                # it was killed part-way
    _assert_identical(_load(out_a), _load(out_b))
    assert _steps(out_b)[-1] == 200 and len(_steps(out_b)) == 2   # keeps the last 2


def test_damaged_newest_checkpoint_falls_back(sweeps, capsys):
    out_a, out_b, _ = sweeps
    newest, previous = _steps(out_b)[-1], _steps(out_b)[-2]
    for root, _, files in os.walk(os.path.join(out_b, "checkpoints", str(newest), "arrays")):
        for f in files:
            path = os.path.join(root, f)
            if os.sep + "d" + os.sep in path and os.path.getsize(path) > 0:
                with open(path, "r+b") as fh:
                    fh.truncate(os.path.getsize(path) // 2)
    capsys.readouterr()
    assert sweep.main(["--resume", out_b, "--no-figures"]) == 0
    err = capsys.readouterr().err
    warnings = [line for line in err.splitlines() if "unusable" in line]
    assert len(warnings) == 1 and f"checkpoint {newest}" in warnings[0] and "truncated" in warnings[0]
    assert "Traceback" not in err and "ERROR:absl" not in err and "Event loop is closed" not in err   # one line
    with open(os.path.join(out_b, "summary.json")) as f:
        assert json.load(f)["timing"]["resumed_from"] == previous
    _assert_identical(_load(out_a), _load(out_b))


def test_hand_error_in_summary_and_runs(sweeps):
    out_a, _, _ = sweeps
    summary, arrays = _load(out_a)
    for name in ("lppa", "random", "variance"):
        he = summary["strategies"][name]["hand_error"]
        assert he["t"] == [120, 160, 200]
        for key in ("grasp", "push"):
            assert len(he[key]) == 3 and all(v is not None and np.isfinite(v) and v > 0 for v in he[key])
            assert np.shape(he[f"per_seed_{key}"]) == (2, 3)
    assert arrays["hand_error"].shape == (6, 3, 2) and np.all(np.isfinite(arrays["hand_error"]))
    assert arrays["hand_t"].tolist() == [120, 160, 200] and str(arrays["hand_models"]) == "family"


def test_resume_flags_must_agree(sweeps, capsys):
    _, out_b, _ = sweeps
    assert sweep.main(["--resume", out_b, "--seeds", "3"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error: --seeds 3 disagrees") and len(err.splitlines()) == 1


def test_resume_refuses_checkpoints_of_another_configuration(sweeps, tmp_path, capsys):
    """A sweep directory whose config.json was edited after its checkpoints were written: one line, before
    anything runs (the full table of rejected inputs: tests/test_bad_inputs.py)."""
    _, out_b, _ = sweeps
    edited = tmp_path / "edited"
    shutil.copytree(out_b, edited)
    config = json.loads((edited / "config.json").read_text())
    config["args"]["seed"] = 7
    (edited / "config.json").write_text(json.dumps(config))
    before = {p: p.stat().st_mtime_ns for p in edited.rglob("*")}
    capsys.readouterr()
    assert sweep.main(["--resume", str(edited)]) == 2
    err = capsys.readouterr().err.strip()
    assert len(err.splitlines()) == 1 and "written by another configuration" in err, err
    assert {p: p.stat().st_mtime_ns for p in edited.rglob("*")} == before   # nothing ran, nothing written


def test_config_file_values_and_flag_precedence(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"seeds": 3, "strategies": ["lppa", "variance"], "hand-models": "leaf", "chunk": 50}))
    args, resume = options.resolve_args(["--config", str(path), "--seeds", "2"])
    assert resume is None and args.seeds == 2 and args.strategies == "lppa,variance"
    assert args.hand_models == "leaf" and args.chunk == 50 and args.interactions == 3000


def test_no_figures_is_this_invocations_choice_and_never_blocks_a_resume(sweeps, tmp_path):
    """--no-figures is not stored in config.json; a resume may give it or not; a config.json that holds it
    (written before 2026-12-17, when such a sweep could not be resumed at all) still resumes."""
    _, out_b, _ = sweeps
    config = json.loads(open(os.path.join(out_b, "config.json")).read())
    assert "no_figures" not in config["args"]
    args, resume = options.resolve_args(["--resume", out_b, "--no-figures"])
    assert resume == out_b and args.no_figures is True
    args, _ = options.resolve_args(["--resume", out_b])
    assert args.no_figures is False
    old = tmp_path / "old"
    old.mkdir()
    config["args"]["no_figures"] = True          # as format 1 wrote it (lppa_jax/formats.py)
    del config["format"]
    (old / "config.json").write_text(json.dumps(config))
    args, _ = options.resolve_args(["--resume", str(old)])
    assert args.no_figures is False and args.seeds == config["args"]["seeds"]
    fresh, _ = options.resolve_args(["--world", "toy", "--no-figures"])
    assert fresh.no_figures is True


def test_help_names_every_option_with_default():
    text = options.build_parser().format_help()
    for name, (default, _, _) in options.OPTIONS.items():
        assert options.flag(name) in text
    assert "§" in text and "(default: 250)" in text


def test_grid_is_the_cartesian_product_of_the_listed_values():
    grid = options.parse_grid("epsilon=0.05,0.2 tau=5,10,20")
    assert len(grid) == 6 and grid[0] == (("epsilon", 0.05), ("tau", 5)) and grid[-1] == (("epsilon", 0.2), ("tau", 20))
    assert all(isinstance(dict(p)["tau"], int) for p in grid)
    assert options.parse_grid(None) == () and options.parse_grid("") == ()
    args, _ = options.resolve_args(["--world", "toy", "--seeds", "3", "--grid", "split_threshold=200,280"])
    cfg = build.experiment_config(args, ["lppa", "random"])
    assert cfg.n_runs == 3 * 2 * 2 and len(cfg.points) == 2


def test_config_json_records_every_engine_choice_and_a_resume_keeps_them(sweeps):
    """The world's engine choices live in config.json ("engine", beside "device" and "world_config"): for a robot world under ``auto``, the
    batch width from which MJX runs (None: never, as on this CPU) and where the IK plans are computed; a
    resumed sweep runs what its record says, not what the machine would choose now."""
    _, out_b, _ = sweeps
    config = json.loads(open(os.path.join(out_b, "config.json")).read())
    assert config["engine"] == {"backend": "toy (pure JAX)", "engine": "jax", "plans_on": None}
    assert config["device"] == "cpu:cpu"                       # and the device, and every world parameter
    assert config["host_cpu"] == host.machine_cpu() and config["format"] == 2   # the CPU kind decides last bits
    from lppa_jax.worlds.toy import TOY_DEFAULT
    assert config["world_config"]["grasp_threshold"] == TOY_DEFAULT.grasp_threshold
    assert config["world_config"]["world"]["interaction_end"] == TOY_DEFAULT.world.interaction_end
    args, _ = options.resolve_args(["--world", "robot", "--seeds", "1"])
    assert build.world_config(args)["interaction_end"] == "fixed"
    _, _, engine = build.world(args)
    assert engine == {"backend": "auto", "engine": {"mjx_from_width": None, "below": "mujoco", "mjx": "jax"},
                      "plans_on": "cpu"}
    _, _, kept = build.world(args, None, {"backend": "auto", "engine": {"mjx_from_width": 64, "below": "mujoco",
                                                                        "mjx": "jax"}, "plans_on": "gpu"})
    assert kept["engine"]["mjx_from_width"] == 64
    # Warp's physics is not the JAX backend's: a sweep whose MJX ran on Warp does not continue on JAX
    with pytest.raises(RuntimeError, match="ran MJX's warp backend and this machine has jax"):
        build.world(args, None, {"backend": "auto", "engine": {"mjx_from_width": 64, "below": "mujoco", "mjx": "warp"},
                                 "plans_on": "gpu"})
    build.world(args, None, {"backend": "auto", "engine": {"mjx_from_width": None, "below": "mujoco", "mjx": "warp"},
                             "plans_on": "gpu"})            # MJX never ran there: nothing changes
    mjx, _ = options.resolve_args(["--world", "robot", "--seeds", "1", "--backend", "mjx"])
    assert build.world(mjx)[2]["engine"] == "mjx (jax)"
    with pytest.raises(RuntimeError, match="ran MJX's warp backend"):
        build.world(mjx, None, {"backend": "mjx", "engine": "mjx (warp)", "plans_on": "gpu"})
    args, _ = options.resolve_args(["--world", "robot", "--seeds", "1", "--backend", "mujoco"])
    assert build.world(args)[2] == {"backend": "mujoco", "engine": "mujoco", "plans_on": "cpu"}


def test_hand_budget_replays_the_sweeps_hand_models_bit_for_bit_and_applies_the_rule(sweeps, tmp_path, monkeypatch):
    """experiments.hand_budget rebuilds every retraining point from the final checkpoint (rows ≥ t masked, the
    leaves of t), checks the replay against the sweep's own hand error to the bit, then judges warm budgets by
    the rule of docs/design/hand_model.md; a replay that is not the sweep is refused."""
    import json

    import jax

    from experiments import hand_budget
    from lppa_jax.driver import worlds

    out = str(tmp_path / "budget.json")
    assert hand_budget.main([sweeps[0], "--budgets", "2,5", "--verify", "all", "--json", out]) == 0
    r = json.load(open(out))
    assert r["verified_points"] == [120, 160, 200]
    assert set(r["budgets"]) == {"2", "5"}
    assert r["budgets"]["5"]["final_within_cold_std_of_largest"]          # the largest budget is within itself
    passing = [int(b) for b, v in r["budgets"].items()
               if v["accepted_everywhere"] and v["final_within_cold_std_of_largest"]]
    assert r["chosen"] == (min(passing) if passing else None)
    warm = np.asarray(r["warm_hand_error_m"]["5"])
    assert warm.shape == (6, 3, 2) and np.isfinite(warm).any()
    key = worlds.hand_key
    monkeypatch.setattr(worlds, "hand_key", lambda cfg: jax.random.fold_in(key(cfg), 1))
    with pytest.raises(SystemExit, match="the replay is not the sweep"):
        hand_budget.main([sweeps[0], "--budgets", "2"])


def test_console_table_quotes_cm_on_a_robot_world_only():
    """The hand error in cm on a robot world; on an analytic one, which has no cm, in the world's own units."""
    strategy = {"test_error": {"mean": [1.2, 1.0], "std": [0.1, 0.1]}, "counts": {"leaves": [3, 5]},
                "hand_error": {"t": [120, 200], "grasp": [0.05, 0.031], "push": [0.06, 0.042]},
                "family_share": {"grasp": [0.5, 0.4], "grasp_std": [0.1, 0.1]}}
    summary = {"strategies": {"lppa": strategy}, "bootstrap": {"grasp_fraction": 0.3, "push_fraction": 0.6,
                                                               "miss_fraction": 0.05, "invalid_fraction": 0.05}}
    robot, toy = sweep.headline_table(summary, "robot"), sweep.headline_table(summary, "toy")
    assert "hand err grasp/push (cm)" in robot and "3.10 / 4.20" in robot and "object radius" in robot
    assert "cm" not in toy and "(world units)" in toy and "0.0310 / 0.0420" in toy and "no physical units" in toy
