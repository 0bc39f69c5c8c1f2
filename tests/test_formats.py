"""The versions of a sweep's files and their one migration point (``lppa_jax.formats``): a sweep written in
format 1 (the tilt tolerance called ``rot_tol``, checkpoints digested from a ``repr`` with exceptions) is
read, resumed and judged as one written now."""
import dataclasses
import json
import shutil
from pathlib import Path

import jax
import numpy as np
import pytest

from lppa_jax import experiment as ex
from lppa_jax import formats
from lppa_jax.worlds import toy
from lppa_jax.checkpoint import CheckpointStore, NoCheckpointError
from lppa_jax.peers.riac import RiacParams
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.driver.build import parse_grid
from lppa_jax.hand.model import HandModelConfig
from lppa_jax.learner import LearnerConfig, LearnerParams

RESULTS = Path(__file__).resolve().parents[1] / "docs" / "results"
V1_SWEEP = RESULTS / "robot-tol-double-seeds10-batch1-nohand"      # written in format 1, with --rot-tol given
FORMAT_1_RIAC = RiacParams(history=256, split_rule="lppa")         # R-IAC as format 1 ran it: LPPA's trigger


def test_format_1_digests_are_the_ones_format_1_wrote():
    """Known answers: ``config_digest`` of the code before format 2 (910a31d) on three configurations,
    pinned before the rename; format 2's digest of the same configurations is another."""
    cfgs = {
        "f4a5a68ca009ded6": ex.ExperimentConfig(),
        "1ee075aaf541a24b": ex.ExperimentConfig(strategies=("lppa", "riac", "alpgmm"), hand=None, batch=10,
                                                params=LearnerParams(pos_tol=0.07, tilt_tol=1.0561),
                                                strategy_params={"riac": FORMAT_1_RIAC}),
        "e8fe57e7f8edf305": ex.ExperimentConfig(n_seeds=2, grid=parse_grid("tilt_tol=0.5,1.0 boot_weight=0,1"),
                                                hand=HandModelConfig(warm_steps=300),
                                                learner=LearnerConfig(world=REACH, readings=("boot_weight",))),
    }
    for digest, cfg in cfgs.items():
        assert formats.config_digest(cfg, 1) == digest
        assert formats.config_digest(cfg) != digest
    # R-IAC's own split rule (the default since) is no configuration format 1 wrote
    own_rule = dataclasses.replace(cfgs["1ee075aaf541a24b"], strategy_params={})
    assert formats.config_digest(own_rule, 1) != "1ee075aaf541a24b"


def test_format_2_digests_every_field_but_the_checkpoint_interval():
    base = ex.ExperimentConfig()
    d = formats.config_digest
    assert d(base) == d(dataclasses.replace(base, checkpoint_every=7))
    changed = [dataclasses.replace(base, params=LearnerParams(tilt_tol=0.4)),
               dataclasses.replace(base, strategies=("lppa", "riac"), strategy_params={"riac": RiacParams(window=30)}),
               dataclasses.replace(base, strategies=("lppa", "riac")),
               dataclasses.replace(base, hand=HandModelConfig(warm_start=True, warm_steps=150)),
               dataclasses.replace(base, n_seeds=3)]
    assert len({d(c) for c in changed} | {d(base)}) == len(changed) + 1
    # pinned: a change of the state or the world must change it (last: the strategies as values of the learner's
    # configuration, LearnerConfig.strategies, where its peers' names and R-IAC's history length were; min_child and
    # split_threshold from the task's feature count, None until resolved)
    assert d(base) == "6576ef0802c9e96c"


def test_a_format_1_config_and_summary_read_as_format_2():
    config = formats.read_config(V1_SWEEP)
    raw = json.loads((V1_SWEEP / "config.json").read_text())
    assert "format" not in raw and "rot_tol" in raw["params"]           # the file as format 1 wrote it
    assert config["format"] == formats.FORMAT
    assert "rot_tol" not in config["params"] and config["params"]["tilt_tol"] == raw["params"]["rot_tol"]
    assert config["args"]["tilt_tol"] == raw["args"]["rot_tol"] == pytest.approx(1.0561)
    summary = formats.read_summary(V1_SWEEP)
    tol = summary["strategies"]["lppa"]["gamma"]["tolerance"]
    assert set(tol) == {"pos_tol_m", "tilt_tol_rad"}
    # format 1's other leftovers: no_figures in args, rot_tol axes in a grid text
    old = {"params": {"rot_tol": 0.5}, "args": {"no_figures": True, "grid": "rot_tol=0.5,1 epsilon=0.1; rot_tol=2"}}
    new = formats.migrate_config(old)
    assert new["args"] == {"grid": "tilt_tol=0.5,1 epsilon=0.1; tilt_tol=2"} and new["params"] == {"tilt_tol": 0.5}
    assert formats.migrate_config(new) is new                          # the current format passes through


def test_a_format_1_sweep_resumes_with_its_former_flag_names(tmp_path):
    from experiments.options import build_parser, resolve_args

    d = tmp_path / "sweep"
    d.mkdir()
    shutil.copy(V1_SWEEP / "config.json", d / "config.json")
    args, resume = resolve_args(["--resume", str(d), "--tilt-tol", "1.0561"])
    assert resume == str(d) and args.tilt_tol == pytest.approx(1.0561) and not hasattr(args, "rot_tol")
    # the former flag and grid names are still read, and not shown
    parsed = build_parser().parse_args(["--rot-tol", "0.4", "--grid", "rot_tol=0.3,0.6"])
    assert parsed.tilt_tol == 0.4 and parse_grid(parsed.grid) == ((("tilt_tol", 0.3),), (("tilt_tol", 0.6),))
    assert "--rot-tol" not in build_parser().format_help() and "--tilt-tol" in build_parser().format_help()


CFG = ex.ExperimentConfig(n_seeds=1, strategies=("lppa", "random"), n_interactions=160, n_bootstrap=100, n_test=40,
                          chunk=20, hand=None, checkpoint_every=20)


class Killed(Exception):
    pass


def test_a_format_1_checkpoint_resumes_and_a_foreign_one_is_refused(tmp_path):
    """A checkpoint written as format 1 wrote it (no ``format`` in its metadata, format 1's digest) is
    continued to the same arrays as an uninterrupted sweep; one whose format-1 digest names another
    configuration is refused."""
    world = ex.JaxWorld(toy.execute)
    whole = ex.run_experiment(dataclasses.replace(CFG, checkpoint_every=0), world)

    def kill(done):
        if done >= 40:
            raise Killed

    with pytest.raises(Killed):
        ex.run_experiment(CFG, world, progress=kill, checkpoint_dir=str(tmp_path / "now"))
    store = CheckpointStore(str(tmp_path / "now"))
    step = store.steps()[-1]
    arrays, meta = store.restore(step)
    store.close()
    assert meta["format"] == formats.FORMAT
    for name, digest in (("v1", formats.config_digest(CFG, 1)),
                         ("foreign", formats.config_digest(dataclasses.replace(CFG, seed=1), 1))):
        v1 = CheckpointStore(str(tmp_path / name))
        v1.save(step, arrays, {k: v for k, v in meta.items() if k not in ("format", "config", "sha256", "step")}
                | {"config": digest})
        v1.close()
    resumed = ex.run_experiment(CFG, world, checkpoint_dir=str(tmp_path / "v1"), resume=True, report=lambda line: None)
    assert resumed.resumed_from == step
    np.testing.assert_array_equal(np.asarray(resumed.test_error), np.asarray(whole.test_error))
    for a, b in zip(jax.tree.leaves(ex.run_arrays(resumed)), jax.tree.leaves(ex.run_arrays(whole))):
        np.testing.assert_array_equal(np.asarray(a), np.asarray(b))
    lines = []
    with pytest.raises(NoCheckpointError):
        ex.run_experiment(CFG, world, checkpoint_dir=str(tmp_path / "foreign"), resume=True, report=lines.append)
    assert any("different configuration" in line for line in lines)
