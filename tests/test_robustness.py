"""experiments.robustness: one table of verdicts over several committed sweeps (files only, no compute)."""
from pathlib import Path

import pytest

from experiments import robustness
from lppa_jax.results import load

RESULTS = Path(__file__).parents[1] / "docs/results"
WORLDS = ("robot-seeds10", "robot-literal-seeds10", "robot-datasheet-seeds10")


def test_wilson_interval_contains_the_share_and_narrows_with_n():
    lo, hi = robustness.wilson(30, 100)
    assert lo < 0.3 < hi and (lo, hi) == pytest.approx((0.2189, 0.3958), abs=1e-3)
    lo2, hi2 = robustness.wilson(300, 1000)
    assert hi2 - lo2 < hi - lo


def test_table_orders_sweeps_by_grasp_share_and_shows_each_verdict():
    runs = [(name, load(RESULTS / name)) for name in WORLDS]
    text = robustness.table(runs)
    header = text.splitlines()[0]
    assert header.index("robot-datasheet-seeds10") < header.index("robot-literal-seeds10") < header.index("`robot-seeds10`")
    for name, run in runs:
        share = robustness.describe(run, name)["share"]
        assert f"{share:.3f}" in text
    headline = runs[0][1]["verdicts"]
    row = next(line for line in text.splitlines() if line.startswith("| Fig. 8.2"))
    assert row.count("**") == 2 * len(runs)
    assert robustness.SHORT[headline["8.2"]["verdict"]] in row.split("|")[-2]
    assert "claims whose verdict differs" in text


def test_missing_directory_is_one_line(capsys):
    assert robustness.main(["/nonexistent/sweep"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err
