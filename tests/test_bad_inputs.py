"""Every rejected input of experiments.sweep, in one table: exit status 2, exactly one stderr line
``error: …``, no traceback, nothing compiled and nothing written (no runs/ directory, no probe left
behind).  Then the rules behind them: ExperimentConfig.validate's field names rewritten to flags, the
memory estimate that refuses oversized runs, and one flag per LearnerParams field."""
import dataclasses
import json
import os
from pathlib import Path

import jax
import numpy as np
import pytest

from cli import as_typed, in_process
from experiments import sweep
from experiments import options
from lppa_jax.driver import build
from lppa_jax.learner import LearnerParams
from lppa_jax.peers.alpgmm import AlpGmmParams

ROOT = Path(__file__).resolve().parents[1]
COMPILES = []
jax.monitoring.register_event_duration_secs_listener(
    lambda event, duration, **kw: COMPILES.append(event) if event.endswith("backend_compile_duration") else None)


def _write(root: Path, name: str, text: str) -> str:
    path = root / name
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(text)
    return str(path)


def _sweep_dir(root: Path, name: str, args: dict, digest: str | None = None) -> str:
    """A sweep directory: config.json with ``args`` (and the resolved ε a sweep writes beside them), and one
    checkpoint whose config digest is ``digest``."""
    d = root / name
    d.mkdir()
    (d / "config.json").write_text(json.dumps({"args": args, "params": {"epsilon": 0.1}}))
    if digest is not None:
        from lppa_jax.checkpoint import CheckpointStore

        store = CheckpointStore(str(d / "checkpoints"))
        store.save(120, {"x": np.ones(2, np.float32)}, {"t": 120, "config": digest})
        store.close()
    return str(d)


# (id, argv without --world toy unless it starts with --resume, a piece of the one error line).
# Inputs that need files are built by ``_inputs`` below from names in angle brackets.
TABLE = [
    # seeds
    ("seeds-zero", ["--seeds", "0"], "--seeds 0 out of range"),
    ("seeds-negative", ["--seeds", "-3"], "--seeds -3"),
    ("seeds-text", ["--seeds", "x"], "invalid int value"),
    ("seeds-too-many", ["--seeds", "2000"], "must be in [1, 1000]"),
    # interactions
    ("interactions-below-bootstrap", ["--interactions", "100", "--bootstrap", "500"],
     "--interactions 100 must exceed --bootstrap 500"),
    ("interactions-beyond-int32", ["--interactions", "100000000000"], "--interactions 100000000000 out of range"),
    ("interactions-beyond-memory", ["--seeds", "1", "--interactions", "2000000000"], "GiB of memory"),
    ("interactions-float", ["--interactions", "1.5"], "invalid int value"),
    # bootstrap
    ("bootstrap-small", ["--bootstrap", "5"], "--bootstrap 5 out of range"),
    ("bootstrap-beyond-memory", ["--bootstrap", "200000", "--interactions", "200100"], "bootstrap clustering"),
    # test set, chunk, seed, checkpoints
    ("test-zero", ["--test", "0"], "--test 0"),
    ("test-beyond-int32", ["--test", "3000000000"], "--test 3000000000 out of range"),
    ("chunk-zero", ["--chunk", "0"], "--chunk 0"),
    ("chunk-beyond-int32", ["--chunk", "99999999999"], "--chunk 99999999999 out of range"),
    ("seed-negative", ["--seed", "-1"], "--seed -1"),
    ("seed-beyond-32-bits", ["--seed", "99999999"], "scikit-learn"),
    ("checkpoint-negative", ["--checkpoint-every", "-5"], "--checkpoint-every -5"),
    # batch
    ("batch-zero", ["--batch", "0"], "--batch 0"),
    ("batch-not-dividing", ["--batch", "7"], "--batch 7 must divide"),   # neither the chunk (100) nor 250
    ("batch-huge", ["--batch", "100000000000"], "--batch 100000000000 out of range"),
    # hand models
    ("hand-interval-negative", ["--hand-interval", "-1"], "--hand-interval -1 must be ≥ 0"),
    ("hand-steps-zero", ["--hand-steps", "0"], "--hand-steps 0"),
    ("hand-hidden-zero", ["--hand-hidden", "0"], "--hand-hidden 0"),
    ("hand-warm-steps-negative", ["--hand-warm-steps", "-5"], "--hand-warm-steps -5 must be ≥ 0"),
    ("hand-hidden-beyond-memory", ["--hand-hidden", "200000"], "hand models"),
    ("hand-models-unknown", ["--hand-models", "tree"], "invalid choice"),
    # learner parameters (one flag each)
    ("epsilon-above-one", ["--epsilon", "1.5"], "--epsilon 1.5 out of range"),
    ("epsilon-nan", ["--epsilon", "nan"], "--epsilon nan"),
    ("epsilon-text", ["--epsilon", "x"], "invalid float value"),
    ("tau-zero", ["--tau", "0"], "--tau 0"),
    ("tau-beyond-history", ["--tau", "60"], "gamma_len"),
    ("omega-negative", ["--omega", "-1"], "--omega -1"),
    ("pos-tol-zero", ["--pos-tol", "0"], "--pos-tol 0.0"),
    ("tilt-tol-negative", ["--tilt-tol", "-1"], "--tilt-tol -1.0"),
    ("ridge-infinite", ["--ridge", "inf"], "--ridge inf"),
    ("split-threshold-small", ["--split-threshold", "1"], "--split-threshold 1 out of range"),
    ("split-threshold-beyond-capacity", ["--split-threshold", "100000"], "capacity"),
    ("min-child-zero", ["--min-child", "0"], "--min-child 0"),
    # peer strategies' parameters (one flag each)
    ("riac-window-small", ["--strategies", "lppa,riac", "--riac-window", "1"], "--riac-window 1 out of range"),
    ("riac-shares-above-one", ["--strategies", "riac", "--riac-p-random", "0.9", "--riac-p-near-error", "0.2"],
     "--riac-p-near-error 0.2 out of range"),
    ("riac-flag-without-riac", ["--riac-window", "100"], "--riac-window 100 applies to --strategies riac only"),
    ("alpgmm-k-beyond-window", ["--strategies", "alpgmm", "--alpgmm-k-max", "300"], "--alpgmm-k-max 300 out of range"),
    ("alpgmm-k-max-zero", ["--strategies", "lppa,alpgmm", "--alpgmm-k-max", "0"],
     "--alpgmm-k-max 0 out of range; must be in [1, fit_window=250]"),
    ("alpgmm-k-max-below-k-min", ["--strategies", "lppa,alpgmm", "--alpgmm-k-max", "1"],
     "--alpgmm-k-min 2 out of range; must be in [1, k_max=1]"),
    ("alpgmm-k-max-float", ["--strategies", "alpgmm", "--alpgmm-k-max", "10.5"], "invalid int value"),
    ("riac-history-at-trigger", ["--strategies", "lppa,riac", "--riac-history", "200", "--riac-window", "100"],
     "--riac-max-region-size 200 out of range; must be a whole number in [1, history − 1 = 199]"),
    ("riac-split-rule-unknown", ["--strategies", "riac", "--riac-split-rule", "iac"], "invalid choice"),
    ("riac-min-region-size-large", ["--strategies", "riac", "--riac-min-region-size", "150"],
     "--riac-min-region-size 150 out of range"),
    ("riac-range-ratio-half", ["--strategies", "riac", "--riac-min-range-ratio", "0.5"],
     "--riac-min-range-ratio 0.5 out of range; must be in [0, 0.5)"),
    ("riac-discard-all", ["--strategies", "riac", "--riac-discard-ratio", "1"], "--riac-discard-ratio 1.0 out of range"),
    ("alpgmm-criterion-unknown", ["--strategies", "alpgmm", "--alpgmm-criterion", "xic"], "invalid choice"),
    # grid values
    ("grid-no-values", ["--grid", "epsilon"], "--grid"),
    ("grid-unknown-name", ["--grid", "gamma=1,2"], "unknown parameter 'gamma'"),
    ("grid-float-for-int", ["--grid", "tau=2.5"], "must be integers"),
    ("grid-name-twice", ["--grid", "epsilon=0.1 epsilon=0.2"], "given twice"),
    ("grid-value-out-of-range", ["--grid", "epsilon=1.5"], "--grid point epsilon 1.5"),
    ("grid-and-flag", ["--grid", "epsilon=0.1,0.2", "--epsilon", "0.3"], "both set epsilon"),
    ("grid-empty-group", ["--grid", "epsilon=0.1;;tau=5"], "an empty group"),
    ("grid-point-twice", ["--grid", "boot_weight=1; boot_weight=0,1"], "the point boot_weight=1.0 is given twice"),
    ("grid-reading-out-of-range", ["--grid", "boot_weight=1; gamma_clock=2"], "--grid point gamma_clock 2"),
    ("control-with-backend", ["--world", "control", "--backend", "mujoco"], "--world control is pure JAX"),
    # strategies, world, backend, flags
    ("strategy-unknown", ["--strategies", "lppa,nope"], "unknown nope"),
    ("strategy-twice", ["--strategies", "lppa,lppa"], "duplicates"),
    ("strategy-none", ["--strategies", ","], "at least one"),
    ("world-unknown", ["--world", "mars"], "invalid choice"),
    ("backend-for-toy", ["--backend", "mjx"], "--backend mjx applies to the robot worlds only"),
    ("backend-unknown", ["--backend", "warp"], "invalid choice"),
    ("flag-unknown", ["--no-such-flag"], "unrecognized arguments"),
    # config files
    ("config-missing", ["--config", "<missing.json>"], "no such file"),
    ("config-not-json", ["--config", "<bad.json>"], "not valid JSON"),
    ("config-list", ["--config", "<list.json>"], "JSON object"),
    ("config-unknown-key", ["--config", "<unknown.json>"], "unknown key 'colour'"),
    ("config-string-for-int", ["--config", "<type.json>"], "seeds must be an integer"),
    ("config-bool-for-int", ["--config", "<bool.json>"], "seeds must be an integer"),
    ("config-text-for-float", ["--config", "<float.json>"], "epsilon must be a number"),
    ("config-out-of-range", ["--config", "<range.json>"], "--interactions 50 must exceed"),
    ("config-param-out-of-range", ["--config", "<param.json>"], "--epsilon 2.0"),
    ("config-bad-choice", ["--config", "<choice.json>"], "hand_models must be one of"),
    # resume directories
    ("resume-missing", ["--resume", "<nowhere>"], "no such directory"),
    ("resume-empty", ["--resume", "<empty>"], "no config.json"),
    ("resume-not-json", ["--resume", "<garbled>"], "config.json: not valid JSON"),
    ("resume-truncated-config", ["--resume", "<truncated>"], "config.json: not valid JSON (Unterminated string"),
    ("resume-no-args", ["--resume", "<other-program>"], "no readable 'args'"),
    ("resume-unknown-option", ["--resume", "<unknown-option>"], "unknown option 'colour'"),
    ("resume-no-checkpoint", ["--resume", "<no-checkpoint>"], "no checkpoint"),
    ("resume-another-config", ["--resume", "<another-config>"], "written by another configuration"),
    ("resume-flag-disagrees", ["--resume", "<another-config>", "--seeds", "3"], "--seeds 3 disagrees"),
    ("resume-default-param-disagrees", ["--resume", "<another-config>", "--epsilon", "0.3"], "(epsilon = 0.1)"),
    ("resume-with-config", ["--resume", "<no-checkpoint>", "--config", "<ok.json>"], "cannot be combined"),
    # output paths
    ("out-uncreatable", ["--out", "/proc/x"], "cannot create or write"),
    ("out-is-a-file", ["--out", "<a-file>"], "exists and is not a directory"),
    ("out-under-a-file", ["--out", "<a-file>/sub"], "is not a directory"),
    ("out-empty", ["--out", ""], "empty path"),
    ("out-has-checkpoints", ["--out", "<another-config>"], "already holds checkpoints"),
    ("out-holds-a-sweep", ["--out", "<no-checkpoint>"], "already holds a sweep's files (config.json)"),
]


def _inputs(root: Path) -> dict[str, str]:
    toy = {"world": "toy", "seeds": 1, "interactions": 200, "bootstrap": 120}
    (root / "empty").mkdir()
    return {
        "missing.json": str(root / "missing.json"), "nowhere": str(root / "nowhere"), "empty": str(root / "empty"),
        "bad.json": _write(root, "bad.json", "{not json"), "list.json": _write(root, "list.json", "[1, 2]"),
        "unknown.json": _write(root, "unknown.json", '{"seeds": 2, "colour": "red"}'),
        "type.json": _write(root, "type.json", '{"seeds": "3"}'), "bool.json": _write(root, "bool.json", '{"seeds": true}'),
        "float.json": _write(root, "float.json", '{"epsilon": "big"}'),
        "range.json": _write(root, "range.json", '{"interactions": 50}'),
        "param.json": _write(root, "param.json", '{"epsilon": 2}'),
        "choice.json": _write(root, "choice.json", '{"hand_models": "tree"}'),
        "ok.json": _write(root, "ok.json", "{}"),
        "garbled": str(Path(_write(root, "garbled/config.json", "{not json")).parent),
        "truncated": str(Path(_write(root, "truncated/config.json", json.dumps({"args": toy})[:30])).parent),
        "other-program": str(Path(_write(root, "other/config.json", '{"results": [1, 2]}')).parent),
        "unknown-option": _sweep_dir(root, "unknown-option", dict(toy, colour="red")),
        "no-checkpoint": _sweep_dir(root, "no-checkpoint", toy),
        "another-config": _sweep_dir(root, "another-config", toy, digest="0" * 16),
        "a-file": _write(root, "a-file", "not a directory"),
    }


def _argv(case: list[str], files: dict[str, str]) -> list[str]:
    argv = []
    for a in case:
        if a.startswith("<"):
            name, _, rest = a[1:].partition(">")
            a = files[name] + rest
        argv.append(a)
    return argv if argv[0] == "--resume" else ["--world", "toy", *argv]


def _listing(root: Path) -> set[str]:
    return {str(p.relative_to(root)) for p in root.rglob("*")}


@pytest.mark.parametrize("case,expected", [(c[1], c[2]) for c in TABLE], ids=[c[0] for c in TABLE])
def test_every_rejected_input_is_one_line_before_anything_runs(case, expected, tmp_path, monkeypatch, capsys):
    files = _inputs(tmp_path)
    monkeypatch.chdir(tmp_path)
    before = _listing(tmp_path)
    COMPILES.clear()
    code, _, err = in_process(sweep.main, _argv(case, files), capsys)
    lines = err.strip().splitlines()
    assert code == 2, (case, err)
    assert len(lines) == 1 and lines[0].startswith("error:") and "Traceback" not in err, (case, err)
    assert expected in lines[0], (case, lines[0])
    assert COMPILES == [], f"{case}: compiled {len(COMPILES)} program(s) before refusing"
    assert _listing(tmp_path) == before, (case, _listing(tmp_path) - before)   # no runs/, no probe


@pytest.mark.parametrize("args,expected", [
    (["--out", "/proc/x"], "cannot create or write a directory in /proc"),
    (["--seeds", "1", "--interactions", "100000000000"], "--interactions 100000000000 out of range"),
    (["--seeds", "1", "--interactions", "2000000000"], "GiB of memory"),
])
def test_command_line_refusal_is_one_line_and_leaves_nothing(args, expected, tmp_path):
    """As a user types it: a fresh process, one line, nothing compiled (JAX_LOG_COMPILES=1 logs every compile;
    it also logs the shape-only tracing of the memory estimate, ``jax.eval_shape``, which compiles nothing and
    which a user, who does not set it, never sees)."""
    env = dict(os.environ, PYTHONPATH=str(ROOT), JAX_LOG_COMPILES="1")
    code, _, err = as_typed("experiments.sweep", ["--world", "toy", *args], cwd=tmp_path, env=env)
    assert code == 2, err
    assert "Compiling" not in err and "XLA compilation" not in err, err
    lines = [line for line in err.strip().splitlines() if not line.startswith("Finished tracing")]
    assert len(lines) == 1 and lines[0].startswith("error:") and expected in lines[0], err
    assert list(tmp_path.iterdir()) == []   # no runs/sweep-…/config.json


def test_validate_names_fields_and_the_cli_names_flags():
    """The library names its fields (``field=value``); the command line names the same fields as its flags, from
    the fields the error carries (``ConfigError``), never by parsing the message."""
    from lppa_jax.config_error import ConfigError
    from lppa_jax.experiment import ExperimentConfig
    from lppa_jax.hand.model import HandModelConfig

    def refusal(make):
        with pytest.raises(ConfigError) as info:
            make()
        return str(info.value), options.flag_words(info.value)

    assert refusal(lambda: ExperimentConfig(n_interactions=100).validate()) == (
        "n_interactions=100 must exceed n_bootstrap=500 (interactions count the bootstrap)",
        "--interactions 100 must exceed --bootstrap 500 (interactions count the bootstrap)")
    assert refusal(lambda: ExperimentConfig(n_seeds=0).validate())[1].startswith("--seeds 0 out of range")
    assert refusal(lambda: HandModelConfig(steps=0)) == ("HandModelConfig.steps=0: must be an integer >= 1",
                                                         "--hand-steps 0: must be an integer >= 1")
    lib, cli = refusal(lambda: ExperimentConfig(params=LearnerParams(split_threshold=100, min_child=70)).validate())
    assert lib == "learner params: split_threshold=100 out of range; must be ≥ 2 · min_child"
    assert cli == "learner params: --split-threshold 100 out of range; must be ≥ 2 · --min-child"
    lib, cli = refusal(lambda: ExperimentConfig(batch=3).validate())
    assert lib.startswith("batch=3 must divide") and "from chunk=100, hand.retrain_interval=250, n_interactions=3000" in lib
    assert cli.startswith("--batch 3 must divide") and "from --chunk 100, --hand-interval 250, --interactions 3000" in cli
    # a grid point's fields keep their own names (they are the point's, not the command line's)
    lib, cli = refusal(lambda: ExperimentConfig(grid=((("epsilon", 1.5),),)).validate())
    assert lib == "grid point epsilon 1.5: learner params: epsilon=1.5 out of range; must be in [0, 1]"
    assert cli == "--grid point epsilon 1.5: learner params: epsilon=1.5 out of range; must be in [0, 1]"
    lib, cli = refusal(lambda: ExperimentConfig(strategies=("lppa", "alpgmm"), strategy_params={"alpgmm": AlpGmmParams(k_min=5)}).validate())
    assert lib.startswith("strategies=lppa,alpgmm: alpgmm params: k_min=5 out of range")
    assert cli.startswith("--strategies lppa,alpgmm: --alpgmm-k-min 5 out of range")
    assert options.flag_words(ValueError("any other refusal")) == "any other refusal"


@pytest.mark.parametrize("kw", [
    dict(),
    dict(hand=None),
    dict(hand_models="leaf", batch=2, grid=((("epsilon", 0.1),), (("epsilon", 0.2),))),
    dict(hand_dtype="float32", chunk=30, strategies=("lppa",)),
    dict(strategies=("lppa", "riac", "alpgmm"), strategy_params={"alpgmm": AlpGmmParams(fit_window=40, k_max=4)}),   # the peers' state
])
def test_memory_estimate_is_the_state_template_size(kw):
    """The parts that refuse oversized runs count every array of the sweep's state exactly once (grouped from
    the same template the checkpoint restores into), and the refusal sits at that sum."""
    from lppa_jax import experiment as ex
    from lppa_jax.hand.model import HandModelConfig

    base = dict(n_seeds=2, strategies=("lppa", "random"), n_interactions=200, n_bootstrap=120, n_test=60,
                chunk=20, hand=HandModelConfig(hidden_size=8, steps=10, retrain_interval=40))
    cfg = ex.ExperimentConfig(**{**base, **kw}).validate()
    template = ex.state_template(cfg)
    nbytes = sum(int(np.prod(x.shape)) * np.dtype(x.dtype).itemsize for x in jax.tree.leaves(template))
    parts = build.memory_estimate(cfg)
    assert sum(v for k, v in parts.items() if k != "bootstrap clustering") == nbytes, parts
    with pytest.raises(ValueError, match="GiB of memory"):
        build.check_memory(cfg, sum(parts.values()) - 1)
    build.check_memory(cfg, sum(parts.values()))


def test_every_learner_parameter_has_a_flag_that_reaches_the_config():
    from lppa_jax.learner import LearnerParams

    fields = [f.name for f in dataclasses.fields(LearnerParams) if f.name != "strategy"]
    assert list(options.PARAM_OPTIONS) == fields
    from lppa_jax.driver.build import GRID_FLOATS, GRID_INTS
    assert set(GRID_INTS) | set(GRID_FLOATS) == set(fields)
    help_text = options.build_parser().format_help()
    values = {"epsilon": "0.2", "tau": "7", "omega": "20", "pos_tol": "0.05", "tilt_tol": "0.4", "ridge": "2.0",
              "split_threshold": "200", "min_child": "60"}
    argv = ["--world", "toy"]
    for name in fields:
        assert options.flag(name) in help_text
        argv += [options.flag(name), values.get(name, "1")]
    args, _ = options.resolve_args(argv)
    cfg = build.experiment_config(args, options.validate(args))
    for name in fields:
        assert float(getattr(cfg.params, name)) == pytest.approx(float(values.get(name, "1"))), name
    args, _ = options.resolve_args(["--world", "toy"])
    assert build.experiment_config(args, options.validate(args)).params == LearnerParams()   # no flag: the defaults


def test_every_peer_parameter_has_a_flag_that_reaches_the_config():
    from lppa_jax.peers.alpgmm import AlpGmmParams
    from lppa_jax.peers.riac import RiacParams

    expected = {f"riac_{f.name}": ("riac", f.name) for f in dataclasses.fields(RiacParams)}
    expected.update({f"alpgmm_{f.name}": ("alpgmm", f.name) for f in dataclasses.fields(AlpGmmParams)})
    assert options.PEER_FIELDS == expected
    help_text = options.build_parser().format_help()
    values = {"riac_window": "150", "riac_history": "160", "riac_p_random": "0.3", "riac_p_near_error": "0.05", "riac_near_spread": "0.2",
              "riac_max_region_size": "120", "riac_min_region_size": "12", "riac_min_range_ratio": "0.1",
              "riac_discard_ratio": "0.5", "riac_split_rule": "lppa",
              "alpgmm_random_share": "0.1", "alpgmm_reg_covar": "1e-5", "alpgmm_fit_window": "200",
              "alpgmm_k_min": "3", "alpgmm_k_max": "6", "alpgmm_criterion": "bic", "alpgmm_em_iters": "50"}
    assert set(values) == set(expected)
    argv = ["--world", "toy", "--strategies", "lppa,riac,alpgmm"]
    for name in expected:
        assert options.flag(name) in help_text
        argv += [options.flag(name), values[name]]
    args, _ = options.resolve_args(argv)
    cfg = build.experiment_config(args, options.validate(args))
    for name, (peer, field) in expected.items():
        got = getattr(cfg.params_of(peer), field)
        assert (got == values[name]) if isinstance(got, str) else float(got) == pytest.approx(float(values[name]))
    args, _ = options.resolve_args(["--world", "toy", "--strategies", "riac,alpgmm"])
    cfg = build.experiment_config(args, options.validate(args))
    assert cfg.params_of("riac") == RiacParams() and cfg.params_of("alpgmm") == AlpGmmParams()   # no flag: the papers'
    assert cfg.strategy_params == ()


def test_names_world_configs_and_verdicts_import_without_jax():
    """The shared names, the world configurations and the verdicts are light (a fresh interpreter: none of
    them pulls in jax), so every layer reads them from one place and no module keeps a copy."""
    import subprocess
    import sys

    code = ("import sys, lppa_jax.names, lppa_jax.worlds.robot.config, lppa_jax.results.verdicts; "
            "print(sorted(m for m in ('jax', 'mujoco') if m in sys.modules))")
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.strip() == "[]"


@pytest.mark.parametrize("kw", [dict(), dict(hand=None), dict(n_interactions=3001, chunk=7),
                                dict(n_bootstrap=120, n_interactions=1000, chunk=1000)])
def test_schedule_sizes_are_the_schedules_lengths(kw):
    """The state's shapes come from arithmetic on the schedule (cheap for any size), equal to its lengths."""
    from lppa_jax.driver.config import ExperimentConfig, schedule, schedule_sizes
    from lppa_jax.hand.model import HandModelConfig

    for hand in (HandModelConfig(), HandModelConfig(retrain_interval=333)):
        cfg = ExperimentConfig(**{"hand": hand, **kw})
        sch = schedule(cfg)
        assert schedule_sizes(cfg) == (len(sch.eval_t), len(sch.hand_t)), kw


@pytest.mark.parametrize("flag,value,says", [
    ("chunk", 1000, "the test error is evaluated at t = 120 and t = 200 only"),
    ("hand_interval", 130, "the hand models are trained at t = 120 and t = 200 only"),
])
def test_a_chunk_or_hand_interval_longer_than_the_loop_is_accepted_and_said(flag, value, says):
    """Longer than the loop (here 80 steps): a valid schedule (the loop's start and end are always points),
    accepted, with one line saying what it leaves; within the loop, nothing is said."""
    args, _ = options.resolve_args(["--world", "toy", "--interactions", "200", "--bootstrap", "120", "--chunk", "20",
                                    "--hand-interval", "40", options.flag(flag), str(value)])
    options.validate(args)
    notes = options.schedule_notes(args)
    assert len(notes) == 1 and notes[0].startswith(f"note: {options.flag(flag)} {value} is longer than the "
                                                   f"loop's 80 steps (t = 120 … 200); accepted")
    assert says in notes[0]
    args, _ = options.resolve_args(["--world", "toy", "--interactions", "200", "--bootstrap", "120",
                                    "--chunk", "80", "--hand-interval", "80"])
    assert options.schedule_notes(args) == []


def test_compare_on_a_directory_that_is_not_a_sweep_names_what_it_lacks(tmp_path, capsys):
    """compare advises experiments.plot only where plot can write the verdicts (a sweep's files and arrays)."""
    from experiments import compare

    record = ROOT / "docs" / "results" / "robot-seeds10"
    (tmp_path / "other").mkdir()
    (tmp_path / "other" / "notes.txt").write_text("not a sweep")
    arrays = tmp_path / "no-verdicts"
    arrays.mkdir()
    for name in ("config.json", "summary.json", "evidence.npz"):
        (arrays / name).write_bytes((record / name).read_bytes())
    bare = tmp_path / "no-arrays"
    bare.mkdir()
    for name in ("config.json", "summary.json"):
        (bare / name).write_bytes((record / name).read_bytes())
    for d in ("other", "no-verdicts", "no-arrays"):
        assert compare.main([str(record), str(tmp_path / d)]) == 2
    lines = capsys.readouterr().err.strip().splitlines()
    assert len(lines) == 3 and all(line.startswith("error:") for line in lines), lines
    assert "is not a sweep directory: it lacks config.json and summary.json" in lines[0]
    assert f"write it with python -m experiments.plot {arrays}" in lines[1]
    assert "nor runs.npz or evidence.npz to compute it from" in lines[2]
    assert "experiments.plot" not in lines[0] + lines[2]


def test_an_emptied_checkpoint_metadata_file_is_one_warning_and_the_previous_step(tmp_path, caplog, capfd):
    """orbax reads a step's _CHECKPOINT_METADATA when it lists and restores steps; emptied, it logs
    "ERROR:absl:Failed to json parse …" and goes on.  The store's own one-line warning names the damaged
    file and the previous step is restored; orbax's record does not reach the user."""
    import logging

    from lppa_jax.checkpoint import CheckpointStore

    store = CheckpointStore(str(tmp_path / "ck"))
    for step in (40, 80):
        store.save(step, {"x": np.full(3, step, np.float32)}, {"t": step})
    store.close()
    (tmp_path / "ck" / "80" / "_CHECKPOINT_METADATA").write_text("")
    caplog.set_level(logging.INFO)
    warnings = []
    store = CheckpointStore(str(tmp_path / "ck"))
    step, arrays, meta = store.restore_latest(report=warnings.append)
    assert store.restore_meta(40)["t"] == 40
    store.close()
    assert step == 40 and arrays["x"].tolist() == [40.0] * 3 and meta["t"] == 40
    assert len(warnings) == 1 and "checkpoint 80" in warnings[0] and "_CHECKPOINT_METADATA is 0 bytes" in warnings[0]
    assert not [r for r in caplog.records if "json parse" in r.getMessage()]
    assert "json parse" not in capfd.readouterr().err


def test_sweep_help_is_grouped_and_states_the_ranges_it_enforces():
    """--help in groups; every flag the README's findings rest on says what it does and what it accepts (no
    bare "learner parameter X"); --seed states the bound ExperimentConfig.validate enforces; the epilog lists
    every output."""
    from lppa_jax.experiment import ExperimentConfig

    text = options.build_parser().format_help()
    for title, _, _ in options.HELP_GROUPS:
        assert f"\n{title}:\n" in text, title
    assert "learner parameter " not in text      # the fallback help of a field without its own
    for name in ("boot_weight", "gamma_clock", "lp_partial", "sampling", "gamma_estimator", "lp_abs"):
        assert options.PARAM_HELP[name].split(": ")[0].endswith(("0 or 1", "0, 1 or 2", "in [0, 1]")), name
    for name in options.PARAM_OPTIONS:
        assert name in options.PARAM_HELP, name
    assert f"in [0, {options.SEED_MAX}]" in text
    ExperimentConfig(seed=options.SEED_MAX).validate()
    with pytest.raises(ValueError, match=f"must be in \\[0, {options.SEED_MAX}\\]"):
        ExperimentConfig(seed=options.SEED_MAX + 1).validate()
    epilog = options.build_parser().epilog
    for output in ("config.json", "summary.json", "runs.npz", "evidence.npz", "verdicts.json", "figures/",
                   "report.md", "checkpoints/"):
        assert output in epilog, output
