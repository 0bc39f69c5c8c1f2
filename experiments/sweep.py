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

import dataclasses
import json
import os
import sys
import tempfile
import time

import numpy as np

# The sweep's grammar (its option table, parser, --config / --resume reading and validation in flag words)
# is experiments.options, shared with the commands that take the sweep's flags; the experiment it builds
# is lppa_jax.driver.build's.
from experiments.options import UsageError, resolve_args, schedule_notes, validate
from lppa_jax import formats, host
from lppa_jax.driver import build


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

    ckpt_dir = os.path.join(resume, "checkpoints")
    store = CheckpointStore(ckpt_dir) if os.path.isdir(ckpt_dir) else None
    steps = store.steps() if store is not None else []
    if not steps:
        raise UsageError(f"--resume {resume}: no checkpoint in {ckpt_dir} (killed before the first one?); "
                         f"start the sweep again without --resume, after deleting {resume} or into another --out")
    digests = set()
    for step in steps:
        try:
            digests.add(formats.digest_matches(store.restore_meta(step), cfg))
        except Exception:  # noqa: BLE001 - a damaged step: run_experiment reports it and falls back
            digests.add(None)
    store.close()
    if None not in digests and True not in digests:
        raise UsageError(f"--resume {resume}: its checkpoints were written by another configuration than "
                         f"{os.path.join(resume, 'config.json')} holds (edited or copied from another sweep?)")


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


def _quiet_stop(unraisable) -> None:
    """``sys.unraisablehook`` during a sweep: a stop that lands inside a callback (jax's GC hook) is recorded in
    ``_STOPPED`` and acted on at the next chunk boundary, so Python's "Exception ignored in …" report of it
    is noise on the one line a stopped sweep prints; anything else is reported as usual."""
    if not isinstance(unraisable.exc_value, Interrupted):
        sys.__unraisablehook__(unraisable)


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
    hook, sys.unraisablehook = sys.unraisablehook, _quiet_stop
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
        sys.unraisablehook = hook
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
        cfg = build.experiment_config(args, strategies)
        if resume is not None:
            check_resume(resume, cfg)
            out = resume
        else:
            out = args.out if args.out is not None else \
                os.path.join("runs", f"sweep-{args.world}-{time.strftime('%Y%m%d-%H%M%S')}")
            if os.path.isdir(os.path.join(out, "checkpoints")) and os.listdir(os.path.join(out, "checkpoints")):
                raise UsageError(f"--out {out} already holds checkpoints; continue it with --resume {out} "
                                 f"or choose another --out")
            held = [f for f in ("config.json", "summary.json", "runs.npz", "evidence.npz")
                    if os.path.isfile(os.path.join(out, f))]
            if held:
                raise UsageError(f"--out {out} already holds a sweep's files ({', '.join(held)}); choose another "
                                 f"--out, or delete them to run it again")
            check_out(out)
        stored = None
        if resume is not None:
            stored = formats.read_config(resume).get("engine")
        world, device, engine = build.world(args, cfg, stored)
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

    note = build.mjx_on_cpu_note(backend, device)
    for line in ([note] if note else []) + schedule_notes(args):
        print(line, file=sys.stderr)

    ckpt_dir = os.path.join(out, "checkpoints")
    if resume is None:
        resolved = {
            "format": formats.FORMAT, "argv": sys.argv[1:] if argv is None else list(argv), "world": args.world, "backend": backend,
            "engine": engine, "device": device, "host_cpu": host.machine_cpu(), "world_config": build.world_config(args),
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
        again = f"; to start this sweep again from the beginning, delete {out} (or run it into another --out)" \
            if resume is not None else ""
        print(f"error: {err}{again}", file=sys.stderr)
        return 2
    bar.close()
    summary = experiment.summarize(result)
    summary["timing"] = {
        "wall_s": result.wall_s, "loop_s": result.loop_s,
        "interactions_per_s": cfg.n_runs * n_steps / max(result.loop_s, 1e-9),
        "device": device, "backend": backend, "resumed_from": result.resumed_from, "devices": result.n_devices,
        "phases": result.phases,   # wall time per phase of this process (lppa_jax.timing)
        "finished": host.utc_now(),   # the date every figure carries
    }
    with open(os.path.join(out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    arrays = experiment.run_arrays(result)
    np.savez_compressed(os.path.join(out, "runs.npz"), **arrays)
    from lppa_jax import evidence
    evidence.write(out, arrays)
    print(headline_table(summary))
    print(f"wrote {out}/config.json, summary.json, runs.npz, {evidence.FILE}  ({result.wall_s:.1f} s"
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
