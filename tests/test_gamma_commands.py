"""The γ-estimator record's commands: the noise model (experiments.lp_noise), the switch time of the
multiverse table, the readings figure and the learning-curve command, on known answers, the suite's tiny toy
sweep (tests/conftest.py) and bad input; one test checks the committed record (its noise-model.json)."""
import json
import shutil

import numpy as np
import pytest

from experiments import curves, lp_noise, multiverse, readings_plot

RECORD = "docs/results/gamma-estimator"


def test_switch_time_is_the_first_window_after_which_push_stays_above_half():
    t = 500 + np.arange(1000)
    push = np.zeros((2, 1000), bool)
    assert multiverse.switch_time(push, t) is None
    push[:, 300:] = True
    assert multiverse.switch_time(push, t) == 800
    push[0, 600:700] = False           # a seed-mean share of 0.5 in one window is not above 0.5
    assert multiverse.switch_time(push, t) == 1200
    push[:, :] = True
    assert multiverse.switch_time(push, t) == 500


def test_the_noise_model_on_known_leaves():
    base = {"epsilon": 0.1, "tau": 5, "omega": 25, "loop_steps": 600}
    # one leaf always right, one never: LP is 0 for both (constant histories), so the argmax is a coin flip
    flat = lp_noise.simulate({**base, "leaves_per_run": [[[0, 1.0], [1, 0.0]]]}, replicas=200)
    assert flat["chosen_lp_zero"] == pytest.approx(1.0, abs=1e-9)
    assert flat["late_push_share"] == pytest.approx(0.5, abs=0.05)
    # a noisy push leaf beside a saturated grasp leaf: frozen negative LPs keep the argmax on grasp more often
    noisy = lp_noise.simulate({**base, "leaves_per_run": [[[0, 1.0], [1, 0.5]]]}, replicas=200)
    assert noisy["late_push_share"] < 0.5
    lo, hi = noisy["late_push_share_10_run_range"]
    assert lo <= noisy["late_push_share"] <= hi


def test_the_noise_model_reads_the_committed_inputs_and_remakes_its_prediction(tmp_path):
    """Reads the committed record docs/results/gamma-estimator: its random-curves evidence gives the
    control-curves entry of its noise-model.json exactly."""
    out = tmp_path / "nm"
    assert lp_noise.main([f"control-curves={RECORD}/random-curves", "--out", str(out)]) == 0
    got = json.loads((tmp_path / "nm.json").read_text())["control-curves"]
    want = json.loads(open(f"{RECORD}/noise-model.json").read())["control-curves"]
    assert got == want


def test_bad_inputs_are_one_line(tmp_path, capsys, sweeps):
    sweep = sweeps[0]
    assert lp_noise.main([f"x={tmp_path}/nowhere"]) == 2
    assert lp_noise.main([f"x={sweep}", "--replicas", "3"]) == 2
    assert readings_plot.main([str(tmp_path), "--out", str(tmp_path / "f.png")]) == 2
    assert readings_plot.main([sweep, "--out", str(tmp_path / "f.txt")]) == 2
    assert readings_plot.main([sweep, "--out", str(tmp_path / "f.png"), "--reading", "nothing=1"]) == 2
    assert curves.main(["--out", str(tmp_path / "c"), "--repeats", "0"]) == 2
    err = [line for line in capsys.readouterr().err.strip().splitlines()]
    assert len(err) == 6 and all(line.startswith("error: ") for line in err)


def test_the_readings_figure_from_evidence_alone(tmp_path, sweeps):
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    for f in ("config.json", "summary.json", "evidence.npz"):        # as a record is committed: no runs.npz
        shutil.copy(f"{sweeps[0]}/{f}", sweep)
    out = tmp_path / "timelines.png"
    assert readings_plot.main([str(sweep), "--out", str(out), "--reading", "default",
                               "--reading", "gamma_estimator=2"]) == 0
    assert out.stat().st_size > 5_000
    (label, t, lppa, rand, lp), = [p for p in readings_plot.panels(str(sweep)) if p[0] == "default"]
    assert lppa.shape == rand.shape == t.shape and lp.shape == t.shape + (2,)
    assert np.all((lppa >= 0) & (lppa <= 1))
