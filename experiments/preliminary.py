"""The preliminary study of thesis chapter 5: predicting the target of an observed reach.

    python -m experiments.preliminary [--out DIR] [--quick] [--seed N] [--backend auto|mujoco|procedural]

Generates the §5.2.1 trajectories, renders grasp/push hand images (§5.2.2), trains the convolutional
autoencoder and fits t-SNE (Fig. 5.4), trains the next-point LSTM and the four target-point LSTMs of the
developmental variance schedule (Figs. 5.3, 5.5 b), and writes PNG figures, metrics.json and report.md
(the thesis's claims, our numbers, computed verdicts) to DIR.  The full run takes about 10 minutes on a
2-core CPU; --quick is a minute-long smoke run at tiny sizes whose numbers mean nothing.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import os
import sys
import time

from lppa_jax.gl import prefer_egl  # noqa: E402

prefer_egl()

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.preliminary import networks as nets
from lppa_jax.preliminary import posture as post
from lppa_jax.preliminary import trajectories as traj


@dataclasses.dataclass(frozen=True)
class ExperimentConfig:
    trajectories: traj.TrajectoryConfig = traj.TrajectoryConfig()
    posture: post.PostureConfig = post.PostureConfig()
    network: nets.NetworkConfig = nets.NetworkConfig()
    next_point_epochs: int = 4


def quick_config() -> ExperimentConfig:
    """Tiny sizes for the end-to-end test: every step runs, no number means anything."""
    return ExperimentConfig(
        trajectories=traj.TrajectoryConfig(n_trajectories=60),
        posture=post.PostureConfig(n_train_per_class=24, n_test_per_class=8, ae_epochs=3, ae_batch_size=16,
                                   tsne_perplexity=5.0, tsne_max_iter=250),
        network=nets.NetworkConfig(hidden=8, epochs=1, batch_size=128),
        next_point_epochs=1,
    )


def parse_args(argv: list[str] | None = None) -> argparse.Namespace:
    parser = argparse.ArgumentParser(prog="python -m experiments.preliminary", description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="runs/preliminary",
                        help="output folder (created; default %(default)s, outside the tracked files)")
    parser.add_argument("--quick", action="store_true", help="tiny smoke run (< 1 min), numbers meaningless")
    parser.add_argument("--seed", type=int, default=0, help="PRNG seed, >= 0 (default %(default)s)")
    parser.add_argument("--backend", default="auto", choices=("auto", "mujoco", "procedural"),
                        help="image source: MuJoCo offscreen, the procedural substitute, or auto (MuJoCo, "
                             "falling back to procedural when no GL); default %(default)s")
    args = parser.parse_args(argv)
    if args.seed < 0:
        parser.error(f"--seed must be >= 0, got {args.seed}")
    if os.path.exists(args.out) and not os.path.isdir(args.out):
        parser.error(f"--out {args.out!r} exists and is not a folder")
    return args


# ----------------------------------------------------------------------------------------------------------


def run(key: jax.Array, config: ExperimentConfig, out: str, backend: str, seed: int, progress,
        line: str) -> dict:
    """Every step of the study; returns the metrics (also written to out/metrics.json)."""
    key_traj, key_split, key_img, key_ae, key_pair, key_next, key_noise, key_target = jax.random.split(key, 8)
    tc, pc, nc = config.trajectories, config.posture, config.network
    timings = {}
    t0 = time.time()

    # §5.2.1 trajectories, §5.2.3 80/20 split of parents
    data = jax.jit(traj.generate_trajectories, static_argnums=1)(key_traj, tc)
    train_idx, test_idx = traj.train_test_split(key_split, tc.n_trajectories, tc.train_fraction)
    progress.update(1)

    # §5.2.2 images, autoencoder (training images only), t-SNE of all images at once
    images = post.render_posture_images(key_img, pc, backend)
    if images.source != "mujoco":
        print("posture images: PROCEDURAL SUBSTITUTE (no MuJoCo GL context) — see posture.procedural_image",
              file=sys.stderr)
    timings["render_s"] = time.time() - t0
    train_images = jnp.asarray(images.images[~images.is_test])
    ae_params, ae_losses = post.train_autoencoder(key_ae, train_images, pc)
    graphdef = post.autoencoder_graphdef(pc)
    codes = np.asarray(jax.jit(post.encode, static_argnums=1)(ae_params, graphdef, jnp.asarray(images.images)))
    embedding = post.tsne_embed(codes, seed, pc.tsne_perplexity, pc.tsne_max_iter)
    test_mask = images.is_test
    separation = {
        "embedding_test_images": post.separation_scores(embedding[test_mask], images.labels[test_mask], seed),
        "embedding_all_images": post.separation_scores(embedding, images.labels, seed),
        "code32_test_images": post.separation_scores(codes[test_mask], images.labels[test_mask], seed),
        "raw_pixels_test_images": post.separation_scores(
            images.images[test_mask].reshape(test_mask.sum(), -1), images.labels[test_mask], seed),
    }
    features = post.standardize(embedding)
    timings["posture_s"] = time.time() - t0
    progress.update(1)

    # pairing: each trajectory belongs to a posture class and draws one image of that class from its split
    posture = np.asarray(data.posture)
    is_test_traj = np.zeros(tc.n_trajectories, bool)
    is_test_traj[np.asarray(test_idx)] = True
    rng = np.random.default_rng(seed)
    image_of = np.empty(tc.n_trajectories, np.int64)
    for cls in (traj.GRASP, traj.PUSH):
        for split in (False, True):
            pool = np.flatnonzero((images.labels == cls) & (images.is_test == split))
            members = np.flatnonzero((posture == cls) & (is_test_traj == split))
            image_of[members] = rng.choice(pool, len(members))
    traj_features = jnp.asarray(features[image_of])  # (n, 2)

    # §5.2.3 windows
    windows, next_points = jax.vmap(traj.sliding_windows, in_axes=(0, None))(data.points, tc.window)
    w = tc.windows_per_trajectory
    step_features = nets.window_features(windows, tc.n_points)  # (n, w, T, 4)
    target_inputs = nets.with_posture(step_features, jnp.broadcast_to(traj_features[:, None], (tc.n_trajectories, w, 2)))
    last = windows[:, :, -1]

    def flat(x, idx):
        return x[idx].reshape(-1, *x.shape[2:])

    # next-point LSTM
    next_trainer = nets.make_trainer(6, nc, output_scale=1.0 / (tc.n_points - 1))
    next_epoch = jax.jit(next_trainer.epoch)
    params, opt_state = next_trainer.init(key_next)
    xs, ls, ys = flat(step_features, train_idx), flat(last, train_idx), flat(next_points, train_idx)
    next_losses = []
    for k in jax.random.split(jax.random.fold_in(key_next, 1), config.next_point_epochs):
        params, opt_state, loss = next_epoch(params, opt_state, k, xs, ls, ys)
        next_losses.append(float(loss))
        progress.update(1)
    next_pred = jax.jit(next_trainer.predict)(params, flat(step_features, test_idx), flat(last, test_idx))
    next_err = nets.distance(next_pred, flat(next_points, test_idx))
    # baseline: constant velocity (last step repeated)
    const_vel = flat(windows, test_idx)[:, -1] * 2 - flat(windows, test_idx)[:, -2]
    next_baseline = nets.distance(const_vel, flat(next_points, test_idx))
    timings["next_point_s"] = time.time() - t0

    # target LSTMs: the four networks of Fig. 5.3, trained side by side (vmap over stages)
    std = nc.label_std_array
    n_stages = std.shape[0]
    labels = jax.vmap(nets.noisy_targets, in_axes=(0, None, None, 0))(
        jax.random.split(key_noise, n_stages), data.target, data.posture, std)  # (stages, n, 2)
    window_labels = jnp.broadcast_to(labels[:, :, None], (n_stages, tc.n_trajectories, w, 2))
    target_trainer = nets.make_trainer(8, nc)
    init_all = jax.jit(jax.vmap(target_trainer.init))
    epoch_all = jax.jit(jax.vmap(target_trainer.epoch, in_axes=(0, 0, 0, None, None, 0)))
    params, opt_state = init_all(jax.random.split(key_target, n_stages))
    xs, ls = flat(target_inputs, train_idx), flat(last, train_idx)
    ys = jax.vmap(lambda y: flat(y, train_idx))(window_labels)
    target_losses = []
    for k in jax.random.split(jax.random.fold_in(key_target, 1), nc.epochs):
        params, opt_state, loss = epoch_all(params, opt_state, jax.random.split(k, n_stages), xs, ls, ys)
        target_losses.append(np.asarray(loss).tolist())
        progress.update(1)
    test_inputs, test_last = flat(target_inputs, test_idx), flat(last, test_idx)
    preds = jax.jit(jax.vmap(target_trainer.predict, in_axes=(0, None, None)))(params, test_inputs, test_last)
    true_target = jnp.repeat(data.target[test_idx], w, axis=0)
    test_posture = jnp.repeat(data.posture[test_idx], w)
    window_index = jnp.tile(jnp.arange(w), len(test_idx))
    errors = jax.vmap(nets.distance, in_axes=(0, None))(preds, true_target)  # (stages, n_test * w)
    mean_err = jax.vmap(nets.error_per_posture, in_axes=(0, None))(errors, test_posture)  # (stages, 2)
    first = window_index == 0
    first_err = jax.vmap(lambda e: nets.error_per_posture(e[first], test_posture[first]))(errors)
    by_window = np.stack([[np.asarray(errors[s][(window_index == i) & (test_posture == p)]).mean()
                           for i in range(w)] for s in range(n_stages) for p in (0, 1)]).reshape(n_stages, 2, w)
    no_motion = nets.error_per_posture(nets.distance(test_last, true_target), test_posture)
    timings["target_s"] = time.time() - t0
    progress.update(1)

    metrics = {
        "config": {"trajectories": dataclasses.asdict(tc), "posture": dataclasses.asdict(pc),
                   "network": dataclasses.asdict(nc), "next_point_epochs": config.next_point_epochs},
        "seed": seed, "image_source": images.source, "units": "workspace units (start/target in the unit square)",
        "n_train_trajectories": int(len(train_idx)), "n_test_trajectories": int(len(test_idx)),
        "n_train_windows": int(len(train_idx) * w), "n_test_windows": int(len(test_idx) * w),
        "autoencoder_loss_first_last": [float(ae_losses[0]), float(ae_losses[-1])],
        "separation": separation,
        "next_point": {"mean_error": float(next_err.mean()), "constant_velocity_error": float(next_baseline.mean()),
                       "loss_per_epoch": next_losses},
        "target": {"label_std": np.asarray(std).tolist(), "margin": nc.margin,
                   "mean_error": np.asarray(mean_err).tolist(),
                   "signed_error": np.asarray(nets.signed_error(mean_err)).tolist(),
                   "looks_correct": np.asarray(nets.looks_correct(mean_err, nc.margin)).tolist(),
                   "first_window_error": np.asarray(first_err).tolist(),
                   "first_window_looks_correct": np.asarray(nets.looks_correct(first_err, nc.margin)).tolist(),
                   "error_by_window": by_window.tolist(),
                   "no_motion_error": np.asarray(no_motion).tolist(),
                   "train_loss_per_epoch": target_losses},
        "timings_s": timings,
    }
    figures(out, data, images, embedding, metrics, preds, test_idx, w, test_mask, line)
    with open(os.path.join(out, "metrics.json"), "w") as f:
        json.dump(metrics, f, indent=1)
    with open(os.path.join(out, "report.md"), "w") as f:
        f.write(report(metrics))
    progress.update(1)
    return metrics


# ----------------------------------------------------------------------------------------------------------


def figures(out, data, images, embedding, metrics, preds, test_idx, w, test_mask, line):
    """The chapter's figures into ``out``, each with the provenance ``line`` along its bottom edge."""
    from lppa_jax.results.plots.common import plt, save

    names = ("grasp", "push")
    colors = ("tab:blue", "tab:red")
    target = metrics["target"]
    std = np.asarray(target["label_std"])
    stages = np.arange(1, std.shape[0] + 1)

    # Fig. 5.2 stand-in: sample images
    fig, axes = plt.subplots(2, 8, figsize=(8, 2.3))
    for row, cls in enumerate((0, 1)):
        idx = np.flatnonzero(images.labels == cls)[:8]
        for ax, i in zip(axes[row], idx):
            ax.imshow(images.images[i]); ax.set_axis_off()
        axes[row, 0].set_title(f"{names[cls]} ({images.source})", fontsize=8, loc="left")
    save(fig, os.path.join(out, "fig5_2_posture_images.png"), line)

    # Fig. 5.3: the schedule
    fig, ax = plt.subplots(figsize=(4.5, 3))
    for p in (0, 1):
        ax.bar(stages + (p - 0.5) * 0.35, std[:, p] ** 2, 0.35, color=colors[p], label=names[p])
    ax.set_xticks(stages, [f"net {s}" for s in stages]); ax.set_ylabel("label variance (units²)")
    ax.set_title("Fig. 5.3: output variance per network"); ax.legend()
    save(fig, os.path.join(out, "fig5_3_schedule.png"), line)

    # Fig. 5.4: t-SNE of the test images (fit on all images)
    sep = metrics["separation"]["embedding_test_images"]
    fig, ax = plt.subplots(figsize=(4.5, 4))
    for p in (0, 1):
        m = test_mask & (images.labels == p)
        ax.scatter(embedding[m, 0], embedding[m, 1], s=8, color=colors[p], label=names[p])
    ax.set_title(f"Fig. 5.4: t-SNE of AE codes, test images\n5-NN acc {sep['knn_accuracy']:.3f}, "
                 f"silhouette {sep['silhouette']:.2f}", fontsize=9)
    ax.legend()
    save(fig, os.path.join(out, "fig5_4_tsne.png"), line)

    # Fig. 5.5 b: signed errors per stage and posture, margin
    signed = np.asarray(target["signed_error"])
    fig, ax = plt.subplots(figsize=(5, 3.3))
    for p in (0, 1):
        ax.bar(stages + (p - 0.5) * 0.35, signed[:, p], 0.35, color=colors[p], label=names[p])
    ax.axhline(-target["margin"], color="k", ls="--", lw=1, label=f"margin −{target['margin']:g}")
    ax.set_xticks(stages, [f"net {s}" for s in stages])
    ax.set_ylabel("− mean target error (units)")
    ax.set_title("Fig. 5.5 b: correct when the bar ends above the margin", fontsize=9)
    ax.legend(fontsize=8)
    save(fig, os.path.join(out, "fig5_5b_errors.png"), line)

    # error along the reach (window position)
    by_window = np.asarray(target["error_by_window"])
    fig, ax = plt.subplots(figsize=(5, 3.3))
    for s in range(by_window.shape[0]):
        for p in (0, 1):
            ax.plot(by_window[s, p], color=colors[p], alpha=0.35 + 0.2 * s, ls="-" if p == 0 else "--",
                    label=f"net {s + 1} {names[p]}")
    ax.axhline(target["margin"], color="k", lw=1, ls=":")
    ax.set_xlabel("window start (points seen so far − 10)"); ax.set_ylabel("mean target error (units)")
    ax.legend(fontsize=6, ncol=2)
    save(fig, os.path.join(out, "target_error_by_window.png"), line)

    # Fig. 5.6: predictions from the first 10 points, last network
    preds = np.asarray(preds)
    points = np.asarray(data.points)
    posture = np.asarray(data.posture)
    fig, axes = plt.subplots(1, 2, figsize=(8, 4))
    for ax, stage in zip(axes, (0, preds.shape[0] - 1)):
        for j, t in enumerate(np.asarray(test_idx)[:12]):
            p = posture[t]
            ax.plot(points[t, :, 0], points[t, :, 1], color="0.7", lw=0.8)
            ax.plot(points[t, :10, 0], points[t, :10, 1], color="k", lw=1.5)
            ax.plot(*points[t, -1], "x", color="k", ms=5)
            ax.plot(*preds[stage, j * w], "o" if p == 0 else "^", color=colors[p], ms=5, mfc="none")
            ax.add_patch(plt.Circle(points[t, -1], metrics["target"]["margin"], fill=False, lw=0.5, color="0.5"))
        ax.set_aspect("equal"); ax.set_xlim(-0.15, 1.15); ax.set_ylim(-0.15, 1.15)
        ax.set_title(f"network {stage + 1}: o grasp, △ push, × target", fontsize=9)
    save(fig, os.path.join(out, "fig5_6_predictions.png"), line)


def _verdict(ok: bool) -> str:
    return "reproduced" if ok else "NOT reproduced"


def claims(metrics: dict) -> list[tuple[str, str, str]]:
    """(thesis claim, our number, verdict) rows, every verdict computed from the metrics."""
    sep = metrics["separation"]["embedding_test_images"]
    t = metrics["target"]
    e = np.asarray(t["mean_error"])
    f = np.asarray(t["first_window_error"])
    ok = np.asarray(t["looks_correct"])
    m = t["margin"]
    grasp_drop = (e[0, 0] - e[-1, 0]) / e[0, 0]
    push_drop = (e[0, 1] - e[-1, 1]) / e[0, 1]
    monotone = bool(np.all(np.diff(e[:, 0]) < 0))
    rows = [
        ("Fig. 5.4: the two posture clusters (test images) are separated almost perfectly",
         f"5-NN acc {sep['knn_accuracy']:.3f}, linear acc {sep['linear_accuracy']:.3f}, silhouette "
         f"{sep['silhouette']:.2f} (2-D t-SNE)", _verdict(sep["knn_accuracy"] >= 0.95)),
        ("Fig. 5.5 b: grasp errors decrease from the first to the last network",
         "grasp ē by network: " + ", ".join(f"{x:.4f}" for x in e[:, 0]) + f" (monotone: {monotone})",
         _verdict(monotone) if monotone else ("partly (first > last, not monotone)" if e[-1, 0] < e[0, 0]
                                               else "NOT reproduced")),
        ("Push does not show the same learning progress as grasp",
         f"relative drop net 1→4: grasp {grasp_drop:.1%}, push {push_drop:.1%}", _verdict(push_drop < grasp_drop)),
        (f"Last network: grasp predictions look correct (ē < margin {m:g}), push errors exceed the margin",
         f"net 4 ē: grasp {e[-1, 0]:.4f}, push {e[-1, 1]:.4f} (all windows)",
         _verdict(e[-1, 0] < m < e[-1, 1])),
        ("Fig. 5.6: the same from the first 10 points of each reach",
         f"net 4 ē, first window: grasp {f[-1, 0]:.4f}, push {f[-1, 1]:.4f}", _verdict(f[-1, 0] < m < f[-1, 1])),
        ("Kanakogi pattern as designed: grasp not predicted by net 1, predicted by nets 2–4; push not by nets 1–3",
         "looks correct (grasp, push) per net: " + ", ".join(f"({int(a)},{int(b)})" for a, b in ok),
         _verdict(bool((not ok[0, 0]) and ok[1:, 0].all() and not ok[:-1, 1].any()))),
    ]
    return rows


def report(metrics: dict) -> str:
    t = metrics["target"]
    sep = metrics["separation"]
    lines = [
        "# Preliminary study (thesis ch. 5): results",
        "",
        f"Image source: **{metrics['image_source']}**. Seed {metrics['seed']}. Units: {metrics['units']}; the "
        f"thesis's −6 margin is {t['margin']:g} here. Parents: {metrics['n_train_trajectories']} train / "
        f"{metrics['n_test_trajectories']} test ({metrics['n_train_windows']} / {metrics['n_test_windows']} windows).",
        "",
        "| thesis claim | ours | verdict |",
        "| --- | --- | --- |",
    ]
    lines += [f"| {c} | {o} | {v} |" for c, o, v in claims(metrics)]
    e = np.asarray(t["mean_error"])
    f = np.asarray(t["first_window_error"])
    std = np.asarray(t["label_std"])
    lines += [
        "",
        "## Fig. 5.5 b: mean target error on test windows (units), signed as the thesis plots it",
        "",
        "| network | label std grasp / push | ē grasp | ē push | −ē grasp | −ē push | first-window ē grasp / push |",
        "| --- | --- | --- | --- | --- | --- | --- |",
    ]
    lines += [f"| {s + 1} | {std[s, 0]:g} / {std[s, 1]:g} | {e[s, 0]:.4f} | {e[s, 1]:.4f} | {-e[s, 0]:.4f} | "
              f"{-e[s, 1]:.4f} | {f[s, 0]:.4f} / {f[s, 1]:.4f} |" for s in range(len(e))]
    nm = t["no_motion_error"]
    nx = metrics["next_point"]
    lines += [
        "",
        f"Reference: predicting the window's last point as the target gives ē = {nm[0]:.3f} (grasp), "
        f"{nm[1]:.3f} (push).",
        "",
        "## Other measurements",
        "",
        f"- Next-point LSTM: mean error {nx['mean_error']:.5f} units on test windows (constant-velocity "
        f"extrapolation: {nx['constant_velocity_error']:.5f}).",
        "- Posture separation (5-fold CV; 5-NN accuracy / linear accuracy / silhouette):",
    ]
    for name, s in sep.items():
        lines.append(f"  - {name}: {s['knn_accuracy']:.3f} / {s['linear_accuracy']:.3f} / {s['silhouette']:.2f}")
    lines += [
        f"- Autoencoder reconstruction MSE, first → last epoch: {metrics['autoencoder_loss_first_last'][0]:.4f} → "
        f"{metrics['autoencoder_loss_first_last'][1]:.4f}.",
        "- Wall time (s, cumulative): " + ", ".join(f"{k} {v:.0f}" for k, v in metrics["timings_s"].items()),
        "",
        "Figures: fig5_2_posture_images.png, fig5_3_schedule.png, fig5_4_tsne.png, fig5_5b_errors.png, "
        "fig5_6_predictions.png, target_error_by_window.png.",
        "",
    ]
    return "\n".join(lines)


def main(argv: list[str] | None = None) -> int:
    args = parse_args(argv)
    from tqdm import tqdm

    from lppa_jax.host import machine_cpu
    from lppa_jax.results.plots.common import command_provenance

    config = quick_config() if args.quick else ExperimentConfig()
    os.makedirs(args.out, exist_ok=True)
    total = 5 + config.next_point_epochs + config.network.epochs
    with tqdm(total=total, desc="preliminary", unit="step") as progress:
        metrics = run(jax.random.key(args.seed), config, args.out, args.backend, args.seed, progress,
                      command_provenance("python -m experiments.preliminary", sys.argv[1:] if argv is None else argv,
                                         f"{machine_cpu()}, {jax.default_backend()}"))
    print(f"wrote {args.out}/report.md (image source: {metrics['image_source']})")
    return 0


if __name__ == "__main__":
    sys.exit(main())
