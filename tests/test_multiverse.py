"""experiments.multiverse and experiments.separability on a committed sweep (plain files, no learner run)."""
import json

import numpy as np

from experiments import multiverse, separability
from lppa_jax import evidence
from lppa_jax import verdicts as V

SWEEP = "docs/results/robot-seeds10"


def _load(path):
    with open(f"{path}/summary.json") as f:
        summary = json.load(f)
    return summary, evidence.load(path)


def test_multiverse_of_a_sweep_without_grid_is_its_verdicts(tmp_path, capsys):
    out = tmp_path / "table"
    assert multiverse.main([SWEEP, "--out", str(out)]) == 0
    table = json.loads((tmp_path / "table.json").read_text())
    (point,) = table[0]["points"]
    assert point["reading"] == "default"
    summary, arrays = _load(SWEEP)
    want = {cid: v.verdict for cid, _, v in V.all_verdicts(summary, arrays, "robot")}
    assert {cid: v["verdict"] for cid, v in point["verdicts"].items()} == want
    # the mechanism: the committed LPPA runs draw ≈ 10 % of early steps from grasp regions but lift ≈ 31 %
    m = point["mechanism"]
    assert m["grasp_region_share_early"] < 0.2 < m["physical_grasp_share_early"] < 0.4
    assert "| default |" in (tmp_path / "table.md").read_text()


def test_reading_label_names_the_departures_from_the_defaults():
    defaults = {"boot_weight": 1.0, "gamma_clock": 0, "epsilon": 0.1}
    assert multiverse.reading_label({"boot_weight": 1.0}, defaults) == "default"
    assert multiverse.reading_label({"boot_weight": 0.0, "gamma_clock": 1}, defaults) == "boot_weight=0, gamma_clock=1"


def test_separability_of_the_reference_world(tmp_path):
    assert separability.main([f"robot={SWEEP}", "--out", str(tmp_path / "sep")]) == 0
    r = json.loads((tmp_path / "sep.json").read_text())["robot"]
    assert r["seeds_with_both_families"] == 10
    w = {d: r["lda_weight"][d]["mean"] for d in separability.DIMS}
    assert abs(sum(w.values()) - 1) < 1e-6
    assert 0 <= r["purity_grasp_box"]["mean"] <= 1 and 0 <= r["box_overlap"]["mean"] <= 1


def test_bad_inputs_are_one_line(tmp_path, capsys):
    assert multiverse.main([str(tmp_path), "--out", str(tmp_path / "t")]) == 2
    assert separability.main([f"x={tmp_path}", "--out", str(tmp_path / "s")]) == 2
    assert separability.main([f"robot={SWEEP}", "--out", "/nonexistent/dir/sep"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("error:") for line in err)
