"""experiments.multiverse and experiments.separability on the suite's tiny toy sweep (plain files, no learner
run), and one consistency check of a committed record."""
import json

from experiments import multiverse, separability
from lppa_jax import formats
from lppa_jax.results import evidence
from lppa_jax.results import verdicts as V

COMMITTED = "docs/results/robot-seeds10"


def test_multiverse_of_a_sweep_without_grid_is_its_verdicts(tmp_path, sweeps):
    sweep = sweeps[0]
    out = tmp_path / "table"
    assert multiverse.main([sweep, "--out", str(out)]) == 0
    table = json.loads((tmp_path / "table.json").read_text())
    (point,) = table[0]["points"]
    assert point["reading"] == "default"
    summary, config = formats.read_summary(sweep), formats.read_config(sweep)
    want = {cid: v.verdict for cid, _, v in V.all_verdicts(summary, evidence.load(sweep), config.get("world"))}
    assert {cid: v["verdict"] for cid, v in point["verdicts"].items()} == want
    m = point["mechanism"]
    assert 0 <= m["grasp_region_share_early"] <= 1 and 0 <= m["physical_grasp_share_early"] <= 1
    assert "| default |" in (tmp_path / "table.md").read_text()


def test_the_committed_reference_sweep_draws_few_grasp_regions_but_lifts_often(tmp_path):
    """Reads the committed record docs/results/robot-seeds10 (its evidence.npz): the mechanism its README and
    the multiverse README quote, LPPA drawing ≈ 10 % of early steps from grasp regions but lifting ≈ 31 %."""
    (point,) = multiverse.judge_sweep(COMMITTED)["points"]
    m = point["mechanism"]
    assert m["grasp_region_share_early"] < 0.2 < m["physical_grasp_share_early"] < 0.4


def test_reading_label_names_the_departures_from_the_defaults():
    defaults = {"boot_weight": 1.0, "gamma_clock": 0, "epsilon": 0.1}
    assert multiverse.reading_label({"boot_weight": 1.0}, defaults) == "default"
    assert multiverse.reading_label({"boot_weight": 0.0, "gamma_clock": 1}, defaults) == "boot_weight=0, gamma_clock=1"


def test_separability_of_a_sweep(tmp_path, sweeps):
    sweep = sweeps[0]
    seeds = len(formats.read_summary(sweep)["bootstrap"]["cluster_sizes"]["grasp"])
    assert separability.main([f"toy={sweep}", "--out", str(tmp_path / "sep")]) == 0
    r = json.loads((tmp_path / "sep.json").read_text())["toy"]
    assert 0 <= r["seeds_with_both_families"] <= seeds
    w = {d: r["lda_weight"][d]["mean"] for d in separability.DIMS}
    assert abs(sum(w.values()) - 1) < 1e-6
    assert 0 <= r["purity_grasp_box"]["mean"] <= 1 and 0 <= r["box_overlap"]["mean"] <= 1


def test_bad_inputs_are_one_line(tmp_path, capsys, sweeps):
    assert multiverse.main([str(tmp_path), "--out", str(tmp_path / "t")]) == 2
    assert separability.main([f"x={tmp_path}", "--out", str(tmp_path / "s")]) == 2
    assert separability.main([f"toy={sweeps[0]}", "--out", "/nonexistent/dir/sep"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 3 and all(line.startswith("error:") for line in err)
