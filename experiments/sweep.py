"""The whole thesis experiment (thesis §8.2): bootstrap + developmental loop, seeds × strategies.

    python -m experiments.sweep --seeds 10 [--interactions 3000] [--bootstrap 500]
        [--strategies lppa,random,variance[,riac,alpgmm]] [--world robot|robot-literal|robot-datasheet|robot-between|toy] [--backend auto|mjx|mjx-fused|mujoco] [--out DIR]
        [--hand-interval 250] [--hand-models family|leaf] [--checkpoint-every 250] [--batch 1] [--config FILE]
        [--epsilon 0.1] [--tau 5] [--omega 25] [--split-threshold 280] … (one flag per LearnerParams field)
    python -m experiments.sweep --resume DIR

Writes DIR/config.json (resolved configuration; its ``args`` entry is what ``--resume`` and ``--config``
read), DIR/summary.json (per-strategy curves and statistics), DIR/runs.npz (per-run arrays; see docs/design/learner.md) and
DIR/checkpoints/ (orbax, the last 2).  Every value is validated before anything is compiled or written
(``ExperimentConfig.validate`` holds the rules about the configuration, its field names rewritten to this
command's flags; the rules about the command line itself — world and backend, --out, --resume — are here);
an invalid one gives a one-line ``error: ...`` on stderr and exit status 2, and no output directory.
"""
from __future__ import annotations

# Offscreen rendering (Fig. 8.6) must pick its GL back end before mujoco is first imported.
from lppa_jax.gl import prefer_egl

prefer_egl()

import argparse
import dataclasses
import json
import os
import re
import sys
import tempfile
import time

import numpy as np

from experiments.cli import OneLineParser as _Parser  # errors: one line, exit status 2
from lppa_jax.learner import LearnerParams
from lppa_jax.peers.alpgmm import AlpGmmParams
from lppa_jax.peers.riac import RiacParams

from experiments.options import CHOICES, OPTIONS, PARAM_OPTIONS, PEER_FIELDS, PURE_WORLDS, UsageError, parse_grid



def _flag(name: str) -> str:
    return "--" + name.replace("_", "-")


def build_parser(defaults: bool = True) -> argparse.ArgumentParser:
    """The parser; ``defaults=False`` leaves unset options out of the namespace (to see what was given)."""
    p = _Parser(
        prog="python -m experiments.sweep",
        description="Run LPPA and its comparison strategies (thesis §8.2) for several seeds, vmapped together: "
                    "bootstrap (§8.1), developmental loop (§6.2–6.4), generalisation error (Fig. 8.8), hand "
                    "LSTMs (Fig. 9.1). Precedence: defaults < --config FILE < flags.",
        epilog="Outputs: OUT/config.json, summary.json, runs.npz, checkpoints/. A killed sweep continues with "
               "--resume OUT (same results as an uninterrupted run).",
    )
    p.add_argument("--config", metavar="FILE", default=argparse.SUPPRESS if not defaults else None,
                   help="JSON object of option values (keys as below, with _ or -); flags given on the command "
                        "line override them (default: none)")
    p.add_argument("--resume", metavar="DIR", default=argparse.SUPPRESS if not defaults else None,
                   help="continue the killed sweep in DIR from its newest usable checkpoint, with the configuration "
                        "of DIR/config.json; other flags may be given only if they agree with it (default: none)")
    for name, (default, typ, text) in OPTIONS.items():
        kw = {"type": typ, "help": text if default is None else f"{text} (default: {default})"}
        if name in CHOICES:
            kw["choices"] = CHOICES[name]
        kw["default"] = default if defaults else argparse.SUPPRESS
        p.add_argument(_flag(name), dest=name, **kw)
    p.add_argument("--no-figures", action="store_true", default=False if defaults else argparse.SUPPRESS,
                   help="do not draw OUT/figures/*.png and OUT/report.md at the end (redraw any time with "
                        "python -m experiments.plot OUT)")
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
        name = key.replace("-", "_")
        if name not in OPTIONS:
            raise UsageError(f"--config {path}: unknown key {key!r} (known: {', '.join(OPTIONS)})")
        out[name] = _check_type(name, value, f"--config {path}")
    return out


# ExperimentConfig field (as its ValueErrors name it, ``field=value``) → this command's option.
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
_FIELD_RE = re.compile(r"(?<![\w.\-])(" + "|".join(sorted(map(re.escape, FIELD_OPTIONS), key=len, reverse=True))
                       + r")(?![\w])(\s?=\s?)?")


def flag_message(message: str) -> str:
    """A validation message in this command's words: ``n_interactions=100`` → ``--interactions 100``; a bare
    field name is rewritten where it cannot be an English word (it has ``_`` or ``.``); a message about a
    grid point keeps the point's own names."""
    if message.startswith("grid"):
        return "--grid" + message[len("grid"):]

    def one(match):
        name, equals = match.group(1), match.group(2)
        if not equals and "_" not in name and "." not in name:
            return match.group(0)
        return _flag(FIELD_OPTIONS[name]) + (" " if equals else "")

    return _FIELD_RE.sub(one, message)


def machine_memory() -> int | None:
    """Bytes of memory this process may use: the physical memory, or a smaller cgroup limit (None: unknown)."""
    sizes = []
    try:
        sizes.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            sizes.append(int(f.read().strip()))
    except (OSError, ValueError):   # no cgroup v2 limit ("max") or not Linux
        pass
    return min(sizes) if sizes else None


def validate(args) -> list[str]:
    """Every value, before anything compiles: the command line's own rules, then ExperimentConfig.validate
    (with this machine's memory) in flag words; returns the strategy list."""
    if args.world in PURE_WORLDS and args.backend != "auto":
        raise UsageError(f"--backend {args.backend} applies to the robot worlds only (--world {args.world} is pure JAX)")
    if args.hand_interval < 0:
        raise UsageError(f"--hand-interval {args.hand_interval} must be ≥ 0 (0: no hand models)")
    if args.hand_warm_steps < 0:
        raise UsageError(f"--hand-warm-steps {args.hand_warm_steps} must be ≥ 0 (0: cold retraining)")
    strategies = [s.strip() for s in args.strategies.split(",") if s.strip()]
    for name, (peer, _) in PEER_FIELDS.items():
        if getattr(args, name, None) is not None and peer not in strategies:
            raise UsageError(f"{_flag(name)} {getattr(args, name)} applies to --strategies {peer} only, which this "
                             f"sweep does not run")
    for name in sorted({name for point in parse_grid(args.grid) for name, _ in point}):
        if getattr(args, name, None) is not None:
            raise UsageError(f"{_flag(name)} {getattr(args, name)} and --grid both set {name}; give it in one place")
    try:
        make_config(args, strategies).validate(memory_bytes=machine_memory())
    except ValueError as err:
        raise UsageError(flag_message(str(err))) from None
    return strategies


def check_out(out: str) -> None:
    """``out`` can be created (or is a directory) and written, checked by creating and removing an empty
    directory in it or in its nearest existing parent (leaves nothing behind)."""
    if not out:
        raise UsageError("--out must name a directory (got an empty path)")
    if os.path.exists(out) and not os.path.isdir(out):
        raise UsageError(f"--out {out} exists and is not a directory")
    probe = os.path.abspath(out)
    while not os.path.exists(probe) and os.path.dirname(probe) != probe:
        probe = os.path.dirname(probe)
    if not os.path.isdir(probe):
        raise UsageError(f"--out {out}: {probe} is not a directory")
    try:
        os.rmdir(tempfile.mkdtemp(prefix=".sweep-write-check-", dir=probe))
    except OSError as err:
        raise UsageError(f"--out {out}: cannot create or write a directory in {probe} ({err.strerror})") from None


def check_resume(resume: str, cfg) -> None:
    """``resume``'s checkpoint directory holds a checkpoint, written by ``cfg`` (its config digest)."""
    from lppa_jax.checkpoint import CheckpointStore
    from lppa_jax.driver.codec import config_digest

    ckpt_dir = os.path.join(resume, "checkpoints")
    store = CheckpointStore(ckpt_dir) if os.path.isdir(ckpt_dir) else None
    steps = store.steps() if store is not None else []
    if not steps:
        raise UsageError(f"--resume {resume}: no checkpoint in {ckpt_dir} (killed before the first one?); "
                         f"start the sweep again without --resume")
    import orbax.checkpoint as ocp

    digests = set()
    for step in steps:
        try:
            meta = store.manager.restore(step, args=ocp.args.Composite(meta=ocp.args.JsonRestore()))["meta"]
            digests.add(dict(meta).get("config"))
        except Exception:  # noqa: BLE001 - a damaged step: run_experiment reports it and falls back
            digests.add(None)
    store.close()
    if None not in digests and config_digest(cfg) not in digests:
        raise UsageError(f"--resume {resume}: its checkpoints were written by another configuration than "
                         f"{os.path.join(resume, 'config.json')} holds (edited or copied from another sweep?)")


def resolve_args(argv: list[str] | None) -> tuple[argparse.Namespace, str | None]:
    """(arguments, resume dir): defaults < config file < explicit flags; --resume reads DIR/config.json."""
    given = vars(build_parser(defaults=False).parse_args(argv))
    resume = given.pop("resume", None)
    # --no-figures is a choice of this invocation, not of the sweep's configuration: never stored, never
    # compared on --resume (a resumed sweep draws its figures unless told not to, like a fresh one).
    no_figures = given.pop("no_figures", False)
    config_file = given.pop("config", None)
    values = {name: spec[0] for name, spec in OPTIONS.items()}
    if resume is not None:
        if config_file is not None:
            raise UsageError("--config cannot be combined with --resume (the sweep keeps its own configuration)")
        path = os.path.join(resume, "config.json")
        if not os.path.isdir(resume):
            raise UsageError(f"--resume {resume}: no such directory")
        if not os.path.isfile(path):
            raise UsageError(f"--resume {resume}: no config.json there (not a sweep output directory)")
        try:
            with open(path) as f:
                whole = json.load(f)
            stored = whole["args"]
        except (OSError, ValueError, KeyError, TypeError):
            raise UsageError(f"--resume {resume}: config.json has no readable 'args' entry") from None
        for key, value in stored.items():
            if key == "no_figures":        # stored by versions before 2026-12-17, which then refused to resume
                continue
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
                raise UsageError(f"{_flag(key)} {value} disagrees with {path} ({key} = {shown}); a resumed sweep "
                                 f"keeps its configuration")
        values["out"] = resume
    else:
        if config_file is not None:
            values.update(load_config_file(config_file))
        values.update(given)
    return argparse.Namespace(**values, no_figures=no_figures), resume


def make_config(args, strategies):
    import dataclasses

    from lppa_jax import experiment
    from lppa_jax.hand_model import HandModelConfig
    from lppa_jax.learner import LearnerConfig
    from lppa_jax.control_world import CONTROL_DEFAULT
    from lppa_jax.toy_world import TOY_DEFAULT
    from lppa_jax.world import WORLDS

    given = {name: getattr(args, name, None) for name in PARAM_OPTIONS}
    params = LearnerParams(**{name: value for name, value in given.items() if value is not None})
    pure = {"toy": TOY_DEFAULT.world, "control": CONTROL_DEFAULT.world}
    world = pure[args.world] if args.world in pure else WORLDS[args.world]   # the action distribution
    hand = None
    if args.hand_interval > 0:
        warm = args.hand_warm_steps > 0
        hand = dataclasses.replace(HandModelConfig(), retrain_interval=args.hand_interval, steps=args.hand_steps,
                                   hidden_size=args.hand_hidden, warm_start=warm,
                                   warm_steps=min(args.hand_warm_steps, args.hand_steps) if warm else None)
    peer = {"riac": {}, "alpgmm": {}}
    for name, (which, field) in PEER_FIELDS.items():
        if getattr(args, name, None) is not None:
            peer[which][field] = getattr(args, name)
    return experiment.ExperimentConfig(
        riac=RiacParams(**peer["riac"]), alpgmm=AlpGmmParams(**peer["alpgmm"]),
        n_seeds=args.seeds, strategies=tuple(strategies), n_interactions=args.interactions,
        n_bootstrap=args.bootstrap, n_test=args.test, chunk=args.chunk, seed=args.seed, params=params,
        hand=hand, hand_models=args.hand_models, checkpoint_every=args.checkpoint_every, grid=parse_grid(args.grid),
        batch=args.batch, learner=LearnerConfig(world=world),
    )


def make_world(args, cfg=None, engine: dict | None = None):
    """(world for experiment.run_experiment, device description, engine record).

    The engine record says every engine choice the world makes, for config.json: ``backend`` (the flag's
    value, or the world's own for toy / control), ``engine`` (what runs: for ``auto`` on the robot, MJX from
    batch width ``mjx_from_width`` on, None for never, the C engine below) and ``plans_on`` (the platform of
    the IK plans).  ``engine``: a resumed sweep's record, whose choices are kept instead of asking the
    machine again (its calibration file may have changed since).

    ``--backend mjx-fused``: the robot world as a pure JAX world (``lppa_jax.world.fused``) built for the
    loop's width, R·K interactions per call (``cfg``; 1 without one), so the pure driver scans over it."""
    import jax

    from lppa_jax import control_world, experiment, toy_world

    device = f"{jax.devices()[0].platform}:{jax.devices()[0].device_kind}"
    platform = jax.default_backend()
    if args.world == "toy":
        return experiment.JaxWorld(toy_world.execute), device, {"backend": "toy (pure JAX)", "engine": "jax",
                                                                "plans_on": None}
    if args.world == "control":
        return experiment.JaxWorld(control_world.execute), device, {"backend": "control (pure JAX)",
                                                                    "engine": "jax", "plans_on": None}
    try:
        from lppa_jax.world import WORLDS, execute  # the robot world (written separately)
    except ImportError as err:
        raise RuntimeError(f"--world {args.world} is not available ({err}); use --world toy") from None
    from lppa_jax.world import auto_mjx_from

    backend, config = args.backend, WORLDS[args.world]
    if backend == "mjx-fused":
        from lppa_jax.world.fused import default_impl, robot_world

        impl = default_impl()
        world = robot_world(config, 1 if cfg is None else cfg.n_runs * cfg.batch, impl)
        return world, device, {"backend": f"mjx-fused ({impl or 'jax'})", "engine": f"mjx ({impl or 'jax'})",
                               "plans_on": platform}
    if backend == "auto":
        mjx_from = engine["engine"]["mjx_from_width"] if engine and isinstance(engine.get("engine"), dict) \
            else auto_mjx_from()
        record = {"backend": "auto", "engine": {"mjx_from_width": mjx_from, "below": "mujoco"}, "plans_on": platform}
    else:
        mjx_from, record = None, {"backend": backend, "engine": backend, "plans_on": platform}
    return (lambda actions: execute(actions, backend=backend, config=config, mjx_from=mjx_from)), device, record


def mjx_on_cpu_note(backend: str, device: str) -> str | None:
    """The line a robot sweep prints when it runs MJX on a CPU, where the C engine is the fast engine."""
    if backend.startswith("mjx") and device.startswith("cpu"):
        return ("note: MJX on a CPU runs ≈ 25× slower than the C engine (--backend mujoco, or auto). If you want "
                "MJX here, XLA_FLAGS=--xla_backend_optimization_level=2 ran it ≈ 7× faster than XLA's default on a "
                "2-core CPU (docs/PERFORMANCE.md, \"MJX on a CPU\")")
    return None


def _fmt(x, spec=".3f"):
    return "n/a" if x is None else format(x, spec)


def headline_table(summary: dict) -> str:
    """Per strategy: final test error mean ± std, leaf regions, grasp share in the last window, hand error."""
    import numpy as np

    rows = [("strategy", "test error (final)", "leaves", "grasp share (last)", "hand err grasp/push (cm)")]
    for name, s in summary["strategies"].items():
        te = s["test_error"]
        he = s["hand_error"]
        hand = "off" if not he["t"] else (
            f"{_fmt(None if he['grasp'][-1] is None else 100 * he['grasp'][-1], '.2f')} / "
            f"{_fmt(None if he['push'][-1] is None else 100 * he['push'][-1], '.2f')}")
        rows.append((name, f"{te['mean'][-1]:.3f} ± {te['std'][-1]:.3f}",
                     f"{np.mean(s['counts']['leaves']):.1f}",
                     f"{s['family_share']['grasp'][-1]:.2f} ± {s['family_share']['grasp_std'][-1]:.2f}", hand))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    b = summary["bootstrap"]
    lines.append(f"bootstrap (mean over seeds): grasp {b['grasp_fraction']:.3f}  push {b['push_fraction']:.3f}  "
                 f"miss {b['miss_fraction']:.3f}  invalid {b['invalid_fraction']:.3f}   "
                 f"(test error in scaled units: 1 = the object radius and its rim tilt, the default tolerance)")
    return "\n".join(lines)


class Interrupted(Exception):
    """SIGINT or SIGTERM during a sweep (``signum``)."""

    def __init__(self, signum: int):
        super().__init__(signum)
        self.signum = signum


_STOPPED: list[int] = []   # signals received: an exception raised inside a callback (a GC hook) is swallowed,
                           # so the sweep also checks this at every chunk boundary


def _interrupt(signum, frame):
    _STOPPED.append(signum)
    raise Interrupted(signum)


def _check_stopped() -> None:
    if _STOPPED:
        raise Interrupted(_STOPPED[0])


def interrupted_line(out: str | None, signum: int, checkpoint_every: int | None) -> str:
    """The one line a stopped sweep prints: where its newest checkpoint is and how to continue it."""
    import signal

    name = signal.Signals(signum).name
    ckpt = None if out is None else os.path.join(out, "checkpoints")
    steps = sorted(int(n) for n in os.listdir(ckpt) if n.isdigit()) if ckpt and os.path.isdir(ckpt) else []
    if steps:
        return (f"stopped by {name}; the newest checkpoint is {os.path.join(ckpt, str(steps[-1]))} (t = {steps[-1]}): "
                f"continue with python -m experiments.sweep --resume {out}")
    every = f" (one is written every {checkpoint_every} loop steps)" if checkpoint_every else ""
    return f"stopped by {name} before the first checkpoint{every}; nothing to resume: run the command again"


def runs_label(cfg) -> str:
    """What the runs of a sweep are, in the user's words: "9 runs (3 strategies × 3 seeds)"."""
    parts = [f"{len(cfg.strategies)} strateg{'y' if len(cfg.strategies) == 1 else 'ies'}",
             f"{cfg.n_seeds} seed{'s' * (cfg.n_seeds != 1)}"]
    if len(cfg.points) > 1:
        parts.append(f"{len(cfg.points)} grid points")
    return f"{cfg.n_runs} run{'s' * (cfg.n_runs != 1)} ({' × '.join(parts)})"


class ProgressBar:
    """The sweep's ``progress(steps)`` callback on a tqdm bar that counts each run's interactions t (all runs
    advance in lockstep), from the bootstrap's end to ``--interactions``; its note says what is happening
    while nothing moves ("compiling the loop …" until the first chunk is done) and then the rate over all
    runs."""

    def __init__(self, bar, cfg):
        self.bar, self.cfg, self.calls, self.since = bar, cfg, 0, None

    def __call__(self, steps: int) -> None:
        _check_stopped()
        t = self.cfg.n_bootstrap + steps
        now = time.perf_counter()
        if self.calls == 0:             # where the loop starts (the bootstrap's end, or the resumed t)
            self.bar.n = self.bar.initial = t
            self.bar.set_postfix_str("compiling the loop …" if t < self.cfg.n_interactions else "done")
        else:
            self.bar.update(t - self.bar.n)
            if self.since is None:      # the first chunk, compile included: the rate is measured from here
                self.bar.set_postfix_str("compiled; measuring the rate …", refresh=False)
                self.since = (steps, now)
            else:                       # mean since the first chunk, boundaries (test error, hand models) included
                rate = self.cfg.n_runs * (steps - self.since[0]) / max(now - self.since[1], 1e-9)
                self.bar.set_postfix_str(f"{rate:,.0f} interactions/s over all runs", refresh=False)
        self.bar.refresh()
        self.calls += 1


def main(argv: list[str] | None = None) -> int:
    """The sweep command: 0 done, 2 bad input, 130 / 143 stopped by SIGINT / SIGTERM (one line, no traceback;
    a sweep stopped after its first checkpoint continues with --resume)."""
    import signal

    where: dict = {}
    handlers = {}
    _STOPPED.clear()
    if threading_main():
        handlers = {s: signal.signal(s, _interrupt) for s in (signal.SIGINT, signal.SIGTERM)}
    try:
        return _main(argv, where)
    except Exception as err:        # a stop raised inside an import or a C extension arrives wrapped in
        if not (_STOPPED or isinstance(err, Interrupted)):      # its error (ImportError "initialization
            raise                                               # failed"): once a signal came, it is the stop
        signum = err.signum if isinstance(err, Interrupted) else _STOPPED[0]
        return _stopped(where, signum)
    except KeyboardInterrupt:
        return _stopped(where, signal.SIGINT)
    finally:
        for s, h in handlers.items():
            signal.signal(s, h)


def _stopped(where: dict, signum: int) -> int:
    if where.get("bar") is not None:
        where["bar"].close()
    print(interrupted_line(where.get("out"), signum, where.get("checkpoint_every")), file=sys.stderr)
    return 128 + int(signum)


def threading_main() -> bool:
    import threading
    return threading.current_thread() is threading.main_thread()


def _main(argv: list[str] | None, where: dict) -> int:
    try:
        args, resume = resolve_args(argv)
        strategies = validate(args)
        cfg = make_config(args, strategies)
        if resume is not None:
            check_resume(resume, cfg)
            out = resume
        else:
            out = args.out if args.out is not None else \
                os.path.join("runs", f"sweep-{args.world}-{time.strftime('%Y%m%d-%H%M%S')}")
            if os.path.isdir(os.path.join(out, "checkpoints")) and os.listdir(os.path.join(out, "checkpoints")):
                raise UsageError(f"--out {out} already holds checkpoints; continue it with --resume {out} "
                                 f"or choose another --out")
            check_out(out)
        stored = None
        if resume is not None:
            with open(os.path.join(resume, "config.json")) as f:
                stored = json.load(f).get("engine")
        world, device, engine = make_world(args, cfg, stored)
        backend = engine["backend"]
        os.makedirs(out, exist_ok=True)   # the first thing written, after every check
        where.update(out=out, checkpoint_every=cfg.checkpoint_every)
    except (ValueError, RuntimeError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 2
    except OSError as err:   # e.g. the file system changed since check_out
        print(f"error: --out {out}: cannot create it ({err.strerror})", file=sys.stderr)
        return 2

    from tqdm import tqdm

    from lppa_jax import experiment
    from lppa_jax.checkpoint import NoCheckpointError

    note = mjx_on_cpu_note(backend, device)
    if note:
        print(note, file=sys.stderr)

    ckpt_dir = os.path.join(out, "checkpoints")
    if resume is None:
        resolved = {
            "argv": sys.argv[1:] if argv is None else list(argv), "world": args.world, "backend": backend,
            "engine": engine,
            "seeds": cfg.n_seeds, "strategies": list(cfg.strategies), "interactions": cfg.n_interactions,
            "bootstrap": cfg.n_bootstrap, "test": cfg.n_test, "chunk": cfg.chunk, "seed": cfg.seed,
            "batch": cfg.batch,
            "learner": {k: v for k, v in dataclasses.asdict(cfg.resolved_learner()).items() if k != "world"},
            "params": {f.name: np.asarray(getattr(cfg.params, f.name)).tolist() for f in dataclasses.fields(cfg.params)},
            "hand": None if cfg.hand is None else dict(dataclasses.asdict(cfg.hand), models=cfg.hand_models),
            "args": {**{k: v for k, v in vars(args).items() if k != "no_figures"}, "out": out},
        }
        with open(os.path.join(out, "config.json"), "w") as f:
            json.dump(resolved, f, indent=2)

    n_steps = cfg.n_interactions - cfg.n_bootstrap
    bar = tqdm(total=cfg.n_interactions, desc=runs_label(cfg), unit=" interactions", dynamic_ncols=True,
               bar_format="{desc}: t = {n_fmt}/{total_fmt} {bar} [{elapsed}<{remaining}{postfix}]")
    bar.set_postfix_str(f"setting up: {cfg.n_bootstrap} bootstrap and {cfg.n_test} test interactions "
                        f"per seed, compiling …" if resume is None else "restoring the checkpoint, compiling …")
    where["bar"] = bar
    progress = ProgressBar(bar, cfg)

    def report(line):
        bar.write(line, file=sys.stderr)

    try:
        result = experiment.run_experiment(cfg, world, progress=progress, checkpoint_dir=ckpt_dir,
                                           resume=resume is not None, report=report)
    except NoCheckpointError as err:
        bar.close()
        print(f"error: {err}", file=sys.stderr)
        return 2
    bar.close()
    summary = experiment.summarize(result)
    summary["timing"] = {
        "wall_s": result.wall_s, "loop_s": result.loop_s,
        "interactions_per_s": cfg.n_runs * n_steps / max(result.loop_s, 1e-9),
        "device": device, "backend": backend, "resumed_from": result.resumed_from, "devices": result.n_devices,
        "phases": result.phases,   # wall time per phase of this process (lppa_jax.timing)
    }
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    np.savez_compressed(os.path.join(out, "runs.npz"), **experiment.run_arrays(result))
    print(headline_table(summary))
    print(f"wrote {out}/config.json, summary.json, runs.npz  ({result.wall_s:.1f} s"
          f"{'' if result.resumed_from is None else f', resumed from t = {result.resumed_from}'})")
    from lppa_jax.report import write_report, write_verdicts

    results = write_verdicts(out)    # summary → verdicts → figures and report, each from what the one before wrote
    print(f"wrote {out}/verdicts.json")
    if not getattr(args, "no_figures", False):
        from lppa_jax.plots import draw_all

        figures = draw_all(out)
        drawn = sum(not f.skipped for f in figures)
        print(f"wrote {drawn} figures to {out}/figures/ and {write_report(out, figures, results)} "
              f"(redraw with: python -m experiments.plot {out})")
    return 0


if __name__ == "__main__":
    code = main()
    if code in (130, 143):       # stopped: leave without the interpreter's teardown of JAX's and XLA's threads
        sys.stdout.flush(), sys.stderr.flush()
        os._exit(code)
    sys.exit(code)
