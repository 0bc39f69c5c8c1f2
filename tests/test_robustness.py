"""experiments.robustness: one table of verdicts over several sweeps (files only, no compute), on copies of the
suite's tiny toy sweep (tests/conftest.py) whose bootstrap grasp shares and Fig. 8.2 verdicts are set to known
values."""
import json
import shutil

import pytest

from experiments import robustness
from lppa_jax.results.read import load

SHARES = {"world-mid": 0.30, "world-low": 0.10, "world-high": 0.50}     # grasp fraction of the bootstrap
VERDICT_8_2 = {"world-mid": "not reproduced", "world-low": "not reproduced", "world-high": "reproduced"}


@pytest.fixture(scope="module")
def runs(sweeps, tmp_path_factory):
    root = tmp_path_factory.mktemp("robustness")
    out = []
    for name, grasp in SHARES.items():
        d = root / name
        d.mkdir()
        for f in ("config.json", "summary.json", "verdicts.json"):
            shutil.copy(f"{sweeps[0]}/{f}", d / f)
        summary = json.loads((d / "summary.json").read_text())
        summary["bootstrap"]["grasp_fraction"], summary["bootstrap"]["push_fraction"] = grasp, 0.5
        (d / "summary.json").write_text(json.dumps(summary))
        verdicts = json.loads((d / "verdicts.json").read_text())
        verdicts["8.2"]["verdict"] = VERDICT_8_2[name]
        (d / "verdicts.json").write_text(json.dumps(verdicts))
        out.append((name, load(str(d))))
    return out


def test_wilson_interval_contains_the_share_and_narrows_with_n():
    lo, hi = robustness.wilson(30, 100)
    assert lo < 0.3 < hi and (lo, hi) == pytest.approx((0.2189, 0.3958), abs=1e-3)
    lo2, hi2 = robustness.wilson(300, 1000)
    assert hi2 - lo2 < hi - lo


def test_table_orders_sweeps_by_grasp_share_and_shows_each_verdict(runs):
    text = robustness.table(runs)
    header = text.splitlines()[0]
    assert header.index("`world-low`") < header.index("`world-mid`") < header.index("`world-high`")
    for name, run in runs:
        share = robustness.describe(run, name)["share"]
        assert share == pytest.approx(SHARES[name] / (SHARES[name] + 0.5))
        assert f"{share:.3f}" in text
    row = next(line for line in text.splitlines() if line.startswith("| Fig. 8.2"))
    assert row.count("**") == 2 * len(runs)
    cells = [c.strip() for c in row.split("|")[2:-1]]          # the columns: low, mid, high
    for name, cell in zip(("world-low", "world-mid", "world-high"), cells):
        assert cell.startswith(f"**{robustness.SHORT[VERDICT_8_2[name]]}**")
    differ = next(line for line in text.splitlines() if line.startswith("claims whose verdict differs"))
    assert robustness.CLAIM_NAMES["8.2"] in differ


def test_missing_directory_is_one_line(capsys):
    assert robustness.main(["/nonexistent/sweep"]) == 2
    err = capsys.readouterr().err.strip()
    assert err.startswith("error:") and "\n" not in err
