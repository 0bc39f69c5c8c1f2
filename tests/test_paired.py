"""python -m experiments.paired: strategy − reference, paired by seed, from summary.json alone."""
import json

import numpy as np

from experiments import paired


def _summary(per_seed: dict) -> dict:
    return {"format": 2, "strategies": {name: {"test_error": {"per_seed": rows}} for name, rows in per_seed.items()}}


SUMMARY = _summary({"lppa": [[7.0, 6.0], [7.0, 6.2], [7.0, 6.4], [7.0, 9.0]],
                    "random": [[7.0, 6.5], [7.0, 6.5], [7.0, 6.9], [7.0, 5.0]]})


def test_the_table_pairs_by_seed_and_can_keep_the_first_seeds():
    from lppa_jax.results.verdicts.stats import t_interval

    rows = {line.split(" | ")[0].strip("| "): line for line in paired.table(SUMMARY).splitlines() if line.startswith("| ")}
    m, ci, _ = t_interval(np.asarray([0.5, 0.3, 0.5, -4.0]))
    assert f"{m:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]".replace("-", "−") in rows["random"]   # one minus sign, U+2212
    assert "1 / 4" in rows["random"]                         # random lower on seed 3 only (final error)
    first = paired.table(SUMMARY, seeds=3)
    assert "Paired by seed (3 seeds)" in first
    m, ci, _ = t_interval(np.asarray([0.5, 0.3, 0.5]))
    assert f"{m:.3f} [{ci[0]:.3f}, {ci[1]:.3f}]" in first and "0 / 3" in first


def test_the_command_reads_a_sweep_directory_and_refuses_in_one_line(tmp_path, capsys):
    (tmp_path / "summary.json").write_text(json.dumps(SUMMARY))
    assert paired.main([str(tmp_path), "--first-seeds", "2", "--out", str(tmp_path / "p.md")]) == 0
    assert "Paired by seed (2 seeds)" in (tmp_path / "p.md").read_text()
    for args, words in (([str(tmp_path), "--against", "variance"], "--against variance"),
                        ([str(tmp_path), "--first-seeds", "1"], "--first-seeds 1"),
                        ([str(tmp_path), "--first-seeds", "50"], "this sweep has 4 seeds"),
                        ([str(tmp_path / "nowhere")], "no such file")):
        capsys.readouterr()
        assert paired.main(args) == 2
        err = capsys.readouterr().err.strip()
        assert len(err.splitlines()) == 1 and words in err
    bare = tmp_path / "bare"
    bare.mkdir()
    (bare / "summary.json").write_text(json.dumps({"format": 2, "bootstrap": {}}))
    capsys.readouterr()
    assert paired.main([str(bare)]) == 2
    assert "has no 'strategies'" in capsys.readouterr().err
