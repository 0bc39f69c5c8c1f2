"""experiments.sweep: SIGKILL + --resume gives the uninterrupted result; damaged checkpoint fallback; hand error
in the summary; every invalid input is a one-line error before anything compiles."""
import json
import os
import shutil
import signal
import subprocess
import sys
import threading
import time

import numpy as np
import pytest

from conftest import SMALL, steps as _steps
from experiments import sweep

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
    assert sweep.main(["--resume", out_b]) == 0
    err = capsys.readouterr().err
    warnings = [line for line in err.splitlines() if "unusable" in line]
    assert len(warnings) == 1 and f"checkpoint {newest}" in warnings[0]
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


def _bad_inputs(tmp):
    def write(name, text):
        path = os.path.join(tmp, name)
        with open(path, "w") as f:
            f.write(text)
        return path

    empty = os.path.join(tmp, "empty")
    os.makedirs(empty, exist_ok=True)
    no_ckpt = os.path.join(tmp, "no_ckpt")
    os.makedirs(no_ckpt, exist_ok=True)
    with open(os.path.join(no_ckpt, "config.json"), "w") as f:
        json.dump({"args": {"world": "toy", "seeds": 1}}, f)
    return [
        ["--seeds", "0"], ["--seeds", "x"], ["--strategies", "lppa,nope"], ["--strategies", "lppa,lppa"],
        ["--interactions", "100", "--bootstrap", "500"], ["--bootstrap", "5"], ["--test", "0"], ["--chunk", "0"],
        ["--seed", "-1"], ["--world", "mars"], ["--backend", "mjx"], ["--hand-models", "tree"],
        ["--hand-interval", "-1"], ["--hand-steps", "0"], ["--checkpoint-every", "-5"], ["--split-threshold", "1"],
        ["--split-threshold", "100000"], ["--no-such-flag"], ["--grid", "epsilon"], ["--grid", "gamma=1,2"],
        ["--grid", "tau=2.5"], ["--grid", "epsilon=0.1 epsilon=0.2"], ["--grid", "epsilon=1.5"],
        ["--batch", "0"], ["--batch", "7"],   # 7 divides neither the chunk (100) nor the hand interval (250)
        ["--config", os.path.join(tmp, "missing.json")],
        ["--config", write("bad.json", "{not json")],
        ["--config", write("list.json", "[1, 2]")],
        ["--config", write("unknown.json", '{"seeds": 2, "colour": "red"}')],
        ["--config", write("type.json", '{"seeds": "3"}')],
        ["--config", write("bool.json", '{"seeds": true}')],
        ["--config", write("range.json", '{"interactions": 50}')],
        ["--config", write("choice.json", '{"hand_models": "tree"}')],
        ["--resume", os.path.join(tmp, "nowhere")], ["--resume", empty], ["--resume", no_ckpt],
        ["--resume", no_ckpt, "--config", write("ok.json", "{}")],
    ]


def test_invalid_inputs_are_one_line_errors(tmp_path, capsys):
    for args in _bad_inputs(str(tmp_path)):
        argv = ["--world", "toy", *args] if "--resume" not in args else args
        try:
            code = sweep.main(argv)
        except SystemExit as stop:   # argparse's own errors (type, choice, unknown flag)
            code = stop.code
        cap = capsys.readouterr()
        lines = cap.err.strip().splitlines()
        assert code == 2, (args, cap.err)
        assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in cap.err, (args, cap.err)


def test_invalid_input_subprocess_no_traceback(tmp_path):
    for args in (["--seeds", "0"], ["--config", str(tmp_path / "missing.json")], ["--resume", str(tmp_path)]):
        p = subprocess.run([sys.executable, "-m", "experiments.sweep", "--world", "toy", *args],
                           capture_output=True, text=True, timeout=120)
        assert p.returncode == 2 and p.stderr.startswith("error:") and "Traceback" not in p.stderr, p.stderr
        assert len(p.stderr.strip().splitlines()) == 1


def test_config_file_values_and_flag_precedence(tmp_path):
    path = tmp_path / "c.json"
    path.write_text(json.dumps({"seeds": 3, "strategies": ["lppa", "variance"], "hand-models": "leaf", "chunk": 50}))
    args, resume = sweep.resolve_args(["--config", str(path), "--seeds", "2"])
    assert resume is None and args.seeds == 2 and args.strategies == "lppa,variance"
    assert args.hand_models == "leaf" and args.chunk == 50 and args.interactions == 3000


def test_help_names_every_option_with_default():
    text = sweep.build_parser().format_help()
    for name, (default, _, _) in sweep.OPTIONS.items():
        assert sweep._flag(name) in text
    assert "§" in text and "(default: 250)" in text
    from lppa_jax.strategies import STRATEGY_NAMES
    assert tuple(STRATEGY_NAMES) == sweep.STRATEGY_NAMES


def test_grid_is_the_cartesian_product_of_the_listed_values():
    grid = sweep.parse_grid("epsilon=0.05,0.2 tau=5,10,20")
    assert len(grid) == 6 and grid[0] == (("epsilon", 0.05), ("tau", 5)) and grid[-1] == (("epsilon", 0.2), ("tau", 20))
    assert all(isinstance(dict(p)["tau"], int) for p in grid)
    assert sweep.parse_grid(None) == () and sweep.parse_grid("") == ()
    args, _ = sweep.resolve_args(["--world", "toy", "--seeds", "3", "--grid", "split_threshold=200,280"])
    cfg = sweep.make_config(args, ["lppa", "random"])
    assert cfg.n_runs == 3 * 2 * 2 and len(cfg.points) == 2
