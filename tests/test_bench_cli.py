"""experiments.bench: the dispatcher, one-line errors, and the T1–T4 table on a CPU-only machine (where T1
and T3 are reported as skipped rather than measured).  No timing is asserted."""
import json

from cli import as_typed, assert_one_line_refusal, in_process
from experiments import bench, bench_sweep


def test_bench_sweep_on_a_cpu_reports_gpu_targets_as_skipped(tmp_path, capsys):
    out = tmp_path / "t.json"
    assert bench.main(["sweep", "--targets", "T1,T3", "--json", str(out)]) == 0
    rows = json.loads(out.read_text())["rows"]
    assert [r["target"] for r in rows] == ["T1", "T3"]
    assert all("skipped" in r and "value" not in r for r in rows)
    text = capsys.readouterr().out
    assert "| T1 | ≤ 300 s | — | — | skipped: needs a GPU machine |" in text
    assert "| T3 | ≥ 10 × | — | — | skipped: needs a GPU |" in text


def test_bench_table_formats_a_measured_row():
    row = {"target": "T4", "goal": 1800.0, "value": 2000.0, "unit": "s", "met": False, "runs": 30,
           "loop_interactions_per_s": 40.0, "devices": 1, "hand_models": True}
    assert bench_sweep.table([row]).splitlines()[-1] == (
        "| T4 | ≤ 1800 s | 2000 s | no | 30 runs, 40 loop interactions/s, 1 device(s), hand models on |")
    assert bench_sweep.table([dict(row, batch=10)]).splitlines()[-1].endswith(
        "hand models on, 10 interactions per run per step |")


def test_bench_errors_are_one_line(capsys):
    assert_one_line_refusal(as_typed("experiments.bench", ["nope"]), "nope")
    for args in (["sweep", "--targets", "T9"], ["sweep", "--scale", "2"], ["sweep", "--json", "/no/dir/x.json"],
                 ["sweep", "--batch", "0"], ["world", "--sizes", "0"]):
        assert_one_line_refusal(in_process(bench.main, args, capsys), args)


def test_a_stopped_bench_sweep_still_reports_its_phases(capsys):
    """`timeout` (SIGTERM) mid-sweep: the handler prints the per-phase table measured so far and exits 124."""
    import pytest

    from lppa_jax.timing import Phases, phase, recording

    with recording(Phases()):                 # a run in progress, as run_experiment records it
        with phase("setup/test set"):
            pass
        with pytest.raises(SystemExit) as stop:
            bench_sweep.stop_handler(0.0)(15, None)
    assert stop.value.code == 124
    text = capsys.readouterr().out
    assert "stopped by signal 15" in text and "| setup/test set | 0.0 | 1 |" in text


def test_bench_world_times_plans_and_the_c_engine_on_a_cpu(tmp_path):
    from experiments import bench_world

    out = tmp_path / "w.json"
    assert bench.main(["world", "--sizes", "none", "--c-sizes", "2", "--c-lanes", "1,2", "--plan-sizes", "16",
                       "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert [(r["width"], r["device"]) for r in result["plans"]] == [(16, "default (cpu)")]   # no second device here
    assert result["plans"][0]["median_ms"] > 0 and result["plans"][0]["device"] == "default (cpu)"
    assert [r["engine"].split(", ")[-1] for r in result["rows"]] == ["1 lane)", "2 lanes)"]
    for row in result["rows"]:
        assert row["batch"] == 2 and abs(sum(row["fractions"].values()) - 1.0) < 1e-9
    assert bench_world.time_plans([16], repeats=2)[0]["width"] == 16


def test_bench_hand_reports_training_beside_its_products(tmp_path, capsys):
    out = tmp_path / "h.json"
    assert bench.main(["hand", "--models", "2", "--steps", "2", "--rows", "8", "--json", str(out)]) == 0
    result = json.loads(out.read_text())
    assert (result["models"], result["batch"], result["hidden"]) == (2, 32, 64)
    for key in ("step_ms", "train_gflops", "batched_gflops", "matmul_gflops"):
        assert result[key] > 0
    assert "of the batched product" in capsys.readouterr().out
    assert bench.main(["hand", "--models", "0"]) == 2


def test_world_refuses_an_output_it_cannot_write_before_simulating(tmp_path):
    from experiments import world
    from experiments.cli import unwritable

    for path in ("/proc/x.json", str(tmp_path)):
        assert unwritable(world.Path(path)) is not None
    assert unwritable(tmp_path / "ok.json") is None and not list(tmp_path.iterdir())   # the probe is gone
    assert_one_line_refusal(as_typed("experiments.world", ["--n", "200", "--json", "/proc/x.json"]), "/proc")


def test_bench_lists_every_benchmark_and_bench_peers_names_its_command(capsys):
    import pathlib

    import pytest

    assert bench.main(["--help"]) == 0
    text = capsys.readouterr().out
    here = pathlib.Path(bench.__file__).parent
    for module in sorted(here.glob("bench_*.py")):
        assert f"  {module.stem[len('bench_'):]} " in text, module.stem
    from experiments import bench_peers

    with pytest.raises(SystemExit):
        bench_peers.main(["--help"])
    assert capsys.readouterr().out.startswith("usage: python -m experiments.bench_peers")
