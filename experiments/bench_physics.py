"""Where a physics step's time goes, and which cuts keep what happens (docs/design/physics-cut.md).

    python -m experiments.bench physics [--profile-n 60] [--n 1000] [--seed 11] [--candidates all] [--json FILE]

Two parts, both on the C engine and the reference world:

* **profile**: ``--profile-n`` uniform reaches stepped one physics step at a time, as the C engine steps them
  (the same control law, once per control period), with MuJoCo's stage timers on: µs per physics step by
  stage (collision, constraint build, solver, …), the Newton iterations each step used against its limit,
  contacts and constraint rows, by phase of the reach (home → approach, approach → centre, centre → final,
  after the last waypoint).  The timers need a native clock: a two-line C function compiled with the
  system's C compiler if there is one (else Python's clock, whose call overhead the table then includes).
* **candidates**: each candidate cut alone, on ``--n`` held-out uniform actions of ``--seed`` (11: not the
  sensitivity's 7), against today's engine by the rule written before the measurements: category agreement
  ≥ 97.4 %, grasp share of contacts within one binomial standard error, median distance between grasp ends
  ≤ 2 mm; and its wall time against today's, measured back to back in the same run.

Both start from the named world's engine (``interaction_end="fixed"`` there: every interaction runs its 88
control periods).  The amended rule (docs/design/physics-cut.md) adds two tests: every end (pushes included)
within 2 mm at the 90th percentile, and, for a candidate that passes the rest, the 10 headline seeds'
bootstraps cluster as before (cluster sizes within 1 %).
"""
from __future__ import annotations

import argparse
import ctypes
import dataclasses
import json
import os
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

from experiments.cli import OneLineParser

AGREEMENT_FLOOR = 0.974     # today's engine against itself under a 1e-5 rad plan perturbation (seed 7)
GRASP_END_MM = 2.0

# Each candidate alone: mjOption overrides of the compiled model (both engines read the same model).
CANDIDATES = {
    "iterations-4": {"iterations": 4},
    "iterations-2": {"iterations": 2},
    "ls-iterations-4": {"ls_iterations": 4},
    "tolerance-1e-6": {"tolerance": 1e-6},
    "jacobian-dense": {"jacobian": 0},
    "jacobian-sparse": {"jacobian": 1},
    "implicitfast": {"integrator": 3},
    # Fewer, longer steps: the same 30 ms control period; MuJoCo floors the contact time constant at twice
    # the time step, so the constant moves with it (a change to the contact model, judged like the rest).
    "timestep-3ms": {"world": {"timestep": 0.003, "substeps": 10, "contact_timeconst": 0.006}},
    # Fewer steps, none cheaper: an interaction ends 8 periods after its last waypoint, so one without the
    # reflex no longer holds 20 periods more than one with it (judged from the engine before it).
    "ends-after-settle": {"world": {"interaction_end": "settle"}},
    # The same once the object is also at rest with no robot contact (the candidate; docs/design/
    # physics-cut.md, the amended rule).
    "ends-at-rest": {"world": {"interaction_end": "rest"}},
}

STAGES = ("mjTIMER_STEP", "mjTIMER_POSITION", "mjTIMER_POS_KINEMATICS", "mjTIMER_POS_INERTIA",
          "mjTIMER_POS_COLLISION", "mjTIMER_COL_BROAD", "mjTIMER_COL_NARROW", "mjTIMER_POS_MAKE",
          "mjTIMER_POS_PROJECT", "mjTIMER_VELOCITY", "mjTIMER_ACTUATION", "mjTIMER_CONSTRAINT",
          "mjTIMER_ADVANCE")


def parse_args(argv):
    p = OneLineParser(prog="python -m experiments.bench physics", description=__doc__,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--profile-n", type=int, default=60, help="reaches stepped for the profile, 0 for none (default 60)")
    p.add_argument("--n", type=int, default=1000, help="held-out actions the candidates are judged on (default 1000)")
    p.add_argument("--seed", type=int, default=11, help="PRNG seed of those actions (default 11)")
    p.add_argument("--candidates", default="all",
                   help=f"comma-separated, of {', '.join(CANDIDATES)}; 'all' (default) or 'none'")
    p.add_argument("--json", type=Path, default=None, help="also write everything measured to this JSON file")
    args = p.parse_args(argv)
    names = (list(CANDIDATES) if args.candidates == "all" else [] if args.candidates == "none"
             else [c for c in args.candidates.split(",") if c])
    unknown = [c for c in names if c not in CANDIDATES]
    if unknown:
        p.error(f"--candidates: unknown {', '.join(unknown)}; choose from {', '.join(CANDIDATES)}")
    if args.profile_n < 0 or args.n < 10:
        p.error("--profile-n must be ≥ 0 and --n ≥ 10")
    if args.json is not None and not args.json.parent.is_dir():
        p.error(f"--json: directory {args.json.parent} does not exist")
    args.candidates = names
    return args


def native_clock():
    """A C function returning monotonic µs (ctypes), or None where no C compiler is found."""
    cc = shutil.which("cc") or shutil.which("gcc")
    if cc is None:
        return None
    d = Path(tempfile.mkdtemp(prefix="lppa-clock-"))
    (d / "now.c").write_text("#include <time.h>\ndouble lppa_now(void){struct timespec t;"
                             "clock_gettime(CLOCK_MONOTONIC,&t);return t.tv_sec*1e6+t.tv_nsec*1e-3;}\n")
    subprocess.run([cc, "-O2", "-shared", "-fPIC", "-o", str(d / "libnow.so"), str(d / "now.c")], check=True)
    lib = ctypes.CDLL(str(d / "libnow.so"))
    lib.lppa_now.restype = ctypes.c_double
    return lib.lppa_now


def profile(config, n: int, seed: int) -> dict:
    """Step ``n`` reaches one physics step at a time with the stage timers on (see the module's doc)."""
    import jax
    import mujoco
    import numpy as np

    from lppa_jax.worlds.robot import control
    from lppa_jax.worlds.robot.action import sample_actions
    from lppa_jax.worlds.robot.engine_mujoco import sensor_model
    from lppa_jax.worlds.robot.execute import plan_batch
    from lppa_jax.worlds.robot.scene import build_scene

    clock = native_clock()
    mujoco.set_mjcb_time(clock if clock is not None else (lambda: time.perf_counter() * 1e6))
    model, grip_cols, robot_cols, _ = sensor_model(config)
    scene = build_scene(config)
    plans = plan_batch(np.asarray(sample_actions(jax.random.key(seed), n, config)), config)
    arm, fingers = np.asarray(plans.arm, np.float64), np.asarray(plans.fingers, np.float64)
    params = control.ControlParams(np.asarray([config.reflex_pause_periods]),
                                   np.asarray([[control.control_params(config).max_delta]]))
    edges = np.cumsum((0,) + config.segment_waypoints)       # period boundaries of the three segments
    phases = ("home→approach", "approach→centre", "centre→final", "holding (reflex pause, after the last waypoint)")
    per_phase = {p: {"steps": 0, "niter": [], "ncon": [], "nefc": []} for p in phases}
    limit, hit, reflexes = model.opt.iterations, 0, 0
    data = mujoco.MjData(model)
    total = np.zeros(len(STAGES))
    steps = 0
    for r in range(n):
        mujoco.mj_resetData(model, data)
        data.qpos[:] = scene.qpos0
        mujoco.mj_forward(model, data)
        ps = control.initial_period_state(np)
        ps = control.PeriodState(*(np.asarray(x)[None].copy() for x in ps))
        grip = np.any(data.sensordata[grip_cols] > 0)[None]
        robot = np.any(data.sensordata[robot_cols] > 0)[None]
        for i in range(config.n_periods):
            w = int(ps.next_waypoint[0])          # the waypoint this period commands, unless it holds
            ps, target, _ = control.period_control(np, i, ps, arm[r:r + 1], fingers[r:r + 1], grip, robot, params)
            data.ctrl[:] = np.concatenate([target[0], ps.fingers[0]])
            holds = int(ps.next_waypoint[0]) == w or w >= edges[-1]
            phase = phases[3] if holds else phases[int(np.searchsorted(edges, w, side="right")) - 1]
            g = rb = False
            for _ in range(config.substeps):
                mujoco.mj_step(model, data)
                g |= bool(np.any(data.sensordata[grip_cols] > 0))
                rb |= bool(np.any(data.sensordata[robot_cols] > 0))
                rec = per_phase[phase]
                rec["steps"] += 1
                rec["niter"].append(int(data.solver_niter[0]))
                rec["ncon"].append(int(data.ncon))
                rec["nefc"].append(int(data.nefc))
                hit += int(data.solver_niter[0] >= limit)
            grip, robot = np.asarray([g]), np.asarray([rb])
        reflexes += int(ps.reflex[0])
        total += [data.timer[getattr(mujoco.mjtTimer, s)].duration for s in STAGES]
        steps += int(data.timer[mujoco.mjtTimer.mjTIMER_STEP].number)
    mujoco.set_mjcb_time(None)
    out = {"reaches": n, "seed": seed, "clock": "native" if clock is not None else "python (overhead included)",
           "physics_steps": steps, "iteration_limit": int(limit), "steps_at_the_limit": hit / max(steps, 1),
           "reflex_fraction": reflexes / n,
           "us_per_step": {s.removeprefix("mjTIMER_").lower(): float(t / max(steps, 1)) for s, t in zip(STAGES, total)},
           "phases": {}}
    for p, rec in per_phase.items():
        it = np.asarray(rec["niter"])
        out["phases"][p] = {"steps_per_reach": rec["steps"] / n, "mean_iterations": float(it.mean()),
                            "p99_iterations": float(np.percentile(it, 99)),
                            "steps_with_contacts": float(np.mean(np.asarray(rec["ncon"]) > 0)),
                            "mean_contacts": float(np.mean(rec["ncon"])), "mean_constraint_rows": float(np.mean(rec["nefc"]))}
    return out


def judge(config, n: int, seed: int, names: list[str]) -> dict:
    """Today's engine and each candidate on the same ``n`` plans, judged by the rule; timed back to back."""
    import jax
    import numpy as np

    from lppa_jax.labels import Category
    from lppa_jax.worlds.robot.action import sample_actions
    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.execute import plan_batch
    from lppa_jax.worlds.robot.measure import c_engine_outcome, grasp_end_spread

    plans = plan_batch(np.asarray(sample_actions(jax.random.key(seed), n, config)), config)

    def run(candidate):
        candidate = dict(candidate or {})
        world = dataclasses.replace(config, **candidate.pop("world", {}))
        engine = CEngine(world, options=candidate or None)
        try:
            t = time.perf_counter()
            cat, effect = c_engine_outcome(engine, plans, world)
            return cat, effect, time.perf_counter() - t
        finally:
            engine.close()

    def periods(candidate):
        world = dataclasses.replace(config, **dict(candidate or {}).get("world", {}))
        engine = CEngine(world)
        try:
            return engine.run(np.asarray(plans.arm), np.asarray(plans.fingers))["periods"]
        finally:
            engine.close()

    def share(cat):
        g, p = int(np.sum(cat == Category.GRASP)), int(np.sum(cat == Category.PUSH))
        return g / max(g + p, 1), g + p

    base_cat, base_effect, base_wall = run(None)
    p, contacts = share(base_cat)
    se = float(np.sqrt(p * (1 - p) / max(contacts, 1)))
    result = {"n": n, "seed": seed, "today": {"wall_s": base_wall, "grasp_share_of_contacts": p, "contacts": contacts,
                                             "binomial_se": se}, "candidates": {}}
    print(f"today's engine: {n} reaches in {base_wall:.1f} s; grasp share of contacts {p:.3f} ± {se:.3f} (1 SE, "
          f"{contacts} contacts)", flush=True)
    for name in names:
        cat, effect, wall = run(CANDIDATES[name])
        base_again = run(None)[2]
        s = grasp_end_spread(base_cat, base_effect, cat, effect)
        both = (cat == base_cat) & (cat != Category.INVALID)
        d = np.linalg.norm(effect[both, :3] - base_effect[both, :3], axis=-1) * 1e3
        s["every_end_mm"] = {"median": float(np.median(d)), "p90": float(np.percentile(d, 90)), "max": float(d.max())}
        q, _ = share(cat)
        median = s["grasp_end_mm"]["median"]
        tests = {"categories": s["category_agreement"] >= AGREEMENT_FLOOR, "grasp_share": abs(q - p) <= se,
                 "grasp_ends": median is not None and median <= GRASP_END_MM,
                 "every_end": s["every_end_mm"]["p90"] <= GRASP_END_MM}
        row = {"options": CANDIDATES[name], "wall_s": wall, "today_wall_s_after": base_again,
               "time_ratio": wall / (0.5 * (base_wall + base_again)), "grasp_share_of_contacts": q,
               "invalid_fraction": float(np.mean(cat == Category.INVALID)), **s, "tests": tests, "kept": all(tests.values())}
        if CANDIDATES[name].get("world", {}).get("interaction_end", "fixed") != "fixed":
            # Exact, unlike the wall time: the control periods each reach was stepped.
            row["physics_steps_ratio"] = float(periods(CANDIDATES[name]).sum() / periods(None).sum())
            print(f"  {'':16s} physics steps × {row['physics_steps_ratio']:.3f} (exact)")
            if row["kept"]:
                row["bootstrap"] = bootstrap_check(config, CANDIDATES[name]["world"])
                tests["bootstrap"] = row["bootstrap"]["same"]
                row["kept"] = all(tests.values())
        result["candidates"][name] = row
        print(f"  {name:16s} time × {row['time_ratio']:.2f}; categories agree {s['category_agreement']:.3f}; grasp share "
              f"{q:.3f}; grasp ends median {median if median is None else round(median, 3)} mm; every end p90 "
              f"{s['every_end_mm']['p90']:.1f} mm → "
              f"{'kept' if row['kept'] else 'rejected: ' + ', '.join(k for k, v in tests.items() if not v)}", flush=True)
    return result


def bootstrap_check(config, change: dict) -> dict:
    """Test 5 of the amended rule: the headline sweep's 10 seeds' bootstraps (500 actions each, clustered as a
    sweep clusters them) on ``config`` and on ``config`` with ``change``: every seed forms a grasp and a push
    cluster in both, with cluster sizes within 1 %."""
    from lppa_jax import experiment
    from lppa_jax.driver.state import bootstrap_seed
    from lppa_jax.worlds.robot.execute import execute

    cfg = experiment.ExperimentConfig()
    out = {}
    for label, world in (("today", config), ("candidate", dataclasses.replace(config, **change))):
        sizes = []
        for s in range(cfg.n_seeds):
            boot, _ = bootstrap_seed(cfg, lambda a, w=world: execute(a, "mujoco", w), s)
            sizes.append(None if boot.degenerate else [int(v) for _, v in sorted(dict(boot.cluster_sizes).items())])
        out[label] = sizes
    same = all(a is not None and b is not None and len(a) == len(b) and
               all(abs(x - y) <= 0.01 * max(x, 1) for x, y in zip(a, b)) for a, b in zip(out["today"], out["candidate"]))
    print(f"  {'':16s} bootstrap clusters of the 10 headline seeds: {'the same' if same else 'NOT the same'} "
          f"(today {out['today']}, candidate {out['candidate']})", flush=True)
    return {**out, "same": bool(same)}


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    from lppa_jax.worlds.robot import DEFAULT

    before = DEFAULT                  # the engine the rule judges from: interaction_end "fixed"
    out = {"command": "python -m experiments.bench physics " + " ".join(sys.argv[1:] if argv is None else argv),
           "cpus": os.cpu_count(), "date": time.strftime("%Y-%m-%d")}
    if args.profile_n:
        prof = profile(before, args.profile_n, args.seed)
        out["profile"] = prof
        print(f"profile: {prof['reaches']} reaches, {prof['physics_steps']} physics steps ({prof['clock']} clock); "
              f"reflex fired in {prof['reflex_fraction']:.2f} of them")
        for stage, us in prof["us_per_step"].items():
            print(f"  {stage:16s} {us:7.2f} µs per step")
        print(f"  Newton iterations: limit {prof['iteration_limit']}, steps at the limit {prof['steps_at_the_limit']:.3f}")
        for phase, r in prof["phases"].items():
            print(f"  {phase:24s} {r['steps_per_reach']:6.0f} steps/reach; iterations mean {r['mean_iterations']:.2f} "
                  f"p99 {r['p99_iterations']:.0f}; steps with contacts {r['steps_with_contacts']:.3f}, "
                  f"mean contacts {r['mean_contacts']:.2f}, constraint rows {r['mean_constraint_rows']:.1f}")
    if args.candidates:
        out["judged"] = judge(before, args.n, args.seed, args.candidates)
    if args.json:
        args.json.write_text(json.dumps(out, indent=1))
    return 0


if __name__ == "__main__":
    sys.exit(main())
