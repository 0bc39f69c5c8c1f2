"""Figs. 8.5 and 8.6: leaf-region means in motor space, and the robot rendered at those means."""
from __future__ import annotations

import numpy as np

from lppa_jax.gl import prefer_egl
from lppa_jax.results.plots.common import FAMILY_COLOURS, FAMILY_NAMES, Run, Skip, plt, provenance, save

MOTOR_NAMES = ("x", "y", "z", "θ", "ϑ")
# scale of each motor parameter to about [−1, 1]: approach radius 0.30 m for x, y; z range; π; aperture 5
MOTOR_SCALE = (0.30, 0.30, 0.10, np.pi, 5.0)


def leaf_means(run: Run, r: int) -> list[tuple[int, int, int, np.ndarray]]:
    """(region, family, n, mean action) of every leaf of row r; members = interactions whose latent image
    lies in the leaf's box (θ averaged on the circle)."""
    run.need("region_leaf", "region_used", "region_lo", "region_hi", "region_family", "memory_latent",
             "memory_actions", "memory_valid")
    a = run.arrays
    z, act, ok = a["memory_latent"][r], a["memory_actions"][r], a["memory_valid"][r]
    out = []
    for i in np.flatnonzero(a["region_leaf"][r] & a["region_used"][r]):
        lo, hi = a["region_lo"][r, i], a["region_hi"][r, i]
        m = ok & np.all((z >= lo) & (z <= hi), axis=1)
        if not m.any():
            continue
        x = act[m].astype(float)
        mean = x.mean(axis=0)
        mean[3] = np.arctan2(np.sin(x[:, 3]).mean(), np.cos(x[:, 3]).mean())
        out.append((int(i), int(a["region_family"][r, i]), int(m.sum()), mean))
    if not out:
        raise Skip("no leaf region holds an interaction")
    return out


def fig_8_5(run: Run, path) -> str:
    r = run.single_run()
    leaves = leaf_means(run, r)
    fig, ax = plt.subplots(figsize=(max(5.0, 1.0 + 0.9 * len(leaves)), 3.4))
    width = 0.8 / len(MOTOR_NAMES)
    for k, (name, sc) in enumerate(zip(MOTOR_NAMES, MOTOR_SCALE)):
        vals = [m[k] / sc for _, _, _, m in leaves]
        ax.bar(np.arange(len(leaves)) + (k - 2) * width, vals, width, label=name)
    ax.set_xticks(np.arange(len(leaves)))
    ax.set_xticklabels([f"{i}\n{FAMILY_NAMES[f]}\nn={n}" for i, f, n, _ in leaves], fontsize=7)
    for t, (_, f, _, _) in zip(ax.get_xticklabels(), leaves):
        t.set_color(FAMILY_COLOURS[f])
    ax.axhline(0, color="k", lw=0.5)
    ax.set_ylabel("scaled mean (x,y /0.3 m; z /0.1 m; θ /π; ϑ /5)")
    ax.set_title(f"leaf-region means in motor space, LPPA seed {int(run.arrays['run_seed'][r])} (Fig. 8.5)",
                 fontsize=9)
    ax.legend(fontsize=7, ncol=5)
    ax.grid(alpha=0.3, axis="y")
    save(fig, path, provenance(run))
    return "approach vector a = object − P: x < 0 means the approach position is beyond the object"


def _pick(leaves, k=4):
    """Up to k leaves: the largest grasp and push leaves, alternating."""
    by = {f: sorted([l for l in leaves if l[1] == f], key=lambda l: -l[2]) for f in (1, 0)}
    out = []
    while len(out) < k and (by[0] or by[1]):
        for f in (1, 0):
            if by[f] and len(out) < k:
                out.append(by[f].pop(0))
    return out


def fig_8_6(run: Run, path) -> str:
    if run.world != "robot":
        raise Skip(f"world is '{run.world}': snapshots exist only for robot-world runs")
    prefer_egl()
    try:
        import jax.numpy as jnp
        import mujoco

        from lppa_jax.worlds.robot import DEFAULT
        from lppa_jax.worlds.robot.scene import FINGER_JOINTS, build_scene
        from lppa_jax.worlds.robot.trajectory import plan_reach
        scene = build_scene(DEFAULT)
        renderer = mujoco.Renderer(scene.model, 240, 320)
    except Exception as e:  # noqa: BLE001 - no GL, no renderer: say so and skip
        raise Skip(f"no offscreen GL available for MuJoCo ({type(e).__name__}: {str(e).splitlines()[0][:80]})")
    r = run.single_run()
    chosen = _pick(leaf_means(run, r))
    model = scene.model
    finger_q = np.array([model.jnt_qposadr[model.joint(n).id] for n in FINGER_JOINTS])
    cam = "overview" if model.ncam else -1
    fig, axes = plt.subplots(len(chosen), 2, figsize=(6.4, 2.4 * len(chosen)), squeeze=False)
    try:
        data = mujoco.MjData(model)
        for row, (i, f, n, mean) in enumerate(chosen):
            plan = plan_reach(jnp.asarray(mean, jnp.float32), DEFAULT)
            knots = np.asarray(plan.knots)
            for col, (k, what) in enumerate(((1, "approach position"), (3, "final position"))):
                data.qpos[:] = scene.qpos0
                data.qpos[scene.arm_qpos] = knots[k]
                data.qpos[finger_q] = np.asarray(plan.fingers)
                mujoco.mj_forward(model, data)
                renderer.update_scene(data, camera=cam)
                axes[row, col].imshow(renderer.render())
                axes[row, col].set_axis_off()
                axes[row, col].set_title(f"region {i} ({FAMILY_NAMES[f]}): {what}", fontsize=8,
                                         color=FAMILY_COLOURS[f])
    finally:
        renderer.close()
    save(fig, path, provenance(run))
    return ("kinematic poses (IK knots of the region-mean action, object at rest), not simulated frames; "
            f"regions {', '.join(str(c[0]) for c in chosen)}")
