"""The sweep's option table and its grammar: every flag of ``python -m experiments.sweep`` with its default,
type and help, the ``--grid`` parser (``parse_grid``) and ``UsageError`` (a bad input: one line, exit status 2),
the table generated where it can be from the dataclasses it fills (``LearnerParams``, ``RiacParams``, ``AlpGmmParams``),
so that flags and fields cannot drift apart.  Not a command: the sweep's parser, its config file and
``--resume`` read it, and so do the commands that share the sweep's flags (``gamma_check``) or read its
config.json (``compare``), without importing the sweep command."""
from __future__ import annotations

import dataclasses

import numpy as np

from lppa_jax.learner import LearnerParams
from lppa_jax.names import PURE_WORLDS, THESIS_STRATEGIES
from lppa_jax.peers.alpgmm import AlpGmmParams
from lppa_jax.peers.riac import RiacParams
from lppa_jax.world.config import WORLDS

# name: (default, type, help).  The single table behind the parser, the config file and --resume.
OPTIONS: dict[str, tuple] = {
    "seeds": (10, int, "independent runs per strategy, each with its own bootstrap sample (§8.2: 10)"),
    "interactions": (3000, int, "interactions per run, bootstrap included (§8.2: t = 1 … 3000)"),
    "bootstrap": (500, int, "uniformly random bootstrap interactions per run (§8.1.1: 500)"),
    "strategies": (",".join(THESIS_STRATEGIES), str,
                   "comma-separated subset of lppa,random,variance (§8.2.2) and the peers riac (R-IAC, Baranes & "
                   "Oudeyer 2009) and alpgmm (ALP-GMM, Portelas et al. 2019; docs/design/peers.md), all vmapped "
                   "in one sweep; in a config file also a list"),
    "world": ("robot", str, "robot (UR10 + gripper simulation, §7; the reference world, calibrated to the thesis's "
                            "grasp : push), robot-literal (θ uniform as §7.2 draws it), robot-datasheet (datasheet "
                            "values, uncalibrated), robot-between (θ concentration 0.6, grasp share between "
                            "literal and robot), toy (analytic stand-in, pure JAX), or control (the positive "
                            "control: an analytic world with the effect structure the thesis reports, built so that "
                            "LPPA's narrative is the expected behaviour; pure JAX, a test world)"),
    "backend": ("auto", str, "physics engine of the robot world: mujoco (the C engine on host threads), "
                             "mjx (MJX, called from the host every loop step), mjx-fused (MJX inside the jitted loop: "
                             "plan, rollout and outcome in one program, no host round trip; docs/DESIGN.md), or auto "
                             "(by the batch width of each world call: on a CPU-only machine always the C engine; on a GPU "
                             "the C engine or host MJX by the calibrated crossover, resolved once and recorded in "
                             "config.json's 'engine'. auto never picks mjx-fused: it has not been measured against "
                             "them yet)"),
    "out": (None, str, "output directory (default: runs/sweep-<world>-<time>)"),
    "test": (1000, int, "held-out uniform interactions for the generalisation error (§8.2.2, Fig. 8.8)"),
    "chunk": (100, int, "steps between test-error evaluations, progress updates and family-share windows"),
    "seed": (0, int, "master random seed (≥ 0)"),
    "hand_interval": (250, int, "interactions between hand-LSTM retraining points (§8.3, Fig. 9.1); 0: no hand models"),
    "hand_models": ("family", str, "hand LSTM granularity (§6.2.2): family (one per push/grasp family; cheap on "
                                   "CPU) or leaf (one per region slot)"),
    "hand_steps": (600, int, "Adam steps per hand-LSTM (re)training (§8.3; our choice)"),
    "hand_hidden": (64, int, "hand-LSTM hidden size (§8.3; our choice)"),
    "hand_warm_steps": (300, int, "after the first retraining point, continue from the previous point's hand "
                                  "LSTMs for N Adam steps (at most --hand-steps; default 300, chosen by the rule "
                                  "of docs/design/hand_model.md, 'Warm start'); 0: every retraining from a fresh "
                                  "init (cold, the default before 2026-12-22)"),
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
    "epsilon": "ε of the ε-greedy region choice (§6.3)",
    "tau": "τ, the learning-progress time window in a region's own interactions (§6.3, eq. 6.1)",
    "omega": "ω, the learning-progress smoothing window (§6.3, eq. 6.1: ω + 1 values per mean)",
    "pos_tol": "position tolerance of a correct prediction (γ, §6.3), m",
    "rot_tol": "tilt tolerance of a correct prediction (γ, §6.3), rad",
    "ridge": "ridge penalty of the regions' local linear forward models (§6.2.1)",
    "split_threshold": "split a region when more interactions than this were sampled from it (§6.4)",
    "min_child": "interactions each child of a split must own (degenerate-child guard)",
}


def _param_options() -> dict[str, tuple]:
    out = {}
    for f in dataclasses.fields(LearnerParams):
        if f.name == "strategy":        # set by --strategies
            continue
        integer = isinstance(f.default, (int, np.integer)) and not isinstance(f.default, bool)
        shown = "set by the object size (lppa_jax.effects.object_units)" if f.default is None else f.default
        text = PARAM_HELP.get(f.name, f"learner parameter {f.name} (lppa_jax.learner.LearnerParams)")
        out[f.name] = (None, int if integer else float, f"{text} (default: the learner's, {shown})")
    return out


PARAM_OPTIONS = _param_options()
OPTIONS.update(PARAM_OPTIONS)

# One flag per parameter of each peer strategy, generated from RiacParams' and AlpGmmParams'
# fields: --riac-window, --alpgmm-fit-window, …  option name → (peer, field).  The papers' values are the
# defaults (docs/design/peers.md, "Parameters").
PEER_HELP = {
    "riac_window": "R-IAC ζ: last scored interactions per region in its interest (≤ 256, the node history)",
    "riac_p_random": "R-IAC: share of uniformly random actions (its mode 2)",
    "riac_p_near_error": "R-IAC: share of actions near a chosen region's worst-predicted interaction (mode 3)",
    "riac_near_spread": "R-IAC: half-width of the box around that interaction, latent units (mode 3)",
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


def _peer_options() -> tuple[dict[str, tuple], dict[str, tuple[str, str]]]:
    options, fields = {}, {}
    for peer, cls in (("riac", RiacParams), ("alpgmm", AlpGmmParams)):
        for f in dataclasses.fields(cls):
            name = f"{peer}_{f.name}"
            typ = str if isinstance(f.default, str) else \
                int if isinstance(f.default, (int, np.integer)) and not isinstance(f.default, bool) else float
            text = PEER_HELP.get(name, f"{peer} parameter {f.name} ({cls.__name__})")
            source = "ours, by that rule" if name in OUR_PEER_DEFAULTS else "the paper's"
            options[name] = (None, typ, f"{text} (default: {source}, {f.default})")
            fields[name] = (peer, f.name)
    return options, fields


PEER_OPTIONS, PEER_FIELDS = _peer_options()
OPTIONS.update(PEER_OPTIONS)
ROBOT_WORLDS = tuple(WORLDS)
CHOICES = {"world": ROBOT_WORLDS + PURE_WORLDS, "backend": ("auto", "mjx", "mjx-fused", "mujoco"), "hand_models": ("family", "leaf"),
           "alpgmm_criterion": ("aic", "bic")}


class UsageError(ValueError):
    """A bad input: printed as one line, exit status 2."""


GRID_INTS = tuple(name for name, spec in PARAM_OPTIONS.items() if spec[1] is int)
GRID_FLOATS = tuple(name for name, spec in PARAM_OPTIONS.items() if spec[1] is float)


def parse_grid(text: str | None) -> tuple:
    """"name=v1,v2 name2=w1" → the Cartesian product as ((("name", v1), ("name2", w1)), ...); groups
    separated by ';' are concatenated in order ("a=1; b=2,3" → three points); a point given twice is refused."""
    if not text:
        return ()
    points = []
    for group in text.split(";"):
        if not group.strip():
            raise UsageError(f"--grid: an empty group in {text!r} (groups are separated by ';')")
        points.extend(_grid_product(group))
    seen = set()
    for point in points:
        key = tuple(sorted(point))
        if key in seen:
            raise UsageError(f"--grid: the point {', '.join(f'{n}={v}' for n, v in point)} is given twice")
        seen.add(key)
    return tuple(points)


def _grid_product(text: str) -> list:
    import itertools

    axes = []
    for part in text.split():
        name, sep, values = part.partition("=")
        if not sep or not values:
            raise UsageError(f"--grid: {part!r} is not name=value[,value…]")
        if name not in GRID_INTS + GRID_FLOATS:
            raise UsageError(f"--grid: unknown parameter {name!r}; choose from {', '.join(GRID_INTS + GRID_FLOATS)}")
        if name in (a[0] for a in axes):
            raise UsageError(f"--grid: {name} given twice")
        try:
            vals = [int(v) if name in GRID_INTS else float(v) for v in values.split(",")]
        except ValueError:
            kind = "integers" if name in GRID_INTS else "numbers"
            raise UsageError(f"--grid: values of {name} must be {kind} (got {values!r})") from None
        axes.append((name, vals))
    return [tuple(zip([a[0] for a in axes], combo)) for combo in itertools.product(*[a[1] for a in axes])]
