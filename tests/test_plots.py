"""Figures and report from the small --world toy sweep's directory: every figure file is produced
(8.6 skipped with its note), report.md gives every claim a
verdict, and the CLI fails in one line on a missing directory."""
import os
import subprocess
import sys
from pathlib import Path

import pytest

from lppa_jax.results import verdicts as V
from lppa_jax.results.plots import FIGURES

ROOT = Path(__file__).resolve().parents[1]
ENV = {**os.environ, "JAX_PLATFORMS": "cpu", "MPLBACKEND": "Agg"}


def _run(*args, timeout=120):
    return subprocess.run([sys.executable, *args], cwd=ROOT, env=ENV, capture_output=True, text=True,
                          timeout=timeout)


@pytest.fixture(scope="module")
def sweep_dir(sweeps):
    """The shared small toy sweep (conftest.py; 2 seeds × 3 strategies, figures drawn by the sweep), redrawn
    once more from its files alone."""
    out = Path(sweeps[0])
    r = _run("-m", "experiments.plot", str(out))
    assert r.returncode == 0, r.stderr[-2000:]
    return out


def test_every_figure_file_is_produced(sweep_dir):
    report = (sweep_dir / "report.md").read_text()
    for fid, name, *_ in FIGURES:
        f = sweep_dir / "figures" / name
        if fid == "8.6":
            assert not f.exists() and "snapshots exist only for robot-world runs" in report
        else:
            assert f.is_file() and f.stat().st_size > 2000, name
            assert f"figures/{name}" in report


def test_report_lists_every_claim_with_a_verdict(sweep_dir):
    report = (sweep_dir / "report.md").read_text()
    verdicts = (V.REPRODUCED, V.NOT_REPRODUCED, V.INCONCLUSIVE)
    rows = [line for line in report.splitlines() if line.startswith("| ")]
    for _, text, _ in V.CLAIMS:
        row = [line for line in rows if line.startswith(f"| {text} |")]
        assert len(row) == 1, text
        assert any(f"**{v}**" in row[0] for v in verdicts), row[0]
    assert (sweep_dir / "verdicts.json").is_file()


def test_redraw_is_idempotent_and_only_option(sweep_dir):
    r = _run("-m", "experiments.plot", str(sweep_dir), "--only", "8.8", "--no-report")
    assert r.returncode == 0 and "fig8_8_test_error.png" in r.stdout


@pytest.mark.parametrize("args", [["/nonexistent/sweep"], ["."], ["--only", "9.9", "."]])
def test_bad_input_is_a_one_line_error(args):
    r = _run("-m", "experiments.plot", *args, timeout=60)
    assert r.returncode != 0
    lines = [line for line in r.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in r.stderr, r.stderr


def test_gamma_figure_is_drawn_from_summary_json(tmp_path):
    """The γ figure needs summary.json's strategies.lppa.gamma and nothing from runs.npz."""
    import json

    import numpy as np

    from lppa_jax.results.plots import draw_all

    gamma = {"t": [600, 700, 800], "grasp": [0.2, 0.4, 0.5], "push": [None, 0.05, 0.1],
             "grasp_std": [0.1, 0.1, 0.05], "push_std": [None, 0.0, 0.02],
             "correct_share": {"grasp": 0.41, "push": 0.07}, "lp_nonzero_share": 0.7,
             "tolerance": {"pos_tol_m": 0.035, "tilt_tol_rad": 0.51}}
    (tmp_path / "config.json").write_text(json.dumps({"world": "toy"}))
    np.savez(tmp_path / "runs.npz")                                  # no arrays at all
    (tmp_path / "summary.json").write_text(json.dumps({"strategies": {"lppa": {"gamma": gamma}}}))
    [fig] = draw_all(tmp_path, ("8.7c",))
    assert not fig.skipped and (tmp_path / fig.file).stat().st_size > 2000
    assert "70.0%" in fig.note and "3.5 cm" in fig.note
    (tmp_path / "summary.json").write_text(json.dumps({"strategies": {"lppa": {}}}))
    [fig] = draw_all(tmp_path, ("8.7c",))
    assert fig.skipped and "strategies.lppa.gamma" in fig.note and not (tmp_path / "figures/fig8_7c_gamma.png").exists()


def test_every_figure_carries_its_command_hardware_and_date(sweep_dir, tmp_path, monkeypatch):
    """Each figure a sweep draws has one provenance line: the sweep's command line, the CPU and device, the
    date it finished (drawn here from a copy of the shared sweep's files, with the stamp recorded)."""
    import re
    import shutil

    from lppa_jax.results.plots import common, draw_all

    for name in ("config.json", "summary.json", "runs.npz"):
        shutil.copy(sweep_dir / name, tmp_path / name)
    lines = []
    monkeypatch.setattr(common, "stamp", lambda fig, line: lines.append(line) or 0.0)   # 0.0: the height it takes
    drawn = [r for r in draw_all(tmp_path) if not r.skipped]
    run = common.load_run(tmp_path)
    line = common.provenance(run)
    assert len(drawn) == len(FIGURES) - 1 and lines == [line] * len(drawn)
    assert line.startswith("python -m experiments.sweep --world toy --seeds 2 ")
    assert f" · {run.config['host_cpu']}, {run.config['device']} · " in line
    assert re.search(r" · 20\d\d-\d\d-\d\d \d\d:\d\d UTC$", line), line


def test_provenance_says_what_a_sweep_did_not_record():
    from lppa_jax.results.plots.common import Run, provenance

    old = Run(Path("."), {"world": "toy"}, {"strategies": {}}, {})
    assert provenance(old) == "command not recorded · hardware not recorded · date not recorded"
    resumed = Run(Path("."), {"argv": ["--seeds", "2", "--out", "a b"], "host_cpu": "X", "device": "cpu:cpu"},
                  {"timing": {"resumed_from": 40, "finished": "2026-12-24 11:21 UTC"}}, {})
    assert provenance(resumed) == ("python -m experiments.sweep --seeds 2 --out 'a b' (resumed from t = 40) · X, "
                                   "cpu:cpu · 2026-12-24 11:21 UTC")


def test_a_command_figure_states_its_command_machine_and_now():
    import re

    from lppa_jax.results.plots.common import command_provenance

    line = command_provenance("python -m experiments.world", ["--n", "20", "--plot", "a b.png"], "CPU X, cpu")
    assert re.fullmatch(r"python -m experiments\.world --n 20 --plot 'a b\.png' · CPU X, cpu · "
                        r"20\d\d-\d\d-\d\d \d\d:\d\d UTC", line), line


def test_a_long_provenance_line_is_wrapped_inside_a_narrow_figure(tmp_path):
    """Fig. 8.2's split tree is as narrow as 4 inches; its provenance line is wrapped at its spaces, so no
    part of it lies beyond the figure's left edge."""
    import matplotlib
    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from lppa_jax.results.plots.common import stamp

    line = ("python -m experiments.sweep --world toy --seeds 3 --interactions 1000 --out runs/a-long-directory-name "
            "--hand-interval 250 · AMD EPYC 7B13, 2 cores; CPU · 2026-12-25T10:00:00Z")
    fig = plt.figure(figsize=(4.0, 2.0))
    stamp(fig, line)
    fig.canvas.draw()
    text = fig.texts[-1]
    box = text.get_window_extent(fig.canvas.get_renderer())
    assert box.x0 >= 0 and box.x1 <= fig.bbox.width + 1, (box, fig.bbox)
    assert text.get_text().replace("\n", " ") == line
    plt.close(fig)


def test_fig_8_8_quotes_robot_units_on_a_robot_world_only_and_counts_one_seed(tmp_path, monkeypatch):
    """The footnote of Fig. 8.8 gives the reference world's cm and rad on a robot world only (an analytic world
    has no physical units); a legend counts "1 seed"."""
    from lppa_jax.results.plots import errors
    from lppa_jax.results.plots.common import Run

    summary = {"strategies": {"lppa": {"test_error": {"t": [120, 200], "mean": [1.0, 0.9], "std": [0.0, 0.0],
                                                      "per_seed": [[1.0, 0.9]]}}}}
    drawn = {}

    def keep(fig, path, line, caption=None, dpi=None):
        drawn[path] = (caption, fig.axes[0].get_legend_handles_labels()[1])

    monkeypatch.setattr(errors, "save", keep)
    for world in ("toy", "control", "robot"):
        errors.fig_8_8(Run(tmp_path, {"world": world}, summary, {}), world)
    for world in ("toy", "control"):
        assert "cm" not in drawn[world][0] and "no physical units" in drawn[world][0]
    assert "3.5 cm" in drawn["robot"][0]
    assert drawn["toy"][1] == ["lppa (1 seed)"]
