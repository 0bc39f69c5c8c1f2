"""experiments.compare: two sweep directories' verdicts and headline numbers side by side (on the committed
10-seed robot results and an edited copy of them)."""
import json
import shutil
from pathlib import Path

from experiments import compare
from lppa_jax.results.read import load

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results" / "robot-seeds10"


def test_identical_directories_agree_and_a_changed_verdict_is_flagged(tmp_path, capsys):
    other = tmp_path / "k10"
    other.mkdir()
    for name in ("verdicts.json", "summary.json", "config.json"):
        shutil.copy(RESULTS / name, other / name)
    verdicts = json.loads((other / "verdicts.json").read_text())
    verdicts["9.4"]["verdict"] = "reproduced"
    (other / "verdicts.json").write_text(json.dumps(verdicts))
    config = json.loads((other / "config.json").read_text())
    config["args"]["batch"] = 10
    (other / "config.json").write_text(json.dumps(config))

    same, n_same = compare.compare(load(RESULTS), load(RESULTS), ("a", "a"))
    assert n_same == 0 and "options that differ: none" in same
    assert compare.main([str(RESULTS), str(other), "--out", str(tmp_path / "c.md")]) == 0
    text = capsys.readouterr().out
    assert "| 9.4 | not reproduced | reproduced | **no** |" in text
    assert "batch: 1 → 10" in text and f"verdicts that differ: 1 of {len(verdicts)}" in text
    final = json.loads((RESULTS / "summary.json").read_text())["strategies"]["lppa"]["test_error"]["mean"][-1]
    assert f"| lppa | {final:.3g} ± " in text
    assert (tmp_path / "c.md").read_text().strip() == text.strip()


def test_missing_inputs_are_one_line_errors(tmp_path, capsys):
    assert compare.main([str(RESULTS), str(tmp_path / "nowhere")]) == 2
    (tmp_path / "empty").mkdir()
    assert compare.main([str(RESULTS), str(tmp_path / "empty")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert err[0].startswith("error:") and "no such sweep directory" in err[0]
    assert err[1].startswith("error:") and "is not a sweep directory: it lacks config.json and summary.json" in err[1]
    assert "experiments.plot" not in err[1]      # plot could not draw it either


def test_bad_out_and_foreign_files_are_one_line_errors(tmp_path, capsys):
    """--out that cannot be written is refused before anything is read; files of another shape are one line."""
    out = tmp_path / "nowhere" / "c.md"
    assert compare.main([str(RESULTS), str(RESULTS), "--out", str(out)]) == 2
    assert compare.main([str(RESULTS), str(RESULTS), "--out", str(tmp_path)]) == 2
    foreign = tmp_path / "foreign"
    foreign.mkdir()
    (foreign / "verdicts.json").write_text("[1, 2]")
    for name in ("summary.json", "config.json"):
        shutil.copy(RESULTS / name, foreign / name)
    assert compare.main([str(RESULTS), str(foreign)]) == 2
    (foreign / "verdicts.json").write_text("{}")
    (foreign / "summary.json").write_text('{"strategies": {"lppa": {}}}')
    assert compare.main([str(RESULTS), str(foreign)]) == 2
    cap = capsys.readouterr()
    lines = cap.err.strip().splitlines()
    assert len(lines) == 4 and all(line.startswith("error:") for line in lines), cap.err
    assert "no such directory" in lines[0] and "is a directory" in lines[1] and "JSON object" in lines[2]
    assert "not as a sweep writes them" in lines[3] and cap.out == "" and not out.parent.exists()


def test_two_runs_of_one_configuration_are_judged_bit_identical_or_in_distribution(tmp_path):
    same, _ = compare.compare(load(RESULTS), load(RESULTS), ("a", "a"))
    assert "**bit-identical**" in same
    other = tmp_path / "rerun"
    other.mkdir()
    for name in ("verdicts.json", "config.json"):
        shutil.copy(RESULTS / name, other / name)
    summary = json.loads((RESULTS / "summary.json").read_text())
    for st in summary["strategies"].values():          # another machine: finals moved well within the spread
        st["test_error"]["per_seed"] = [seed[:-1] + [seed[-1] + 1e-4] for seed in st["test_error"]["per_seed"]]
    (other / "summary.json").write_text(json.dumps(summary))
    text, _ = compare.compare(load(RESULTS), load(other), ("a", "b"))
    assert "not bit-identical; the runs agree in distribution" in text
    for st in summary["strategies"].values():          # far outside the seed spread
        st["test_error"]["per_seed"] = [seed[:-1] + [seed[-1] + 5.0] for seed in st["test_error"]["per_seed"]]
    (other / "summary.json").write_text(json.dumps(summary))
    text, _ = compare.compare(load(RESULTS), load(other), ("a", "b"))
    assert "do **not** agree in distribution" in text


def test_hand_error_table_and_plot_against_the_seed_spread(tmp_path, capsys):
    """B's hand error is judged point by point against A's mean ± A's seed std; --hand-plot draws both."""
    other = tmp_path / "warm"
    other.mkdir()
    for name in ("verdicts.json", "config.json"):
        shutil.copy(RESULTS / name, other / name)
    summary = json.loads((RESULTS / "summary.json").read_text())
    hand = summary["strategies"]["lppa"]["hand_error"]
    moved = [v - 2 * s if i % 2 else v for i, (v, s) in enumerate(zip(hand["grasp"], hand["grasp_std"]))]
    summary["strategies"]["lppa"]["hand_error"] = {**hand, "grasp": moved}
    (other / "summary.json").write_text(json.dumps(summary))
    lines = compare.hand_errors(load(RESULTS)["summary"], summary)
    row = next(line for line in lines if line.startswith("| lppa | grasp |"))
    n = len(hand["t"])
    assert f"| {n - n // 2} / {n} |" in row                                 # every second point moved by 2 std
    assert next(line for line in lines if line.startswith("| lppa | push |")).count(f"| {n} / {n} |") == 1
    plot = tmp_path / "hand.png"
    assert compare.main([str(RESULTS), str(other), "--hand-plot", str(plot)]) == 0
    assert plot.stat().st_size > 10_000 and "held-out hand error (mm)" in capsys.readouterr().out
    assert compare.main([str(RESULTS), str(other), "--hand-plot", str(tmp_path / "no" / "h.png")]) == 2
    assert capsys.readouterr().err.startswith("error: --hand-plot ")
    assert compare.hand_errors({"strategies": {"lppa": {}}}, summary) == []   # hand models off: no table
    off = {"strategies": {"lppa": {"hand_error": {k: [] for k in hand}}}}     # as a --hand-interval 0 sweep writes it
    assert compare.hand_errors(off, off) == []


def test_hand_errors_are_in_mm_on_the_robot_and_in_world_units_on_an_analytic_world():
    from experiments.compare import hand_errors, hand_unit

    robot, toy = {"args": {"world": "robot"}}, {"args": {"world": "toy"}}
    assert hand_unit(robot, robot) == (1e3, "mm") and hand_unit(robot, toy) == (1.0, "world units")
    h = {"t": [600, 850], "grasp": [0.01, 0.02], "grasp_std": [0.005, 0.005], "push": [0.03, None],
         "push_std": [0.01, 0.01]}
    summary = {"strategies": {"lppa": {"hand_error": h}}}
    in_mm = "\n".join(hand_errors(summary, summary, hand_unit(robot, robot)))
    in_units = "\n".join(hand_errors(summary, summary, hand_unit(toy, toy)))
    assert "(mm)" in in_mm and "10.0/10.0±5.0" in in_mm
    assert "(world units)" in in_units and "mm" not in in_units and "0.0100/0.0100±0.0050" in in_units
