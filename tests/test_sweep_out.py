"""A sweep never writes into a directory that holds a sweep's record or checkpoints unless told to (--force or
another --out): refused in one line before anything is written; --force deletes the sweep's own files and
nothing else; the two refusals around damaged checkpoints each name the fix."""
import json
import os
from pathlib import Path

import numpy as np
import pytest

from experiments import sweep
from tests.cli import in_process

TOY = ["--world", "toy", "--seeds", "1", "--interactions", "200", "--bootstrap", "120", "--test", "60",
       "--hand-interval", "0"]


def _record(root: Path, names=("config.json", "summary.json", "evidence.npz", "verdicts.json", "report.md")) -> Path:
    """A finished sweep record without checkpoints/ (as docs/results keeps one), with a file of the user's."""
    d = root / "record"
    (d / "figures").mkdir(parents=True)
    for name in names:
        (d / name).write_text(f"{name} of a finished sweep")
    (d / "figures" / "fig8_8_test_error.png").write_bytes(b"png")
    (d / "notes.md").write_text("the user's own notes")
    return d


def _snapshot(d: Path) -> dict[str, bytes]:
    return {str(p.relative_to(d)): p.read_bytes() for p in sorted(d.rglob("*")) if p.is_file()}


@pytest.mark.parametrize("held", [("config.json", "summary.json", "evidence.npz", "verdicts.json", "report.md"),
                                  ("report.md",), ("summary.json",), ()])
def test_a_finished_record_is_refused_and_left_as_it_is(held, tmp_path, capsys):
    d = _record(tmp_path, held)
    before = _snapshot(d)
    code, lines, err = in_process(sweep.main, [*TOY, "--out", str(d)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert lines[0].startswith(f"error: --out {d} already holds a sweep's files (") and "--force" in lines[0], err
    assert "another --out" in lines[0]
    assert _snapshot(d) == before                              # config.json not rewritten, nothing added


def test_checkpoints_are_refused_with_resume_and_force_named(tmp_path, capsys):
    from lppa_jax.checkpoint import CheckpointStore

    d = tmp_path / "stopped"
    store = CheckpointStore(str(d / "checkpoints"))
    store.save(160, {"x": np.ones(2, np.float32)}, {"t": 160})
    store.close()
    code, lines, err = in_process(sweep.main, [*TOY, "--out", str(d)], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1, err
    assert "already holds checkpoints (the newest at t = 160)" in lines[0]
    assert f"--resume {d}" in lines[0] and "--force" in lines[0] and "another --out" in lines[0]


def test_every_checkpoint_damaged_names_the_fix_both_ways(tmp_path, capsys):
    """--resume finds no usable checkpoint and a fresh start finds checkpoints: each line names --force (or
    another --out), so the two refusals are no loop."""
    from lppa_jax.checkpoint import CheckpointStore

    d = tmp_path / "damaged"
    d.mkdir()
    from experiments.options import resolve_args
    args, _ = resolve_args([*TOY, "--out", str(d)])
    (d / "config.json").write_text(json.dumps({"args": {k: v for k, v in vars(args).items()
                                                        if k not in ("no_figures", "force")}}))
    store = CheckpointStore(str(d / "checkpoints"))
    store.save(120, {"x": np.ones(2, np.float32)}, {"t": 120})
    store.close()
    for root, _, files in os.walk(d / "checkpoints" / "120"):
        for f in files:
            with open(os.path.join(root, f), "r+b") as fh:
                fh.truncate(0)
    code, _, err = in_process(sweep.main, ["--resume", str(d), "--no-figures"], capsys)
    assert code == 2, err
    last = err.strip().splitlines()[-1]
    assert last.startswith("error: no usable checkpoint") and "--force" in last and "another --out" in last, err
    code, lines, err = in_process(sweep.main, [*TOY, "--out", str(d)], capsys)
    assert code == 2 and "already holds checkpoints" in lines[0] and "--force" in lines[0], err


def test_force_deletes_the_sweeps_files_and_nothing_else(tmp_path, capsys):
    d = _record(tmp_path)
    (d / "checkpoints" / "120").mkdir(parents=True)
    replaced = sweep.check_fresh_out(str(d), force=True)
    assert sorted(os.path.basename(p) for p in replaced) == sorted(
        ["config.json", "summary.json", "evidence.npz", "verdicts.json", "report.md", "figures", "checkpoints"])
    sweep.remove_record(str(d), replaced)
    assert sorted(p.name for p in d.iterdir()) == ["notes.md"]
    assert "--force: deleted" in capsys.readouterr().err
    (d / "figures").mkdir()
    (d / "figures" / "mine.txt").write_text("kept")
    (d / "figures" / "fig.png").write_bytes(b"png")
    sweep.remove_record(str(d), sweep.check_fresh_out(str(d), force=True))
    assert [p.name for p in (d / "figures").iterdir()] == ["mine.txt"]      # only the sweep's figures go


def test_force_and_resume_are_one_line_apart(tmp_path, capsys):
    d = _record(tmp_path)
    code, lines, err = in_process(sweep.main, ["--resume", str(d), "--force"], capsys)
    assert code == 2 and len(err.strip().splitlines()) == 1 and "--force starts a sweep afresh" in lines[0], err


def test_force_is_a_choice_of_the_invocation_not_of_the_sweep():
    from experiments.options import resolve_args

    args, _ = resolve_args([*TOY, "--force"])
    assert args.force is True
    args, _ = resolve_args(TOY)
    assert args.force is False
