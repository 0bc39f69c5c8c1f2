"""The whole thesis experiment (thesis §8.2): bootstrap + developmental loop, seeds × strategies.

    python -m experiments.sweep --seeds 10 [--interactions 3000] [--bootstrap 500]
        [--strategies lppa,random,variance[,riac,alpgmm]] [--world robot|robot-literal|robot-datasheet|robot-between|toy] [--backend auto|mjx|mujoco] [--out DIR]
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

if __name__ == "__main__":      # a stop is handled from the command's first line on, imports included
    from experiments import stopping

    stopping.install()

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
from experiments.cli import fail
from experiments.options import UsageError, resolve_args, schedule_notes, validate
from lppa_jax import formats, host
from lppa_jax.driver import build

from experiments import stopping
from experiments.progress_bar import Progress, runs_label  # noqa: F401 - runs_label: the bar's words

# What a sweep writes into --out: a directory holding any of them is not written into without --force.
RECORD = ("config.json", "summary.json", "runs.npz", "evidence.npz", "verdicts.json", "report.md", "figures")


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


def finished_steps(out: str) -> list[int]:
    """The finished checkpoint steps in OUT/checkpoints (a step being written has another name)."""
    ckpt = os.path.join(out, "checkpoints")
    return sorted(int(n) for n in os.listdir(ckpt) if n.isdigit()) if os.path.isdir(ckpt) else []


def check_fresh_out(out: str, force: bool) -> list[str]:
    """A fresh sweep into ``out``: refused where ``out`` holds a sweep's checkpoints or files (``RECORD``)
    unless ``force``; returns what ``force`` will replace (paths)."""
    held = [name for name in RECORD if os.path.exists(os.path.join(out, name))]
    steps = finished_steps(out)
    if steps and not force:
        raise UsageError(f"--out {out} already holds checkpoints (the newest at t = {steps[-1]}): continue it with "
                         f"--resume {out}, or start it afresh with --force (deletes its checkpoints and files), "
                         f"or choose another --out")
    if held and not force:
        raise UsageError(f"--out {out} already holds a sweep's files ({', '.join(held)}): choose another --out, "
                         f"or add --force to replace them")
    ckpt = os.path.join(out, "checkpoints")
    return [os.path.join(out, name) for name in held] + ([ckpt] if os.path.isdir(ckpt) else []) if force else []


def remove_record(out: str, paths: list[str]) -> None:
    """--force: the old sweep's checkpoints and files go before anything new is written (figures/: its
    PNGs; the directory only if nothing else is in it), and a line says so."""
    import glob
    import shutil

    for path in paths:
        if os.path.basename(path) == "figures" and os.path.isdir(path):
            for png in glob.glob(os.path.join(path, "*.png")):
                os.remove(png)
            if not os.listdir(path):
                os.rmdir(path)
        elif os.path.isdir(path):
            shutil.rmtree(path)
        elif os.path.exists(path):
            os.remove(path)
    print(f"--force: deleted {', '.join(os.path.relpath(p, out) for p in paths)} in {out}", file=sys.stderr)


def write_atomic(path: str, write) -> None:
    """``write(f)`` into PATH.tmp, then renamed to PATH: the file is whole or the previous one."""
    tmp = path + ".tmp"
    with open(tmp, "wb") as f:
        write(f)
    os.replace(tmp, path)


def check_resume(resume: str, cfg) -> None:
    """``resume``'s checkpoint directory holds a checkpoint, written by ``cfg`` (its config digest)."""
    from lppa_jax.checkpoint import CheckpointStore

    ckpt_dir = os.path.join(resume, "checkpoints")
    store = CheckpointStore(ckpt_dir) if os.path.isdir(ckpt_dir) else None
    steps = store.steps() if store is not None else []
    if not steps:
        raise UsageError(f"--resume {resume}: no checkpoint in {ckpt_dir} (killed before the first one?); "
                         f"start the sweep afresh by running its command with --force (which deletes {resume}'s "
                         f"files first) or into another --out")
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


def headline_table(summary: dict, world: str | None = None) -> str:
    """Per strategy: final test error mean ± std, leaf regions, grasp share in the last window, hand error:
    in cm on a robot world, in the world's own units on an analytic one (``world``: its name), which has no cm."""
    import numpy as np

    from lppa_jax.names import PURE_WORLDS

    analytic = world in PURE_WORLDS
    scale, spec, unit = (1.0, ".4f", "world units") if analytic else (100.0, ".2f", "cm")
    rows = [("strategy", "test error (final)", "leaves", "grasp share (last)", f"hand err grasp/push ({unit})")]
    for name, s in summary["strategies"].items():
        te = s["test_error"]
        he = s["hand_error"]
        hand = "off" if not he["t"] else (
            f"{_fmt(None if he['grasp'][-1] is None else scale * he['grasp'][-1], spec)} / "
            f"{_fmt(None if he['push'][-1] is None else scale * he['push'][-1], spec)}")
        rows.append((name, f"{te['mean'][-1]:.3f} ± {te['std'][-1]:.3f}",
                     f"{np.mean(s['counts']['leaves']):.1f}",
                     f"{s['family_share']['grasp'][-1]:.2f} ± {s['family_share']['grasp_std'][-1]:.2f}", hand))
    widths = [max(len(r[i]) for r in rows) for i in range(len(rows[0]))]
    lines = ["  ".join(c.ljust(w) for c, w in zip(r, widths)) for r in rows]
    lines.insert(1, "  ".join("-" * w for w in widths))
    b = summary["bootstrap"]
    lines.append(f"bootstrap (mean over seeds): grasp {b['grasp_fraction']:.3f}  push {b['push_fraction']:.3f}  "
                 f"miss {b['miss_fraction']:.3f}  invalid {b['invalid_fraction']:.3f}   "
                 + ("(test error in scaled units: 1 = the default tolerance; this analytic world has no physical "
                    "units)" if analytic else
                    "(test error in scaled units: 1 = the object radius and its rim tilt, the default tolerance)"))
    return "\n".join(lines)


def learner_record(cfg) -> dict:
    """config.json's ``learner``: the learner's static structure, its strategies by name."""
    lcfg = cfg.resolved_learner()
    out = {f.name: getattr(lcfg, f.name) for f in dataclasses.fields(lcfg) if f.name not in ("world", "strategies")}
    return {**out, "strategies": [s.name for s in lcfg.strategies]}


def main(argv: list[str] | None = None) -> int:
    """The sweep command: 0 done, 2 bad input.  Run as a command, a SIGINT / SIGTERM ends it at once from
    experiments.stopping: one line, 130 / 143, the newest checkpoint kept (a stopped sweep continues with
    --resume)."""
    stopping.context.clear()
    return _main(argv)


def _main(argv: list[str] | None) -> int:
    try:
        args, resume = resolve_args(argv)
        strategies = validate(args)
        cfg = build.experiment_config(args, strategies)
        replaced: list[str] = []
        if resume is not None:
            check_resume(resume, cfg)
            out = resume
        else:
            out = args.out if args.out is not None else \
                os.path.join("runs", f"sweep-{args.world}-{time.strftime('%Y%m%d-%H%M%S')}")
            replaced = check_fresh_out(out, args.force)
            check_out(out)
        stored = None
        if resume is not None:
            stored = formats.read_config(resume).get("engine")
        world, device, engine = build.world(args, cfg, stored)
        backend = engine["backend"]
        if resume is None:               # what a stop before the first checkpoint removes again
            stopping.context["created"] = [p for p in (out, os.path.join(out, "config.json"),
                                                       os.path.join(out, "checkpoints"))
                                           if not os.path.exists(p) or p in replaced]
        stopping.context.update(out=out, checkpoint_every=cfg.checkpoint_every)
        if replaced:
            remove_record(out, replaced)
        os.makedirs(out, exist_ok=True)   # the first thing written, after every check
    except (ValueError, RuntimeError) as err:
        return fail(err)
    except OSError as err:   # e.g. the file system changed since check_out
        print(f"error: --out {out}: cannot create it ({err.strerror})", file=sys.stderr)
        return 2

    from lppa_jax import experiment, timing
    from lppa_jax.checkpoint import NoCheckpointError

    note = build.mjx_on_cpu_note(backend, device)
    for line in ([note] if note else []) + schedule_notes(args):
        print(line, file=sys.stderr)

    ckpt_dir = os.path.join(out, "checkpoints")
    if resume is None:
        sizes = cfg.params.resolve(cfg.resolved_learner())     # the sizes the task gives, as the learner uses them
        params = dataclasses.replace(cfg.params, min_child=sizes.min_child, split_threshold=sizes.split_threshold)
        resolved = {
            "format": formats.FORMAT, "argv": sys.argv[1:] if argv is None else list(argv), "world": args.world, "backend": backend,
            "engine": engine, "device": device, "host_cpu": host.machine_cpu(), "world_config": build.world_config(args),
            "seeds": cfg.n_seeds, "strategies": list(cfg.strategies), "interactions": cfg.n_interactions,
            "bootstrap": cfg.n_bootstrap, "test": cfg.n_test, "chunk": cfg.chunk, "seed": cfg.seed,
            "batch": cfg.batch,
            "learner": learner_record(cfg),
            "params": {f.name: np.asarray(getattr(params, f.name)).tolist() for f in dataclasses.fields(params)},
            "hand": None if cfg.hand is None else dict(dataclasses.asdict(cfg.hand), models=cfg.hand_models),
            "args": {**{k: v for k, v in vars(args).items() if k not in ("no_figures", "force")}, "out": out},
        }
        write_atomic(os.path.join(out, "config.json"), lambda f: f.write(json.dumps(resolved, indent=2).encode()))

    n_steps = cfg.n_interactions - cfg.n_bootstrap
    progress = Progress(cfg, resumed=resume is not None, checkpoints=cfg.checkpoint_every > 0)
    stopping.context["display"] = progress
    import jax.monitoring

    jax.monitoring.register_event_time_span_listener(progress.compiled)
    try:
        with timing.listening(progress.listen):
            result = experiment.run_experiment(cfg, world, progress=progress, checkpoint_dir=ckpt_dir,
                                               resume=resume is not None, report=progress.write)
    except NoCheckpointError as err:
        progress.close()
        again = (f"; start this sweep afresh by running its command with --force (which deletes {out}'s "
                 f"checkpoints and files first) or into another --out") if resume is not None else ""
        print(f"error: {err}{again}", file=sys.stderr)
        return 2
    finally:
        jax.monitoring.unregister_event_time_span_listener(progress.compiled)
    progress.close()
    summary = experiment.summarize(result)
    summary["timing"] = {
        "wall_s": result.wall_s, "loop_s": result.loop_s,
        "interactions_per_s": cfg.n_runs * n_steps / max(result.loop_s, 1e-9),
        "device": device, "backend": backend, "resumed_from": result.resumed_from, "devices": result.n_devices,
        "phases": result.phases,   # wall time per phase of this process (lppa_jax.timing)
        "finished": host.utc_now(),   # the date every figure carries
        "progress": [{"t": t, "loop_s": s, "left_s": left} for t, s, left in progress.history],  # the bar's estimates
    }
    arrays = experiment.run_arrays(result)
    from lppa_jax.results import evidence
    with timing.phase("output/record"):      # each file whole or absent, and a stop waits for them (stopping)
        write_atomic(os.path.join(out, "summary.json"), lambda f: f.write(json.dumps(summary, indent=1).encode()))
        write_atomic(os.path.join(out, "runs.npz"), lambda f: np.savez_compressed(f, **arrays))
        evidence.write(out, arrays)
    print(headline_table(summary, args.world))
    print(f"wrote {out}/config.json, summary.json, runs.npz, {evidence.FILE}  ({result.wall_s:.1f} s"
          f"{'' if result.resumed_from is None else f', resumed from t = {result.resumed_from}'})")
    from lppa_jax.results.report import write_report, write_verdicts

    results = write_verdicts(out)    # summary → verdicts → figures and report, each from what the one before wrote
    print(f"wrote {out}/verdicts.json")
    if not getattr(args, "no_figures", False):
        from lppa_jax.results.plots import draw_all

        figures = draw_all(out)
        drawn = sum(not f.skipped for f in figures)
        print(f"wrote {drawn} figures to {out}/figures/ and {write_report(out, figures, results)} "
              f"(redraw with: python -m experiments.plot {out})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
