"""Identify the robot world's free parameters against the thesis's observed world statistics
(docs/DESIGN.md, "The reference world: calibration against the thesis's world").

    python -m experiments.calibrate [--n 500] [--seed 0] [--verify-n 1000] [--verify-seed 1] [--out DIR]

The thesis fixes the action, the trajectory and the reflex (§7), not the gripper's contact geometry, the
object's size, mass and friction, the contact softness or the closing speed.  Its world's observed
statistic under uniform actions is "push effect … twice as much as the grasp effect" (§8.1.1, Fig. 7.2):
a grasp share of contacts grasp / (grasp + push) ≈ 1/3.  This command identifies our world's free
parameters against it, in three stages, each candidate world evaluated on the same N uniform actions
(C engine).  The candidates of a stage run side by side in one engine call (``CEngine`` takes several
worlds: a compiled model per row, and the row's own reflex trigger, closing speed and pause); a row's
result does not depend on which candidates share the call.

  1. physics: the datasheet world, then each parameter moved alone over its grounded values
     (PARAMETERS), then every parameter at its best value together, and that combination with each
     parameter put back.  The physically calibrated world ("robot-literal", θ uniform as in §7.2) is
     chosen by RULE_PHYSICS.
  2. departure: on that world, θ drawn around facing the motion (wrapped Cauchy of concentration ρ,
     ρ = 0 literal) for every ρ of a grid; the smallest ρ that meets RULE_DEPARTURE is the reference
     world ("robot", the default).
  3. verify: both chosen worlds on held-out actions (another seed).

The rules were written (and committed) before the search first ran.  Writes DIR/calibration.json (every
candidate, the rules, the choices) and DIR/table.md.
"""
from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import time
from pathlib import Path

from experiments.cli import OneLineParser

# name, grounded values tried (the datasheet world's value is the first of WorldConfig's), source.
PARAMETERS = (
    ("finger_close_speed", (0.18, 0.5, 0.88),
     "Robotiq 3-Finger datasheet 22–110 mm/s at the fingertip = 0.18–0.88 rad/s of a 12.5 cm finger"),
    ("finger_force_limit", (0.75, 1.5),
     "datasheet grip force 15–60 N at a 5 cm lever = 0.75–3 N·m per phalanx"),
    ("object_friction", (0.5, 0.8, 1.2),
     "rubber finger pads on plastic, cardboard or painted metal: μ ≈ 0.5–1.2"),
    ("table_friction", (0.3, 0.5),
     "a plastic or cardboard cylinder on a wooden / laminate table top: μ ≈ 0.3–0.6"),
    ("contact_timeconst", (0.01, 0.02),
     "contact softness: solref time constant from 2·dt (stiff) to MuJoCo's default 20 ms (soft pads)"),
    ("object_radius", (0.03, 0.04),
     "a household cylinder the gripper encloses (can, bottle): 3–4 cm (the thesis gives no size)"),
    ("object_height", (0.10, 0.14), "10–14 cm, as for object_radius"),
    ("object_mass", (0.1, 0.5), "a few hundred grams: 0.1–0.5 kg, as for object_radius"),
    ("reflex_trigger", ("inner",),
     "which gripper geoms fire the reflex: all (datasheet) or palm + proximal and middle phalanges"),
    ("reflex_pause_periods", (0, 10),
     "the arm's pause while the fingers close after the reflex: 0–0.6 s (docs/DESIGN.md, \"World layout\", reflex)"),
)
FIXED = ("object_xy (layout)", "finger geometry (MJCF, Robotiq-sized)", "arm gains", "timestep and timing",
         "torsional / rolling friction", "solimp")

BAND = (0.28, 0.40)          # grasp share of contacts: the thesis's ≈ 1/3 ("push twice as much as grasp")
MAX_INVALID = 0.02
MAX_MISS = 0.10
MIN_HOLD_LIFT_M = 0.10       # a grasp "holds through the lift": median lift ≥ 10 cm of the 15 cm rise
MIN_BACK_PUSH = 0.05         # back-of-gripper pushes (palm turned > 90° from the motion), share of all
RHO_GRID = tuple(round(0.05 * k, 2) for k in range(0, 20))

RULE_PHYSICS = (
    "Constraints: invalid ≤ 0.02, miss ≤ 0.10, median lift of grasps ≥ 0.10 m, no NaN. Among candidates "
    "meeting them, the grasp share of contacts nearest the band [0.28, 0.40] (inside it: any); candidates "
    "within one binomial standard error of the best count as tied, and among tied ones the fewest "
    "parameters changed from the datasheet world wins, then the smallest summed relative change.")
RULE_DEPARTURE = (
    "On the physically calibrated world, the smallest ρ of the grid 0, 0.05, …, 0.95 whose grasp share of "
    "contacts lies in [0.28, 0.40], meeting the same constraints, with back-of-gripper pushes (palm more than "
    "90° from the direction of motion) ≥ 0.05 of all interactions (§8.1.5's pushes with the back of the "
    "gripper must still occur).")


def parse_args(argv):
    import textwrap

    epilog = "\n\n".join(textwrap.fill(f"{name}: {text}", 100) for name, text in
                           (("RULE_PHYSICS", RULE_PHYSICS), ("RULE_DEPARTURE", RULE_DEPARTURE)))
    p = OneLineParser(prog="python -m experiments.calibrate", description=__doc__, epilog=epilog,
                      formatter_class=argparse.RawDescriptionHelpFormatter)
    p.add_argument("--n", type=int, default=500, help="uniform actions per candidate world (default 500, ≥ 100)")
    p.add_argument("--seed", type=int, default=0, help="PRNG seed of the search's actions (default 0)")
    p.add_argument("--verify-n", type=int, default=1000, help="held-out actions for the verification (default 1000)")
    p.add_argument("--verify-seed", type=int, default=1, help="seed of the held-out actions (default 1)")
    p.add_argument("--out", type=Path, default=Path("runs/calibration"),
                   help="output directory for calibration.json and table.md (default runs/calibration)")
    args = p.parse_args(argv)
    if not 100 <= args.n <= 100_000:
        p.error(f"--n must be in [100, 100000], got {args.n}")
    if not 100 <= args.verify_n <= 100_000:
        p.error(f"--verify-n must be in [100, 100000], got {args.verify_n}")
    if args.seed < 0 or args.verify_seed < 0:
        p.error("--seed and --verify-seed must be ≥ 0")
    if args.verify_seed == args.seed:
        p.error("--verify-seed must differ from --seed (held-out actions)")
    try:
        args.out.mkdir(parents=True, exist_ok=True)
    except OSError as err:
        p.error(f"cannot create --out {args.out}: {err.strerror}")
    return args


def palm_offset_of(actions):
    """Angle (rad) between the palm normal θ and the direction of motion of each action (n, 5)."""
    import numpy as np

    heading = np.arctan2(actions[:, 1], actions[:, 0])
    return (actions[:, 3] - heading + np.pi) % (2 * np.pi) - np.pi


def evaluate(configs, n: int, seed: int) -> list[dict]:
    """Statistics of each world of ``configs`` on n actions of ``seed``: every candidate's actions in one
    C-engine call (each row with its own world's model and control constants; ``CEngine`` with several
    worlds), then each candidate's statistics from its rows."""
    import jax
    import numpy as np

    from lppa_jax.labels import Category
    from lppa_jax.outcome import categorize
    from lppa_jax.worlds.robot.action import sample_actions
    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.execute import finalize, plan_batch
    from lppa_jax.worlds.robot.measure import effect_statistics

    actions = [np.asarray(sample_actions(jax.random.key(seed), n, c), np.float32) for c in configs]
    plans = [plan_batch(a, c) for a, c in zip(actions, configs)]
    engine = CEngine(configs)
    try:
        raw = engine.run(np.concatenate([np.asarray(p.arm) for p in plans]),
                         np.concatenate([np.asarray(p.fingers) for p in plans]),
                         world=np.repeat(np.arange(len(configs)), n))
    finally:
        engine.close()
    result = []
    for w, (config, a, p) in enumerate(zip(configs, actions, plans)):
        rows = slice(w * n, (w + 1) * n)
        out = finalize(np, {k: v[rows] for k, v in raw.items()}, np.asarray(p.reachable), config)
        outcome = jax.tree.map(jax.numpy.asarray, out)
        stats = effect_statistics(outcome, p)
        cat = np.asarray(categorize(outcome))
        grasp, push = int(np.sum(cat == Category.GRASP)), int(np.sum(cat == Category.PUSH))
        offset = np.abs(palm_offset_of(a))
        share = grasp / max(grasp + push, 1)
        stats.update(
            grasps=grasp, pushes=push,
            grasp_share_of_contacts=share,
            share_se=float(np.sqrt(max(share * (1 - share), 1e-12) / max(grasp + push, 1))),
            back_push_fraction=float(np.mean((cat == Category.PUSH) & (offset > np.pi / 2))),
            grasp_within_45deg=float(np.mean(offset[cat == Category.GRASP] <= np.pi / 4)) if grasp else 0.0,
        )
        result.append(stats)
    return result


def meets_constraints(s: dict) -> bool:
    return (s["invalid_fraction"] <= MAX_INVALID and s["miss_fraction"] <= MAX_MISS and not s["nan_in_valid"]
            and s["grasps"] > 0 and s["grasp_lift_m_median"] >= MIN_HOLD_LIFT_M)


def band_distance(share: float) -> float:
    return max(BAND[0] - share, share - BAND[1], 0.0)


def changes(config, base) -> dict:
    return {f.name: getattr(config, f.name) for f in dataclasses.fields(config)
            if getattr(config, f.name) != getattr(base, f.name)}


def relative_change(config, base) -> float:
    total = 0.0
    for name, value in changes(config, base).items():
        ref = getattr(base, name)
        total += abs(value - ref) / abs(ref) if isinstance(value, float) and ref else 1.0
    return total


def choose_physics(rows, base):
    """RULE_PHYSICS over rows of (config, stats); returns the chosen row index or None."""
    ok = [i for i, (_, s) in enumerate(rows) if meets_constraints(s)]
    if not ok:
        return None
    best = min(ok, key=lambda i: band_distance(rows[i][1]["grasp_share_of_contacts"]))
    best_share, se = rows[best][1]["grasp_share_of_contacts"], rows[best][1]["share_se"]
    tied = [i for i in ok if band_distance(rows[i][1]["grasp_share_of_contacts"])
            <= band_distance(best_share) + se]
    return min(tied, key=lambda i: (len(changes(rows[i][0], base)), relative_change(rows[i][0], base)))


def summary_line(label, s):
    return (f"{label:<44} share {s['grasp_share_of_contacts']:.3f}±{s['share_se']:.3f}  grasp "
            f"{s['grasp_fraction']:.3f} push {s['push_fraction']:.3f} miss {s['miss_fraction']:.3f} invalid "
            f"{s['invalid_fraction']:.3f}  lift {s['grasp_lift_m_median']:.3f}  topple "
            f"{s['toppled_fraction_of_push']:.2f}  back-push {s['back_push_fraction']:.3f}")


def label_of(config, base) -> str:
    c = changes(config, base)
    return "datasheet" if not c else ", ".join(f"{k}={v}" for k, v in c.items())


def run(args) -> dict:
    from lppa_jax.worlds.robot.config import DATASHEET

    base = DATASHEET
    rows, t0 = [], time.perf_counter()

    def add(configs, stage):
        """Evaluate ``configs`` together (one engine call) and print a line per candidate."""
        print(f"[{stage}] {len(configs)} candidates × {args.n} actions in one engine call …", flush=True)
        stats = evaluate(configs, args.n, args.seed)
        for config, s in zip(configs, stats):
            rows.append((config, s))
            print(f"[{stage} {len(rows):2d}, {time.perf_counter() - t0:5.0f} s] "
                  f"{summary_line(label_of(config, base), s)}", flush=True)
        return stats

    print(f"stage 1 (physics): {args.n} uniform actions per candidate, seed {args.seed}", flush=True)
    singles = [(name, v) for name, values, _ in PARAMETERS for v in values]
    stats = add([base] + [dataclasses.replace(base, **{name: v}) for name, v in singles], "physics")
    base_stats, best_value = stats[0], {}
    for name, values, _ in PARAMETERS:
        scores = {getattr(base, name): base_stats["grasp_share_of_contacts"]}
        scores.update({v: s["grasp_share_of_contacts"] for (n, v), s in zip(singles, stats[1:]) if n == name})
        top = max(scores, key=scores.get)
        if scores[top] > base_stats["grasp_share_of_contacts"] + base_stats["share_se"]:
            best_value[name] = top
    if len(best_value) > 1:   # (one best value alone is a candidate already)
        combo = dataclasses.replace(base, **best_value)
        putback = [dataclasses.replace(combo, **{name: getattr(base, name)}) for name in best_value]
        add([combo] + (putback if len(best_value) > 2 else []), "physics")
    chosen = choose_physics(rows, base)
    if chosen is None:
        raise SystemExit("error: no candidate world meets the constraints (see the table above)")
    literal = rows[chosen][0]
    n_physics = len(rows)
    print(f"physically calibrated world: {label_of(literal, base)}", flush=True)

    print("stage 2 (departure): θ drawn around facing the motion, wrapped Cauchy ρ; the whole grid in one "
          "engine call", flush=True)
    grid = [dataclasses.replace(literal, theta_concentration=rho) for rho in RHO_GRID]
    departure, reference = list(zip(grid, evaluate(grid, args.n, args.seed))), None
    for config, s in departure:
        print(f"[departure ρ={config.theta_concentration:.2f}, {time.perf_counter() - t0:5.0f} s] {summary_line('', s)}",
              flush=True)
        inside = band_distance(s["grasp_share_of_contacts"]) == 0.0
        if reference is None and inside and meets_constraints(s) and s["back_push_fraction"] >= MIN_BACK_PUSH:
            reference = config     # the smallest ρ of the grid that meets the rule
    if reference is None:
        raise SystemExit("error: no ρ of the grid meets RULE_DEPARTURE (see the table above)")
    print(f"reference world: ρ = {reference.theta_concentration}", flush=True)

    print(f"stage 3 (verify): {args.verify_n} held-out actions, seed {args.verify_seed}", flush=True)
    names = ("robot", "robot-literal", "robot-datasheet")
    verify = dict(zip(names, evaluate((reference, literal, base), args.verify_n, args.verify_seed)))
    for name in names:
        print(f"[verify, {time.perf_counter() - t0:5.0f} s] {summary_line(name, verify[name])}", flush=True)

    def row(config, s):
        return {"changes": {k: v for k, v in changes(config, base).items()}, "stats": s}

    return {
        "date": time.strftime("%Y-%m-%d"), "argv": sys.argv[1:], "n": args.n, "seed": args.seed,
        "verify_n": args.verify_n, "verify_seed": args.verify_seed, "wall_s": time.perf_counter() - t0,
        "band": BAND, "rule_physics": RULE_PHYSICS, "rule_departure": RULE_DEPARTURE,
        "parameters": [{"name": n, "datasheet": getattr(base, n), "values": list(v), "grounding": g}
                       for n, v, g in PARAMETERS],
        "fixed": FIXED,
        "physics": [row(c, s) for c, s in rows[:n_physics]],
        "departure": [dict(row(c, s), rho=c.theta_concentration, chosen=c == reference) for c, s in departure],
        "chosen": {"robot-literal": changes(literal, base), "robot": changes(reference, base)},
        "verify": verify,
    }


def markdown(result: dict) -> str:
    lines = [f"# World calibration ({result['date']})", "",
             f"`python -m experiments.calibrate {' '.join(result['argv'])}` — {result['n']} uniform actions "
             f"per candidate (seed {result['seed']}), C engine, {result['wall_s']:.0f} s.", "",
             f"**Rule (physics).** {result['rule_physics']}", "", f"**Rule (departure).** {result['rule_departure']}",
             "", "## Stage 1: physics (θ uniform, §7.2)", "",
             "| candidate (changes from datasheet) | grasp share of contacts | grasp | push | miss | invalid "
             "| grasp lift median (m) | pushes toppled | back-of-gripper pushes | meets constraints |",
             "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]

    def cells(label, s):
        return (f"| {label} | {s['grasp_share_of_contacts']:.3f} ± {s['share_se']:.3f} | {s['grasp_fraction']:.3f} "
                f"| {s['push_fraction']:.3f} | {s['miss_fraction']:.3f} | {s['invalid_fraction']:.3f} "
                f"| {s['grasp_lift_m_median']:.3f} | {s['toppled_fraction_of_push']:.2f} | {s['back_push_fraction']:.3f} "
                f"| {'yes' if meets_constraints(s) else 'no'} |")

    def label(ch):
        return ", ".join(f"{k}={v}" for k, v in ch.items()) or "datasheet"

    for r in result["physics"]:
        lines.append(cells(label(r["changes"]), r["stats"]))
    lines += ["", f"Chosen (robot-literal): **{label(result['chosen']['robot-literal'])}**", "",
              "## Stage 2: departure (θ around facing the motion, wrapped Cauchy ρ)", "",
              lines[10], lines[11]]
    for r in result["departure"]:
        lines.append(cells(f"ρ = {r['rho']:.2f}" + (" (chosen)" if r.get("chosen") else ""), r["stats"]))
    lines += ["", f"Chosen (robot): **{label(result['chosen']['robot'])}**", "",
              f"## Stage 3: verification ({result['verify_n']} held-out actions, seed {result['verify_seed']})", "",
              lines[10], lines[11]]
    for name, s in result["verify"].items():
        lines.append(cells(name, s))
    return "\n".join(lines) + "\n"


def main(argv=None) -> int:
    args = parse_args(sys.argv[1:] if argv is None else argv)
    result = run(args)
    (args.out / "calibration.json").write_text(json.dumps(result, indent=1, default=str))
    (args.out / "table.md").write_text(markdown(result))
    print(f"wrote {args.out / 'calibration.json'} and {args.out / 'table.md'}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
