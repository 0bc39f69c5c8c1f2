"""The sweep's option table and its grammar: every flag of ``python -m experiments.sweep`` with its default,
type and help, the ``--grid`` parser (``parse_grid``) and ``UsageError`` (a bad input: one line, exit status 2),
the table generated where it can be from the dataclasses it fills (``LearnerParams``, ``RiacParams``, ``AlpGmmParams``),
so that flags and fields cannot drift apart.  Not a command: the sweep's parser, its config file and
``--resume`` read it, and so do the commands that share the sweep's flags (``gamma_check``) or read its
config.json (``compare``), without importing the sweep command."""
from __future__ import annotations

import argparse
import dataclasses
import json
import os

import numpy as np

from experiments.cli import OneLineParser as _Parser  # errors: one line, exit status 2

from lppa_jax import formats
from lppa_jax.config_error import ConfigError
from lppa_jax.driver import build
from lppa_jax.driver.build import PEER_FIELDS, check_memory, experiment_config, machine_memory
from lppa_jax.learner import LearnerParams
from lppa_jax.learner.config import INTEGER_PARAMS
from lppa_jax.names import PURE_WORLDS, THESIS_STRATEGIES
from lppa_jax.worlds.robot.config import WORLDS

SEED_MAX = (2**32 - 1 - 999) // 1000    # ExperimentConfig.validate's bound on --seed (a test holds them equal)

# name: (default, type, help).  The single table behind the parser, the config file and --resume.
OPTIONS: dict[str, tuple] = {
    "seeds": (10, int, "independent runs per strategy, each with its own bootstrap sample (§8.2: 10); in [1, 1000]"),
    "interactions": (3000, int, "interactions per run, bootstrap included (§8.2: t = 1 … 3000); more than "
                                "--bootstrap"),
    "bootstrap": (500, int, "uniformly random bootstrap interactions per run (§8.1.1: 500); ≥ 10"),
    "strategies": (",".join(THESIS_STRATEGIES), str,
                   "comma-separated subset of lppa,random,variance (§8.2.2) and the peers riac (R-IAC, Baranes & "
                   "Oudeyer 2009) and alpgmm (ALP-GMM, Portelas et al. 2019; docs/design/peers.md), or any strategy "
                   "registered with lppa_jax.registry.register, all vmapped in one sweep; in a config file also a "
                   "list"),
    "world": ("robot", str, "robot (UR10 + gripper simulation, §7; the reference world, calibrated to the thesis's "
                            "grasp : push), robot-literal (θ uniform as §7.2 draws it), robot-datasheet (datasheet "
                            "values, uncalibrated), robot-between (θ concentration 0.6, grasp share between "
                            "literal and robot), toy (analytic stand-in, pure JAX), or control (the positive "
                            "control: an analytic world with the effect structure the thesis reports, built so that "
                            "LPPA's narrative is the expected behaviour; pure JAX, a test world), or control-curves (the "
                            "learning-curve control: control's structure, with grasp learnt over a few hundred "
                            "samples and push still learning after a thousand; pure JAX, a test world)"),
    "backend": ("auto", str, "physics engine of the robot world: mujoco (the C engine on host threads), "
                             "mjx (MJX, called from the host every loop step; with Warp on a GPU the faster engine from "
                             "about 1000 interactions per call, docs/PERFORMANCE.md), or auto (by the batch width of "
                             "each world call: on a CPU-only machine always the C engine; on a GPU the C engine or host "
                             "MJX by the calibrated crossover, resolved once and recorded in config.json's 'engine')"),
    "out": (None, str, "output directory (default: runs/sweep-<world>-<time>)"),
    "test": (1000, int, "held-out uniform interactions for the generalisation error (§8.2.2, Fig. 8.8)"),
    "chunk": (100, int, "steps between test-error evaluations, progress updates and family-share windows"),
    "seed": (0, int, f"master random seed, in [0, {SEED_MAX}]: seed s of the sweep clusters its bootstrap with "
                     f"seed · 1000 + s, which must fit scikit-learn's 32 bits"),
    "hand_interval": (250, int, "interactions between hand-LSTM retraining points (§8.3, Fig. 9.1); 0: no hand models"),
    "hand_models": ("family", str, "hand LSTM granularity (§6.2.2): family (one per push/grasp family; cheap on "
                                   "CPU) or leaf (one per region slot)"),
    "hand_steps": (600, int, "Adam steps per hand-LSTM (re)training (§8.3; our choice)"),
    "hand_hidden": (64, int, "hand-LSTM hidden size (§8.3; our choice)"),
    "hand_warm_steps": (300, int, "after the first retraining point, continue from the previous point's hand "
                                  "LSTMs for N Adam steps (at most --hand-steps; default 300, chosen by the rule "
                                  "of docs/design/hand_model.md, 'Warm start'); 0: every retraining from a fresh "
                                  "init (cold)"),
    "grid": (None, str, "hyper-parameter grid as one more run axis, e.g. \"epsilon=0.05,0.1,0.2 tau=5,10\": the "
                        "Cartesian product of the listed values of learner parameters (those with a flag of their "
                        "own below); groups separated by ';' are concatenated (\"boot_weight=1; gamma_clock=1\": "
                        "two points); runs = seeds × points × strategies"),
    "batch": (1, int, "interactions per run per loop step, proposed from one learning-progress snapshot and "
                      "simulated together (wider physics); 1 is the thesis's exact one-at-a-time loop; must divide "
                      "--chunk and --hand-interval"),
    "checkpoint_every": (250, int, "write an orbax checkpoint every N loop steps into OUT/checkpoints (keeps the "
                                   "last 2); 0: none"),
}
# One flag per traced learner parameter, generated from LearnerParams' fields (so they cannot drift apart);
# None = the learner's default.  The help texts; a field without one still gets its flag.
PARAM_HELP = {
    "epsilon": "ε of the ε-greedy region choice (§6.3), in [0, 1]",
    "tau": "τ, the learning-progress time window in a region's own interactions (§6.3, eq. 6.1), ≥ 1 and "
           "τ + ω + 1 ≤ 64, the γ history's length",
    "omega": "ω, the learning-progress smoothing window (§6.3, eq. 6.1: ω + 1 values per mean), ≥ 0",
    "pos_tol": "position tolerance of a correct prediction (γ, §6.3), m, > 0",
    "tilt_tol": "tilt tolerance of a correct prediction (γ, §6.3), rad, > 0",
    "ridge": "ridge penalty of the regions' local linear forward models (§6.2.1), > 0",
    "split_threshold": "split a region when more interactions than this were sampled from it (§6.4); ≥ 2 · "
                       "--min-child and < 1024, a region's capacity",
    "min_child": "interactions each child of a split must own (degenerate-child guard), ≥ 1",
    # the readings of what §6.2–§6.4 leave open (docs/design/learner.md, "Open readings", A–D; "What γ is")
    "boot_weight": "reading A, in [0, 1]: the weight of the bootstrap interactions in a region's forward model "
                   "and its split scoring; 1: fitted on them, 0: on the loop's own interactions only, between: a "
                   "weak prior that the loop's interactions outweigh",
    "gamma_clock": "reading B, 0 or 1: the clock of a region's γ history; 0: one entry per visit of the region, "
                   "1: one per interaction of the run, a region not visited repeating its last value",
    "lp_partial": "reading C, 0 or 1: the LP of a region whose γ history is shorter than τ + ω + 1; 0: LP = 0, "
                  "1: both means over the entries that exist",
    "sampling": "reading D, 0 or 1: how an action is drawn from a region; 0: uniform actions whose latent image "
                "falls in its box, 1: the candidate nearest a latent point uniform in the box",
    "gamma_estimator": "0, 1 or 2: what one γ value is; 0: the executed interaction's prediction, correct or not; "
                       "1: the region's model re-scored on every interaction the region explored; 2: that model "
                       "scored on the held-out interactions in the region, an oracle the robot could not have",
    "lp_abs": "0 or 1: the region chosen by the signed LP of eq. 6.1 (0) or by |LP|, IAC's interest (1)",
}


# What the learner's None defaults become (LearnerParams.resolve).
NONE_DEFAULTS = {"pos_tol": "the task's unit, for the robot the object radius (lppa_jax.worlds.robot.effect.object_units)",
                 "tilt_tol": "the task's unit, for the robot the tilt moving the object by a radius",
                 "min_child": "10 per parameter of the local linear fit, for the robot 10 · (6 + 1) = 70",
                 "split_threshold": "4 · min_child, for the robot 280"}


def _param_options() -> dict[str, tuple]:
    out = {}
    for f in dataclasses.fields(LearnerParams):
        if f.name == "strategy":        # set by --strategies
            continue
        integer = f.name in INTEGER_PARAMS
        shown = NONE_DEFAULTS.get(f.name, f.default)
        text = PARAM_HELP.get(f.name, f"learner parameter {f.name} (lppa_jax.learner.LearnerParams)")
        out[f.name] = (None, int if integer else float, f"{text} (default: the learner's, {shown})")
    return out


PARAM_OPTIONS = _param_options()
OPTIONS.update(PARAM_OPTIONS)

# One flag per parameter of each peer strategy, generated from RiacParams' and AlpGmmParams'
# fields: --riac-window, --alpgmm-fit-window, …  option name → (peer, field).  The papers' values are the
# defaults (docs/design/peers.md, "Parameters").
PEER_HELP = {
    "riac_window": "R-IAC ζ: last scored interactions per region in its interest (≤ --riac-history)",
    "riac_history": "R-IAC: scored interactions kept per region node, the buffer its interest reads and its "
                    "split rule counts (≥ 3; > --riac-max-region-size under --riac-split-rule riac)",
    "riac_p_random": "R-IAC: share of uniformly random actions (its mode 2)",
    "riac_p_near_error": "R-IAC: share of actions near a chosen region's worst-predicted interaction (mode 3)",
    "riac_near_spread": "R-IAC: half-width of the box around that interaction, latent units (mode 3)",
    "riac_max_region_size": "R-IAC's split rule: a leaf whose history holds more interactions than this, inherited "
                            "ones counted, splits (< --riac-history)",
    "riac_min_region_size": "R-IAC's split rule: fewest history interactions of each child of a cut",
    "riac_min_range_ratio": "R-IAC's split rule: narrowest child box of a cut, as a share of the initial regions' "
                            "latent range in each dimension",
    "riac_discard_ratio": "R-IAC's split rule: when no cut is admissible the leaf forgets its oldest "
                          "max_region_size · this interactions",
    "riac_split_rule": "riac (R-IAC's own: the four options above) or lppa (LPPA's trigger --split-threshold and "
                       "smallest child --min-child; no range rule, nothing forgotten)",
    "alpgmm_random_share": "ALP-GMM: share of uniformly random actions",
    "alpgmm_reg_covar": "ALP-GMM: added to the mixture's covariance diagonals",
    "alpgmm_fit_window": "ALP-GMM N: refit the mixture every N interactions on the last N",
    "alpgmm_k_min": "ALP-GMM: fewest mixture components tried",
    "alpgmm_k_max": "ALP-GMM: most components tried (ours by a stated rule, not the paper's 10: at most N / 2 free "
                    "parameters on its N points; docs/design/peers.md, 'Like for like')",
    "alpgmm_criterion": "ALP-GMM: information criterion picking k (aic or bic)",
    "alpgmm_em_iters": "ALP-GMM: EM iterations per fit",
}


OUR_PEER_DEFAULTS = {"alpgmm_k_max"}      # peer defaults that are not the papers' (their help says the rule)


def _peer_options() -> dict[str, tuple]:
    options = {}
    for name, (peer, field) in PEER_FIELDS.items():
        cls = build.PEER_PARAMS[peer]
        default = {f.name: f.default for f in dataclasses.fields(cls)}[field]
        typ = str if isinstance(default, str) else \
            int if isinstance(default, (int, np.integer)) and not isinstance(default, bool) else float
        text = PEER_HELP.get(name, f"{peer} parameter {field} ({cls.__name__})")
        source = "ours, by that rule" if name in OUR_PEER_DEFAULTS else "the paper's"
        options[name] = (None, typ, f"{text} (default: {source}, {default})")
    return options


PEER_OPTIONS = _peer_options()
OPTIONS.update(PEER_OPTIONS)
ROBOT_WORLDS = tuple(WORLDS)
CHOICES = {"world": ROBOT_WORLDS + PURE_WORLDS, "backend": ("auto", "mjx", "mujoco"), "hand_models": ("family", "leaf"),
           "alpgmm_criterion": ("aic", "bic"), "riac_split_rule": ("riac", "lppa")}


# The groups of --help: (title, what they have in common, option names).  A learner parameter's flag is in
# the learner's group and a peer's in the peers' group without being listed; any other option not listed is
# in "what to run".
HELP_GROUPS = [
    ("what to run", None, ("config", "seeds", "interactions", "bootstrap", "strategies", "test", "chunk", "seed",
                           "grid")),
    ("the learner's parameters and readings", "LPPA's hyper-parameters (thesis §6.3–§6.4) and the readings of "
     "what the text leaves open (docs/design/learner.md, 'Open readings'); each also a --grid axis", ()),
    ("peer strategies", "R-IAC's and ALP-GMM's parameters (docs/design/peers.md); for --strategies riac / alpgmm "
     "only", ()),
    ("world", None, ("world", "backend")),
    ("hand models", "the hand LSTMs of Fig. 9.1 (§8.3)", ("hand_interval", "hand_models", "hand_steps",
                                                          "hand_hidden", "hand_warm_steps")),
    ("output and resume", None, ("out", "resume", "checkpoint_every", "no_figures")),
    ("performance", "how much is simulated per loop step", ("batch",)),
]


class UsageError(ValueError):
    """A bad input: printed as one line, exit status 2."""


def parse_grid(text: str | None) -> tuple:
    """``lppa_jax.driver.build.parse_grid`` with its refusal as a usage error in this command's words."""
    try:
        return build.parse_grid(text)
    except ValueError as err:
        raise UsageError("--" + str(err)) from None


def flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def build_parser(defaults: bool = True) -> argparse.ArgumentParser:
    """The parser; ``defaults=False`` leaves unset options out of the namespace (to see what was given)."""
    p = _Parser(
        prog="python -m experiments.sweep",
        description="Run LPPA and its comparison strategies (thesis §8.2) for several seeds, vmapped together: "
                    "bootstrap (§8.1), developmental loop (§6.2–6.4), generalisation error (Fig. 8.8), hand "
                    "LSTMs (Fig. 9.1). Precedence: defaults < --config FILE < flags.",
        epilog="Outputs in OUT: config.json, summary.json, runs.npz, evidence.npz, verdicts.json, figures/*.png "
               "and report.md (these two not with --no-figures), checkpoints/. A killed sweep continues with "
               "--resume OUT, with the same results as an uninterrupted run.",
    )
    groups = {title: p.add_argument_group(title, text) for title, text, _ in HELP_GROUPS}
    group_of = {name: title for title, _, names in HELP_GROUPS for name in names}
    group_of.update({name: "the learner's parameters and readings" for name in PARAM_OPTIONS})
    group_of.update({name: "peer strategies" for name in PEER_OPTIONS})
    groups["what to run"].add_argument(
        "--config", metavar="FILE", default=argparse.SUPPRESS if not defaults else None,
        help="JSON object of option values (keys as below, with _ or -); flags given on the command line override "
             "them (default: none)")
    groups["output and resume"].add_argument(
        "--resume", metavar="DIR", default=argparse.SUPPRESS if not defaults else None,
        help="continue the killed sweep in DIR from its newest usable checkpoint, with the configuration of "
             "DIR/config.json; other flags may be given only if they agree with it (default: none)")
    for name, (default, typ, text) in OPTIONS.items():
        group = groups[group_of.get(name, "what to run")]
        kw = {"type": typ, "help": text if default is None else f"{text} (default: {default})"}
        if name in CHOICES:
            kw["choices"] = CHOICES[name]
        kw["default"] = default if defaults else argparse.SUPPRESS
        group.add_argument(flag(name), dest=name, **kw)
        for old in (old for old, new in formats.RENAMED.items() if new == name):   # its former name: read, not shown
            group.add_argument(flag(old), dest=name, type=typ, default=argparse.SUPPRESS, help=argparse.SUPPRESS)
    groups["output and resume"].add_argument(
        "--no-figures", action="store_true", default=False if defaults else argparse.SUPPRESS,
        help="do not draw OUT/figures/*.png and OUT/report.md at the end (redraw any time with python -m "
             "experiments.plot OUT)")
    p.add_argument("--force", action="store_true", default=False if defaults else argparse.SUPPRESS,
                   help="start afresh in an --out that holds a sweep's checkpoints or files: they are deleted "
                        "first (checkpoints/, config.json, summary.json, runs.npz, evidence.npz, verdicts.json, "
                        "report.md, figures/*.png; nothing else); without it such an --out is refused")
    return p


def _check_type(name: str, value, where: str):
    default, typ, _ = OPTIONS[name]
    if value is None and default is None:
        return None
    if name == "strategies" and isinstance(value, list) and all(isinstance(v, str) for v in value):
        return ",".join(value)
    if typ is int and (not isinstance(value, int) or isinstance(value, bool)):
        raise UsageError(f"{where}: {name} must be an integer (got {json.dumps(value)})")
    if typ is float:
        if not isinstance(value, (int, float)) or isinstance(value, bool):
            raise UsageError(f"{where}: {name} must be a number (got {json.dumps(value)})")
        value = float(value)
    if typ is str and not isinstance(value, str):
        raise UsageError(f"{where}: {name} must be a string (got {json.dumps(value)})")
    if name in CHOICES and value not in CHOICES[name]:
        raise UsageError(f"{where}: {name} must be one of {', '.join(CHOICES[name])} (got {value!r})")
    return value


def load_config_file(path: str) -> dict:
    """Option values from a JSON object (unknown keys, wrong types and bad choices are errors)."""
    if not os.path.isfile(path):
        raise UsageError(f"--config {path}: no such file")
    try:
        with open(path) as f:
            data = json.load(f)
    except (OSError, ValueError) as err:
        raise UsageError(f"--config {path}: not valid JSON ({str(err).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise UsageError(f"--config {path}: must hold a JSON object of option values")
    out = {}
    for key, value in data.items():
        name = formats.current_name(key.replace("-", "_"))
        if name not in OPTIONS:
            raise UsageError(f"--config {path}: unknown key {key!r} (known: {', '.join(OPTIONS)})")
        out[name] = _check_type(name, value, f"--config {path}")
    return out


# A configuration field, as a ``ConfigError`` names it, → this command's option (fields not here keep their
# names: they have no flag).
FIELD_OPTIONS = {
    "n_seeds": "seeds", "n_interactions": "interactions", "n_bootstrap": "bootstrap", "n_test": "test",
    "strategies": "strategies", "chunk": "chunk", "seed": "seed", "batch": "batch", "grid": "grid",
    "hand_models": "hand_models", "checkpoint_every": "checkpoint_every",
    "hand.retrain_interval": "hand_interval", "hand.steps": "hand_steps", "hand.hidden_size": "hand_hidden",
    "hand.warm_steps": "hand_warm_steps", "HandModelConfig.warm_steps": "hand_warm_steps",
    "HandModelConfig.retrain_interval": "hand_interval", "HandModelConfig.steps": "hand_steps",
    "HandModelConfig.hidden_size": "hand_hidden",
    **{name: name for name in PARAM_OPTIONS},
    **{f"{peer} params: {field}": name for name, (peer, field) in PEER_FIELDS.items()},
}


def flag_words(err: ValueError) -> str:
    """A validation error in this command's words: each field a ``ConfigError`` names that has a flag becomes
    the flag (``n_interactions=100`` → ``--interactions 100``, a bare ``min_child`` → ``--min-child``); a grid
    point's own fields keep their names; any other error is its message."""
    if not isinstance(err, ConfigError):
        return str(err)

    def name(field, value):
        if field not in FIELD_OPTIONS:
            return ConfigError.plain(field, value)
        return flag(FIELD_OPTIONS[field]) + ("" if value is ConfigError.BARE else f" {value}")

    return err.render(name)


def validate(args) -> list[str]:
    """Every value, before anything compiles: the command line's own rules, then ExperimentConfig.validate
    (with this machine's memory) in flag words; returns the strategy list."""
    if args.world in PURE_WORLDS and args.backend != "auto":
        raise UsageError(f"--backend {args.backend} applies to the robot worlds only (--world {args.world} is pure JAX)")
    if args.hand_interval < 0:
        raise UsageError(f"--hand-interval {args.hand_interval} must be ≥ 0 (0: no hand models)")
    if args.hand_warm_steps < 0:
        raise UsageError(f"--hand-warm-steps {args.hand_warm_steps} must be ≥ 0 (0: cold retraining)")
    strategies = list(build.strategies_of(args))
    for name, (peer, _) in PEER_FIELDS.items():
        if getattr(args, name, None) is not None and peer not in strategies:
            raise UsageError(f"{flag(name)} {getattr(args, name)} applies to --strategies {peer} only, which this "
                             f"sweep does not run")
    for name in sorted({name for point in parse_grid(args.grid) for name, _ in point}):
        if getattr(args, name, None) is not None:
            raise UsageError(f"{flag(name)} {getattr(args, name)} and --grid both set {name}; give it in one place")
    try:
        check_memory(experiment_config(args, strategies).validate(), machine_memory())
    except ValueError as err:
        raise UsageError(flag_words(err)) from None
    return strategies


def schedule_notes(args) -> list[str]:
    """One line for each of --chunk and --hand-interval that is longer than the loop: accepted (the loop's
    start and end are always evaluation and retraining points), and said, since it leaves only those two."""
    loop = args.interactions - args.bootstrap
    span = f"the loop's {loop} steps (t = {args.bootstrap} … {args.interactions})"
    ends = f"t = {args.bootstrap} and t = {args.interactions} only"
    notes = []
    if args.chunk > loop:
        notes.append(f"note: --chunk {args.chunk} is longer than {span}; accepted, as the loop's start and end "
                     f"are always evaluated: the test error is evaluated at {ends}")
    if args.hand_interval > loop:
        notes.append(f"note: --hand-interval {args.hand_interval} is longer than {span}; accepted, as the loop's "
                     f"start and end are always retraining points: the hand models are trained at {ends}")
    return notes


def resolve_args(argv: list[str] | None) -> tuple[argparse.Namespace, str | None]:
    """(arguments, resume dir): defaults < config file < explicit flags; --resume reads DIR/config.json."""
    given = vars(build_parser(defaults=False).parse_args(argv))
    resume = given.pop("resume", None)
    # --no-figures is a choice of this invocation, not of the sweep's configuration: never stored, never
    # compared on --resume (a resumed sweep draws its figures unless told not to, like a fresh one).
    no_figures = given.pop("no_figures", False)
    force = given.pop("force", False)       # likewise: what this invocation may delete
    config_file = given.pop("config", None)
    values = {name: spec[0] for name, spec in OPTIONS.items()}
    if resume is not None:
        if config_file is not None:
            raise UsageError("--config cannot be combined with --resume (the sweep keeps its own configuration)")
        if force:
            raise UsageError(f"--force starts a sweep afresh and --resume continues one; give one of them "
                             f"(to start {resume} afresh: its command with --force)")
        path = os.path.join(resume, "config.json")
        if not os.path.isdir(resume):
            raise UsageError(f"--resume {resume}: no such directory")
        if not os.path.isfile(path):
            raise UsageError(f"--resume {resume}: no config.json there (not a sweep output directory)")
        try:
            whole = formats.read_config(path)
        except ValueError as err:                              # not JSON, or not a JSON object: says which
            raise UsageError(f"--resume {resume}: {err}") from None
        except (OSError, KeyError, TypeError):                 # unreadable, or a migration that cannot read it
            whole = None
        stored = whole.get("args") if isinstance(whole, dict) else None
        if not isinstance(stored, dict):
            raise UsageError(f"--resume {resume}: config.json has no readable 'args' entry")
        for key, value in stored.items():
            if key not in OPTIONS:
                raise UsageError(f"--resume {resume}: config.json has unknown option {key!r}")
            values[key] = _check_type(key, value, f"--resume {path}")
        for key, value in given.items():
            want = os.path.abspath(resume) if key == "out" else values[key]
            have = os.path.abspath(value) if key == "out" else value
            if have != want:
                shown = values[key]
                if shown is None and key in PARAM_OPTIONS and isinstance(whole.get("params"), dict):
                    shown = whole["params"].get(key)     # a learner parameter left at its default: the value used
                raise UsageError(f"{flag(key)} {value} disagrees with {path} ({key} = {shown}); a resumed sweep "
                                 f"keeps its configuration")
        values["out"] = resume
    else:
        if config_file is not None:
            values.update(load_config_file(config_file))
        values.update(given)
    return argparse.Namespace(**values, no_figures=no_figures, force=force), resume


