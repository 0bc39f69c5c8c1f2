"""Effect statistics of uniformly random reach actions (thesis §7.2, Fig. 7.2).

    python -m experiments.world --n 500 [--seed 0] [--world robot] [--backend auto] [--json FILE] [--plot FILE]
    python -m experiments.world --basin [--world robot] [--json FILE]
    python -m experiments.world --sensitivity [--n 1000] [--eps 1e-5,1e-7,1e-9,1e-12] [--solvers pyramidal,…]

Samples actions from the world's action distribution (thesis §7.2), executes them, and prints the fractions of
grasp (object lifted and held at the end), push (moved on the table, toppled or rolled), miss (no contact)
and invalid (IK failure or unstable physics), the grasp share of contacts grasp / (grasp + push) (thesis
≈ 1/3), IK residuals, and with --plot saves a Fig. 7.2-style plot of object displacement.  Nothing is
written unless --json or --plot names a file.
"""
from __future__ import annotations

import argparse
import json
import sys
import time
from pathlib import Path

from experiments.cli import OneLineParser, check_out_file
from experiments.options import ROBOT_WORLDS

# Contact-model variants for --sensitivity: mjOption overrides on the compiled model (the named worlds use
# "pyramidal", MuJoCo's default).  The others are the usual ways to make a grasp slip less: an elliptic
# friction cone with a higher impedance ratio, or the noslip post-solver (the C engine only; MJX has none).
SOLVERS = {
    "pyramidal": {},
    "elliptic-impratio3": {"cone": 1, "impratio": 3.0},      # cone 1 = mjCONE_ELLIPTIC
    "elliptic-impratio10": {"cone": 1, "impratio": 10.0},
    "noslip10": {"noslip_iterations": 10},
}
DEFAULT_EPS = (1e-5, 1e-7, 1e-9, 1e-12)
FLOOR_EPS = 1e-7     # rad: float32's rounding of a 1 rad joint angle (MJX computes in float32)


def parse_args(argv):
    p = OneLineParser(prog="python -m experiments.world", description=__doc__,
                formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=500,
                   help="number of interactions drawn from the world's action distribution (default 500, §8.1.1; "
                        "on robot θ is drawn around facing the motion, on robot-literal uniformly)")
    p.add_argument("--seed", type=int, default=0, help="PRNG seed for the actions (default 0)")
    p.add_argument("--world", default="robot", choices=ROBOT_WORLDS,
                   help="named robot world (default robot, the reference world; docs/WORLD.md). The analytic toy "
                        "and control worlds are not offered: they have no physics to measure, and their effect "
                        "statistics are in any sweep's bootstrap (python -m experiments.sweep --world toy)")
    p.add_argument("--backend", default="auto", choices=("auto", "mjx", "mujoco"),
                   help="physics engine (default auto: the faster one for this batch on this machine)")
    p.add_argument("--json", type=Path, default=None, help="also write the statistics to this JSON file")
    p.add_argument("--basin", action="store_true",
                   help="instead: map where grasps happen — palm angle to the direction of motion × aperture, "
                        "over 8 approach azimuths (the reason for the grasp:push ratio)")
    p.add_argument("--plot", type=Path, default=None, help="also save a Fig. 7.2-style displacement plot here")
    p.add_argument("--compare-engines", action="store_true",
                   help="instead: the same --n actions on MJX and on the C engine; per-action category agreement, "
                        "grasp end positions and contact flags, beside the C engine against itself with the plan "
                        "moved by 1e-7 rad (the floor; see --sensitivity). Slow on a CPU: MJX runs ≈ 0.4 K physics steps/s")
    p.add_argument("--sensitivity", action="store_true",
                   help="instead: run the --n actions on the C engine, then again with every joint angle of the arm "
                        "plan moved by N(0, ε²) for each ε of --eps, and report how far grasp ends land apart (the "
                        "floor under any engine parity: the C engine against itself), per contact model of --solvers")
    p.add_argument("--eps", default=",".join(f"{e:g}" for e in DEFAULT_EPS),
                   help="--sensitivity: comma-separated plan perturbations in rad, each in (0, 0.01] "
                        "(default 1e-5,1e-7,1e-9,1e-12; 1e-7 ≈ float32 rounding of a 1 rad joint angle)")
    p.add_argument("--solvers", default="pyramidal",
                   help=f"--sensitivity: comma-separated contact models, of {', '.join(SOLVERS)} (default pyramidal, "
                        "the named worlds')")
    p.add_argument("--clusters", type=int, default=0, metavar="SEEDS",
                   help="instead: the sweep's bootstrap (--n interactions, spectral clustering) for seeds 0 … SEEDS−1 "
                        "of the sweep's key schedule; prints each seed's grasp / push cluster sizes and purity")
    args = p.parse_args(argv)
    if not 1 <= args.n <= 1_000_000:
        p.error(f"--n must be in [1, 1000000], got {args.n}")
    if not 0 <= args.clusters <= 100:
        p.error(f"--clusters must be in [0, 100], got {args.clusters}")
    if not 0 <= args.seed < 2**31:
        p.error(f"--seed must be in [0, 2^31), got {args.seed}")
    modes = [f for f, on in (("--basin", args.basin), ("--sensitivity", args.sensitivity)) if on]
    if len(modes) > 1:
        p.error(f"{' and '.join(modes)} are two different runs; choose one")
    try:
        args.eps = tuple(float(e) for e in args.eps.split(","))
    except ValueError:
        p.error(f"--eps must be comma-separated numbers, got {args.eps!r}")
    if not all(0 < e <= 0.01 for e in args.eps):
        p.error(f"--eps values must lie in (0, 0.01] rad, got {args.eps}")
    args.solvers = tuple(args.solvers.split(","))
    unknown = [x for x in args.solvers if x not in SOLVERS]
    if unknown:
        p.error(f"--solvers: unknown {', '.join(unknown)}; choose from {', '.join(SOLVERS)}")
    for flag, path in (("--json", args.json), ("--plot", args.plot)):
        try:
            check_out_file(path, flag)             # probed before any simulation
        except ValueError as err:
            p.error(str(err))
    return args


def plot_effects(outcome, path: Path, title: str, line: str) -> None:
    """The effects of one batch of reaches (Fig. 7.2's view), ``line`` its provenance along the bottom edge."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    from lppa_jax.labels import CATEGORY_NAMES
    from lppa_jax.outcome import categorize

    cat = np.asarray(categorize(outcome))
    d = np.asarray(outcome.effect)[:, :3]
    colors = {1: "tab:red", 2: "tab:green", 0: "tab:gray"}
    fig = plt.figure(figsize=(10, 4.2))
    ax = fig.add_subplot(1, 2, 1, projection="3d")
    for c, col in colors.items():
        m = cat == c
        ax.scatter(d[m, 0], d[m, 1], d[m, 2], s=6, c=col, label=f"{CATEGORY_NAMES[c]} ({m.sum()})")
    ax.set_xlabel("Δx (m)"), ax.set_ylabel("Δy (m)"), ax.set_zlabel("Δz (m)")
    ax.set_title("object displacement (Fig. 7.2)")
    ax.legend(loc="upper left", fontsize=7)
    ax2 = fig.add_subplot(1, 2, 2)
    for c, col in colors.items():
        m = cat == c
        ax2.scatter(np.linalg.norm(d[m, :2], axis=1), d[m, 2], s=6, c=col)
    ax2.set_xlabel("horizontal displacement (m)"), ax2.set_ylabel("Δz (m)")
    ax2.set_title("lifted (grasp) vs on the table (push)")
    if title:
        fig.suptitle(title, fontsize=9)
    from lppa_jax.results.plots.common import save

    save(fig, path, line, dpi=90)


BASIN_OFFSETS_DEG = (-60, -40, -20, -10, 0, 10, 20, 40, 60)
BASIN_APERTURES = (0.0, 0.5, 1.0, 1.5, 2.5, 5.0)
BASIN_AZIMUTHS = tuple(-3.14159 + 2 * 3.14159 * (k + 0.5) / 8 for k in range(8))


def basin_actions(config):
    """Actions whose palm is turned by a given offset from the direction of motion, per aperture."""
    import numpy as np

    cx, cy, cz = config.object_center
    height = config.approach_band_bottom + config.approach_band_height / 2
    rows = []
    for az in BASIN_AZIMUTHS:
        p = np.array([cx + config.approach_radius * np.cos(az), cy + config.approach_radius * np.sin(az), height])
        v = np.array([cx, cy, cz]) - p
        for off in BASIN_OFFSETS_DEG:
            theta = (np.arctan2(v[1], v[0]) + np.deg2rad(off) + np.pi) % (2 * np.pi) - np.pi
            for ap in BASIN_APERTURES:
                rows.append([*v, theta, ap])
    return np.asarray(rows, np.float32)


def run_basin(args) -> int:
    import numpy as np

    from lppa_jax.labels import Category
    from lppa_jax.outcome import categorize
    from lppa_jax.worlds.robot import WORLDS
    from lppa_jax.worlds.robot.execute import execute
    from lppa_jax.worlds.robot.task import ReachTask

    config = WORLDS[args.world]
    actions = basin_actions(config)
    cat = np.asarray(categorize(execute(actions, args.backend, config)))
    grasp = (cat == Category.GRASP).reshape(len(BASIN_AZIMUTHS), len(BASIN_OFFSETS_DEG), len(BASIN_APERTURES)).mean(0)
    print(f"world {args.world}: grasp fraction over 8 approach azimuths (rows: palm angle to the motion, deg; "
          "columns: aperture ϑ)")
    print("        " + " ".join(f"{a:5.1f}" for a in BASIN_APERTURES))
    for off, row in zip(BASIN_OFFSETS_DEG, grasp):
        print(f"  {off:+4d}° " + " ".join(f"{g:5.2f}" for g in row))
    if args.json:
        args.json.write_text(json.dumps({"world": args.world, "offsets_deg": BASIN_OFFSETS_DEG, "apertures": BASIN_APERTURES,
                                         "azimuths_rad": BASIN_AZIMUTHS, "grasp_fraction": grasp.tolist()}, indent=1))
    return 0


def run_clusters(args) -> int:
    """The sweep's own bootstrap (experiment.bootstrap_seed: same keys, clustering and naming) per seed."""
    import numpy as np

    from lppa_jax import experiment
    from lppa_jax.learner import LearnerConfig
    from lppa_jax.labels import Category, Family
    from lppa_jax.worlds.robot import WORLDS
    from lppa_jax.worlds.robot.execute import execute
    from lppa_jax.worlds.robot.task import ReachTask

    config = WORLDS[args.world]
    cfg = experiment.ExperimentConfig(n_seeds=args.clusters, n_bootstrap=args.n, n_interactions=args.n + 1,
                                      seed=args.seed, learner=LearnerConfig(world=ReachTask(config)))
    world = lambda actions: execute(actions, args.backend, config)   # noqa: E731
    rows = []
    print(f"world {args.world}: bootstrap of {args.n} per seed, master seed {args.seed}", flush=True)
    for s in range(args.clusters):
        boot, _ = experiment.bootstrap_seed(cfg, world, s)
        labels, fam = boot.labels, boot.region_family
        member = {}
        for name, family in (("grasp", Family.GRASP), ("push", Family.PUSH)):
            regions = np.flatnonzero(fam == family)
            member[name] = np.isin(labels, regions) if regions.size else np.zeros_like(labels, bool)
        purity = {name: float(np.mean(boot.categories[member[name]] == cat)) if member[name].any() else None
                  for name, cat in (("grasp", Category.GRASP), ("push", Category.PUSH))}
        row = {"seed": s, **{f"{k}_cluster": int(v) for k, v in boot.cluster_sizes.items()},
               "grasp_purity": purity["grasp"], "push_purity": purity["push"],
               "physical_grasps": int(np.sum(boot.categories == Category.GRASP)), "degenerate": bool(boot.degenerate),
               "note": boot.note}
        rows.append(row)
        print(f"  seed {s}: grasp cluster {row.get('grasp_cluster', 0)} (purity {purity['grasp']}), push cluster "
              f"{row.get('push_cluster', 0)} (purity {purity['push']}); physical grasps {row['physical_grasps']}"
              + (f"; {boot.note}" if boot.note else ""), flush=True)
    both = sum(1 for r in rows if r.get("grasp_cluster", 0) >= 2 and r.get("push_cluster", 0) >= 2)
    print(f"seeds with both a grasp and a push cluster: {both} of {len(rows)}")
    if args.json:
        args.json.write_text(json.dumps({"world": args.world, "n": args.n, "seed": args.seed, "seeds": rows,
                                         "both_clusters": both}, indent=1))
    return 0


def run_compare_engines(args) -> int:
    import jax
    import numpy as np

    from lppa_jax.labels import Category
    from lppa_jax.outcome import categorize
    from lppa_jax.worlds.robot import WORLDS
    from lppa_jax.worlds.robot.execute import execute_with_plans
    from lppa_jax.worlds.robot.action import sample_actions
    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.measure import c_engine_outcome, grasp_end_spread

    config = WORLDS[args.world]
    actions = sample_actions(jax.random.key(args.seed), args.n, config)
    result, wall = {}, {}
    for name in ("mujoco", "mjx"):
        t0 = time.perf_counter()
        out, plans = execute_with_plans(actions, name, config)
        wall[name] = time.perf_counter() - t0
        result[name] = {"category": np.asarray(categorize(out)), "effect": np.asarray(out.effect),
                        "contact": np.asarray(out.contact)}
        print(f"  {name}: {wall[name]:.1f} s", flush=True)
    c, m = result["mujoco"], result["mjx"]
    # The floor: the C engine against itself with the plan moved by float32's rounding (--sensitivity).
    engine = CEngine(config)
    try:
        floor_cat, floor_effect = c_engine_outcome(engine, plans, config, FLOOR_EPS, args.seed)
    finally:
        engine.close()
    both = (c["category"] == Category.GRASP) & (m["category"] == Category.GRASP)
    diff = np.linalg.norm(c["effect"][:, :3] - m["effect"][:, :3], axis=-1)
    stats = {
        "world": args.world, "n": args.n, "seed": args.seed, "device": jax.devices()[0].device_kind,
        "wall_s": wall, "category_agreement": float(np.mean(c["category"] == m["category"])),
        "contact_agreement": float(np.mean(c["contact"] == m["contact"])),
        "grasps": {"mujoco": int(np.sum(c["category"] == Category.GRASP)), "mjx": int(np.sum(m["category"] == Category.GRASP)),
                   "both": int(both.sum())},
        "grasp_end_difference_m": {"median": float(np.median(diff[both])) if both.any() else None,
                                   "max": float(diff[both].max()) if both.any() else None},
        "grasp_share_of_contacts": {
            k: float(np.sum(r["category"] == Category.GRASP) / max(np.sum((r["category"] == Category.PUSH) | (r["category"] == Category.GRASP)), 1))
            for k, r in result.items()},
        "mjx_vs_c": grasp_end_spread(c["category"], c["effect"], m["category"], m["effect"]),
        "floor_eps": FLOOR_EPS,
        "c_vs_c_floor": grasp_end_spread(c["category"], c["effect"], floor_cat, floor_effect),
    }
    print(f"world {args.world}, {args.n} actions: categories agree {stats['category_agreement']:.3f}, contact flags "
          f"{stats['contact_agreement']:.3f}; grasps C {stats['grasps']['mujoco']} / MJX {stats['grasps']['mjx']} "
          f"(both {stats['grasps']['both']}), grasp end difference median/max "
          f"{stats['grasp_end_difference_m']['median']} / {stats['grasp_end_difference_m']['max']} m")
    for label, key in (("MJX vs C", "mjx_vs_c"), (f"C vs C, plan moved by {FLOOR_EPS:g} rad (the floor)", "c_vs_c_floor")):
        sp = stats[key]
        print(f"  {label}: categories agree {sp['category_agreement']:.3f}; {sp['grasps_over_10mm']} of "
              f"{sp['grasps_in_both']} grasps end > 10 mm apart; median {sp['grasp_end_mm']['median']} mm")
    if args.json:
        args.json.write_text(json.dumps(stats, indent=1))
    return 0


def run_sensitivity(args) -> int:
    import jax
    import numpy as np

    from lppa_jax.labels import Category
    from lppa_jax.worlds.robot import WORLDS
    from lppa_jax.worlds.robot.action import sample_actions
    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.execute import plan_batch
    from lppa_jax.worlds.robot.measure import c_engine_outcome, grasp_end_spread

    config = WORLDS[args.world]
    plans = plan_batch(np.asarray(sample_actions(jax.random.key(args.seed), args.n, config)), config)
    result = {"world": args.world, "n": args.n, "seed": args.seed, "eps": list(args.eps), "solvers": {}}
    print(f"world {args.world}, {args.n} actions (seed {args.seed}), C engine against itself with the arm plan "
          f"moved by N(0, ε²) rad per joint and waypoint", flush=True)
    t0 = time.perf_counter()
    for solver in args.solvers:
        engine = CEngine(config, options=SOLVERS[solver])
        try:
            cat, effect = c_engine_outcome(engine, plans, config)
            grasp, push = int(np.sum(cat == Category.GRASP)), int(np.sum(cat == Category.PUSH))
            row = {"options": SOLVERS[solver], "grasp_share_of_contacts": grasp / max(grasp + push, 1),
                   "grasps": grasp, "invalid_fraction": float(np.mean(cat == Category.INVALID)), "by_eps": {}}
            print(f"  {solver}: grasp share of contacts {row['grasp_share_of_contacts']:.3f} ({grasp} grasps, "
                  f"{push} pushes), invalid {row['invalid_fraction']:.3f}", flush=True)
            for eps in args.eps:
                s = grasp_end_spread(cat, effect, *c_engine_outcome(engine, plans, config, eps, args.seed))
                row["by_eps"][f"{eps:g}"] = s
                e = s["grasp_end_mm"]
                print(f"    ε {eps:<6g} categories agree {s['category_agreement']:.3f}; grasp ends apart (mm) median "
                      f"{e['median']:.3f} p90 {e['p90']:.2f} max {e['max']:.1f}; {s['grasps_over_10mm']} of "
                      f"{s['grasps_in_both']} over 10 mm   [{time.perf_counter() - t0:.0f} s]" if e["median"] is not None
                      else f"    ε {eps:<6g} categories agree {s['category_agreement']:.3f}; no grasp in both runs", flush=True)
        finally:
            engine.close()
        result["solvers"][solver] = row
    result["wall_s"] = time.perf_counter() - t0
    if args.json:
        args.json.write_text(json.dumps(result, indent=1))
    return 0


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    if args.sensitivity:
        return run_sensitivity(args)
    if args.compare_engines:
        return run_compare_engines(args)
    if args.basin:
        return run_basin(args)
    if args.clusters:
        return run_clusters(args)
    import jax

    from lppa_jax.worlds.robot import WORLDS
    from lppa_jax.worlds.robot.execute import choose_backend, execute_with_plans
    from lppa_jax.worlds.robot.action import sample_actions
    from lppa_jax.worlds.robot.measure import effect_statistics

    config = WORLDS[args.world]
    actions = sample_actions(jax.random.key(args.seed), args.n, config)
    backend = choose_backend(args.n, args.backend)
    print(f"world {args.world}: executing {args.n} reach actions on {backend} ({jax.default_backend()}) ...",
          flush=True)
    t0 = time.perf_counter()
    outcome, plans = execute_with_plans(actions, backend, config)
    wall = time.perf_counter() - t0
    stats = effect_statistics(outcome, plans)
    stats.update(world=args.world, seed=args.seed, backend=backend, wall_s=wall)
    print(f"  grasp {stats['grasp_fraction']:.3f}  push {stats['push_fraction']:.3f}  "
          f"miss {stats['miss_fraction']:.3f}  invalid {stats['invalid_fraction']:.3f}   "
          f"(grasp share of contacts {stats['grasp_share_of_contacts']:.3f}; thesis ≈ 1/3)")
    ik = stats["ik"]
    print(f"  IK reachable {ik['reachable_fraction']:.3f}; residual median/p99 (mm): " + ", ".join(
        f"{k} {v['median'] * 1e3:.3f}/{v['p99'] * 1e3:.3f}" for k, v in ik["residual_m"].items()))
    print(f"  pushes toppled: {stats['toppled_fraction_of_push']:.2f}; push displacement median "
          f"{stats['push_displacement_m']['median']:.3f} m; wall {wall:.1f} s")
    if args.plot:
        from lppa_jax.host import machine_cpu
        from lppa_jax.results.plots.common import command_provenance

        line = command_provenance("python -m experiments.world", sys.argv[1:] if argv is None else argv,
                                  f"{machine_cpu()}, {jax.default_backend()}")
        plot_effects(outcome, args.plot, f"world {args.world}, {args.n} actions, seed {args.seed}", line)
        print(f"  plot: {args.plot}")
    if args.json:
        args.json.write_text(json.dumps(stats, indent=2))
        print(f"  json: {args.json}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
