"""lppa_jax.results.between and python -m experiments.between: two sweeps of the same seeds, paired run by run."""
import json

import numpy as np

from lppa_jax.results import between
from lppa_jax.names import STRATEGY_IDS


def _sweep(n_seeds=3, shift=0.0, strategies=("lppa", "variance", "random")):
    """A runs.npz-like dict: b = 100, L = 100, evaluations every 20; variance's error is lppa's + 0.1·(seed+1)."""
    runs = [(s, name) for s in range(n_seeds) for name in strategies]
    eval_t = np.arange(100, 201, 20)
    err = np.zeros((len(runs), eval_t.size))
    for r, (s, name) in enumerate(runs):
        base = 5.0 + s + (0.1 * (s + 1) if name == "variance" else 0.0) + (0.2 if name == "random" else 0.0)
        err[r] = base + (shift if name == "variance" else 0.0)
    return {"strategy_names": np.asarray(strategies), "run_seed": np.asarray([s for s, _ in runs]),
            "run_strategy": np.asarray([STRATEGY_IDS[n] for _, n in runs]), "run_point": np.zeros(len(runs), int),
            "eval_t": eval_t, "step_t": np.arange(100, 200), "test_error": err,
            "step_region": np.tile(np.arange(100), (len(runs), 1)).astype(np.int32)}


def test_same_runs_finds_the_first_difference_and_nans_compare_equal():
    a, b = _sweep(), _sweep()
    a["test_error"][0, 0] = b["test_error"][0, 0] = np.nan
    same = between.same_runs(a, b)
    assert same["_runs"] == 9 and same["test_error"]["equal"] and same["step_region"]["equal"]
    b["step_region"][4, 37] = -1                         # seed 1, variance (row 4), step 37
    same = between.same_runs(a, b)
    assert not same["step_region"]["equal"] and same["step_region"]["first"] == (1, "variance", (37,))
    # only the runs both hold are compared: a 2-seed sweep against a 3-seed one
    assert between.same_runs(_sweep(2), a)["_runs"] == 6


def test_the_contrast_is_the_8_8_statistic_and_the_batch_effect_is_paired():
    a, b = _sweep(), _sweep(shift=0.05)
    seeds, diff = between.contrast(a, "variance", "lppa")
    assert seeds.tolist() == [0, 1, 2] and np.allclose(diff, [0.1, 0.2, 0.3])
    table = between.paired_table(a, b)
    row = table["variance − lppa"]
    assert np.isclose(row["a"]["mean"], 0.2) and np.isclose(row["b"]["mean"], 0.25)
    assert np.isclose(row["b_minus_a"]["mean"], 0.05) and row["b_minus_a"]["seeds"] == 3
    assert np.allclose(row["b_minus_a"]["ci"], [0.05, 0.05])         # the same shift on every seed
    assert np.isclose(table["random − lppa"]["b_minus_a"]["mean"], 0.0)
    # the window: evaluations at t ≥ b + 0.4 L = 140 only
    a["test_error"][:, :2] = 99.0
    assert np.allclose(between.late_error(a, "lppa")[1], [5.0, 6.0, 7.0])


def test_the_command_writes_both_tables(tmp_path, capsys):
    from experiments import between as cmd

    for name, arrays in (("a", _sweep()), ("b", _sweep(shift=0.05))):
        (tmp_path / name).mkdir()
        np.savez(tmp_path / name / "runs.npz", **arrays)
    stem = str(tmp_path / "out")
    assert cmd.main([str(tmp_path / "a"), str(tmp_path / "b"), "--out", stem]) == 0
    text = (tmp_path / "out.md").read_text()
    assert "| step_region | yes |" in text and "| test_error | no | (0, 'variance', (0,)) |" in text
    assert "| variance − lppa | +0.2000" in text
    assert json.loads((tmp_path / "out.json").read_text())["paired"]["variance − lppa"]["b_minus_a"]["seeds"] == 3
    assert cmd.main([str(tmp_path / "a"), str(tmp_path / "nowhere")]) == 2
    assert "no such file" in capsys.readouterr().err
