"""experiments.calibrate: its command line and its choice rules on hand-made candidates."""
import dataclasses
import subprocess
import sys

import pytest

from cli import as_typed, assert_one_line_refusal, in_process
from experiments import calibrate as cal
from lppa_jax.worlds.robot import DATASHEET


def _stats(share, se=0.01, invalid=0.0, miss=0.0, lift=0.13, grasps=10, back=0.2, nan=False):
    return {"grasp_share_of_contacts": share, "share_se": se, "invalid_fraction": invalid, "miss_fraction": miss,
            "grasp_lift_m_median": lift, "grasps": grasps, "nan_in_valid": nan, "back_push_fraction": back}


def test_help_and_one_line_errors(capsys):
    r = subprocess.run([sys.executable, "-m", "experiments.calibrate", "--help"], capture_output=True, text=True)
    assert r.returncode == 0 and "RULE_PHYSICS" in r.stdout and "--verify-n" in r.stdout
    assert_one_line_refusal(as_typed("experiments.calibrate", ["--n", "5"]), "--n 5")
    for args in (["--verify-n", "50"], ["--seed", "-1"], ["--seed", "3", "--verify-seed", "3"],
                 ["--out", "/proc/no/such"]):
        assert_one_line_refusal(in_process(cal.main, args, capsys), args)


def test_constraints_and_band_distance():
    assert cal.meets_constraints(_stats(0.3))
    assert not cal.meets_constraints(_stats(0.3, invalid=0.03))
    assert not cal.meets_constraints(_stats(0.3, miss=0.2))
    assert not cal.meets_constraints(_stats(0.3, lift=0.05))          # grasps that do not hold through the lift
    assert not cal.meets_constraints(_stats(0.3, nan=True))
    assert cal.band_distance(0.33) == 0.0
    assert cal.band_distance(0.18) == pytest.approx(0.10) and cal.band_distance(0.5) == pytest.approx(0.10)


def test_physics_rule_prefers_the_nearest_share_then_the_fewest_changes():
    one = dataclasses.replace(DATASHEET, object_mass=0.5)
    two = dataclasses.replace(DATASHEET, object_mass=0.5, object_friction=0.5)
    rows = [(DATASHEET, _stats(0.02)), (one, _stats(0.100, se=0.02)), (two, _stats(0.110)),
            (dataclasses.replace(DATASHEET, table_friction=0.3), _stats(0.2, invalid=0.5))]   # best share, infeasible
    # 0.100 lies within one standard error of 0.110, and changes one parameter instead of two.
    assert cal.choose_physics(rows, DATASHEET) == 1
    rows[1] = (one, _stats(0.05, se=0.01))
    assert cal.choose_physics(rows, DATASHEET) == 2
    assert cal.choose_physics([(DATASHEET, _stats(0.3, invalid=1.0))], DATASHEET) is None


def test_candidate_labels_name_only_what_changed():
    assert cal.label_of(DATASHEET, DATASHEET) == "datasheet"
    assert cal.label_of(dataclasses.replace(DATASHEET, reflex_trigger="inner"), DATASHEET) == "reflex_trigger=inner"
    assert cal.relative_change(dataclasses.replace(DATASHEET, object_mass=0.6), DATASHEET) == pytest.approx(1.0)


def test_candidates_evaluated_together_give_what_each_gives_alone():
    """``evaluate`` runs a stage's candidates in one engine call; each candidate's statistics are the ones
    it gets evaluated on its own (worlds of different lengths, physics and θ sampling mixed)."""
    import numpy as np

    worlds = [DATASHEET, dataclasses.replace(DATASHEET, reflex_pause_periods=0, object_friction=0.5),
              dataclasses.replace(DATASHEET, theta_concentration=0.8, reflex_trigger="inner")]
    together = cal.evaluate(worlds, 8, 3)
    assert len(together) == 3 and together[0] != together[2]
    for config, stats in zip(worlds, together):
        np.testing.assert_equal(stats, cal.evaluate([config], 8, 3)[0])
