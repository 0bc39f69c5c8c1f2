"""The learning-curve control: a positive control whose region models *learn* for as long as §8.2.1 says.

Why it exists (docs/DESIGN.md, "The learning-curve control"): on the first control (``worlds.positive_control``) the
grasp model is right from its tenth sample on and the push model stays at ≈ 60 % from the start, so there
is no late progress for learning progress to find.  §8.2.1's narrative presumes curves of another shape:
grasp is learnt fast (its accuracy rises over its first few hundred samples and saturates), push slowly
(still rising after a thousand), push below grasp throughout.  This world has the first control's structure
(the approach height decides the effect: one grasp per two pushes, z separates them in the latent space)
and effects whose accuracy curves, *for the project's own forward model* (one ridge fit of the 7 action
features per family), have that shape.

How a linear model's accuracy can keep rising for hundreds of samples: its typical outcome must be a
linear function of the action (so that, with enough data, it is predicted within tolerance), while its
estimate converges slowly.  An estimate converges slowly when a few outcomes lie far off (their share of
the squared error dominates the fit; the estimation error falls as K √(q p / n) for a share q of outcomes
off by ≈ K, p = 7 parameters).  Here:

* **grasp**: the object is carried to the final waypoint, Δposition = (x, y, z) + (0, 0, rise), 2 mm and
  0.02 rad of noise; in ``grasp_slip_rate`` of grasps it slips in the hand, ending ``grasp_slip`` (per
  horizontal axis, Gaussian) off.  Accuracy rises over ≈ 300 samples to ≥ 0.9;
* **push**: the object slides along the approach direction by ``push_base`` + ``push_aperture`` · ϑ / 5
  (linear in the features, since the approach distance is fixed), 5 mm and 0.05 rad of noise; in
  ``push_skid_rate`` of pushes it skids off far (``push_skid`` per horizontal axis).  Accuracy is still
  rising at 1000 samples (capped at 1 − ``push_skid_rate``);
* no misses, 1 % invalid interactions.

Slips and skids are horizontal: Δz, which tells grasp from push, is untouched, so the bootstrap's
clusters are the world's two effects.  The curves are measured, not assumed (``learning_curves``;
``tests/test_progress_control.py``; the figure docs/results/progress-control/curves.png).

Pure JAX, the signature of ``worlds.toy.execute`` (``--world control-curves``).  A test world: it never
stands in for the robot.
"""
from __future__ import annotations

import dataclasses

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.worlds.positive_control import is_grasp   # the same rule: the approach in the band's top third
from lppa_jax.outcome import Outcome
from lppa_jax.worlds.toy import analytic_outcome, hand_path
from lppa_jax.worlds.robot.action import APERTURE_MAX
from lppa_jax.worlds.robot.config import LITERAL, WorldConfig


@dataclasses.dataclass(frozen=True)
class ProgressControlConfig:
    world: WorldConfig = LITERAL     # the action space, θ uniform as §7.2 draws it
    grasp_height_frac: float = 2 / 3   # grasp iff the approach lies in the band's top third: P = 1/3
    grasp_pos_noise: float = 0.002   # m per axis
    grasp_rot_noise: float = 0.02    # rad per horizontal tilt axis
    grasp_slip_rate: float = 0.03    # share of grasps in which the object slips in the hand
    grasp_slip: float = 0.5          # m per horizontal axis (std) of a slip
    push_base: float = 0.08          # m: slide distance at ϑ = 0
    push_aperture: float = 0.03      # m: extra slide with a closed hand (ϑ = 5)
    push_pos_noise: float = 0.005    # m per horizontal axis
    push_rot_noise: float = 0.05     # rad per horizontal tilt axis
    push_skid_rate: float = 0.3      # share of pushes that skid off far
    push_skid: float = 0.45          # m per horizontal axis (std) of a skid
    invalid_rate: float = 0.01
    home: tuple[float, float, float] = (0.35, 0.0, 0.55)  # m, tool point at home (for the hand trajectory)


PROGRESS_CONTROL_DEFAULT = ProgressControlConfig()


def _execute_one(key: jax.Array, action: jax.Array, config: ProgressControlConfig) -> Outcome:
    k_noise, k_far, k_far_dir, k_invalid = jax.random.split(key, 4)
    wcfg = config.world
    vec = action[:3]
    aperture = action[4]
    u = vec[:2] / jnp.maximum(jnp.linalg.norm(vec[:2]), 1e-6)           # horizontal direction of motion
    u3 = jnp.concatenate([u, jnp.zeros(1)])
    grasp = is_grasp(action, config)
    noise = jax.random.normal(k_noise, (6,))
    horizontal = jnp.asarray([1.0, 1.0, 0.0])
    far = jax.random.uniform(k_far) < jnp.where(grasp, config.grasp_slip_rate, config.push_skid_rate)
    far_shift = jnp.where(far, jnp.where(grasp, config.grasp_slip, config.push_skid), 0.0) * horizontal * \
        jnp.concatenate([jax.random.normal(k_far_dir, (2,)), jnp.zeros(1)])

    g_pos = vec + jnp.asarray([0.0, 0.0, wcfg.final_rise]) + config.grasp_pos_noise * noise[:3]
    g_rot = config.grasp_rot_noise * noise[3:] * horizontal
    dist = config.push_base + config.push_aperture * aperture / APERTURE_MAX
    p_pos = dist * u3 + config.push_pos_noise * noise[:3] * horizontal
    p_rot = config.push_rot_noise * noise[3:] * horizontal
    effect = jnp.where(grasp, jnp.concatenate([g_pos, g_rot]), jnp.concatenate([p_pos, p_rot]))
    effect = effect.at[:3].add(far_shift)
    rel = action[3] - jnp.arctan2(u[1], u[0])
    deflection = jnp.where(grasp, 0.0, 0.01) * jnp.sin(rel) * jnp.stack([-u[1], u[0], 0.0])
    hand = hand_path(action, config.home, wcfg, deflection)
    valid = jax.random.uniform(k_invalid) >= config.invalid_rate
    return analytic_outcome(effect, hand, jnp.ones((), bool), valid, wcfg)


def execute(key: jax.Array, actions: jax.Array, config: ProgressControlConfig = PROGRESS_CONTROL_DEFAULT) -> Outcome:
    """Outcomes of a batch of actions (n, 5): pure, jit/vmap-able; one independent key per action."""
    keys = jax.random.split(key, actions.shape[0])
    return jax.vmap(lambda k, a: _execute_one(k, a, config))(keys, actions)


def learning_curves(key: jax.Array, sizes, config=PROGRESS_CONTROL_DEFAULT, execute_fn=None,
                    n_test: int = 2000, repeats: int = 20, pool: int = 20000) -> dict[str, np.ndarray]:
    """Held-out accuracy of the project's forward model (one ridge fit of the task's features, scored with
    the default tolerance, as a region's model is) after n samples of one family, drawn uniformly from the
    family's actions, for each n of ``sizes``: {"grasp": (len(sizes),), "push": …, "*_sd": over repeats,
    "n"}.  ``config``: this world's, or any analytic world's whose grasp is the approach band's top part
    (``world``, ``grasp_height_frac``: the first control's), with its ``execute_fn`` (default this world's)."""
    execute_fn = execute if execute_fn is None else execute_fn
    from lppa_jax import effects
    from lppa_jax import forward_model as fm
    from lppa_jax.worlds.robot.task import ReachTask

    task = ReachTask(config.world)
    units = task.units()
    k_pool, k_out, k_test, k_test_out, k_pick = jax.random.split(key, 5)
    actions = task.sample_actions(k_pool, pool)
    out = execute_fn(k_out, actions, config)
    test_actions = task.sample_actions(k_test, 4 * n_test)
    test_out = execute_fn(k_test_out, test_actions, config)
    feats = task.action_features(actions)
    scaler = fm.FeatureScaler(mean=feats.mean(0), std=feats.std(0))
    sizes = [int(n) for n in sizes]
    result = {}
    for name, want in (("grasp", True), ("push", False)):
        own = np.flatnonzero((np.asarray(is_grasp(actions, config)) == want) & np.asarray(out.valid))
        test = np.flatnonzero((np.asarray(is_grasp(test_actions, config)) == want) & np.asarray(test_out.valid))[:n_test]
        design_t = fm.design_matrix(test_actions[test], scaler, task)
        target_t = task.learner_effect(test_out.effect[test])
        design = fm.design_matrix(actions[own], scaler, task)
        target = task.learner_effect(out.effect[own])

        def accuracy(k, n_max_mask):
            order = jax.random.permutation(k, design.shape[0])
            w = n_max_mask[jnp.argsort(order)]                 # the first n of a random order, as weights
            model = fm.fit(design, target, w)
            right = effects.is_correct(fm.predict(model, design_t), target_t, units.position, units.tilt,
                                       units.n_rotation)
            return jnp.mean(right)

        masks = jnp.stack([jnp.arange(design.shape[0]) < n for n in sizes]).astype(jnp.float32)   # (S, N)
        keys = jax.random.split(jax.random.fold_in(k_pick, int(want)), repeats)
        acc = jax.jit(jax.vmap(lambda k: jax.vmap(lambda m: accuracy(k, m))(masks)))(keys)        # (repeats, S)
        result[name] = np.asarray(acc.mean(0))
        result[f"{name}_sd"] = np.asarray(acc.std(0))
    result["n"] = np.asarray(sizes)
    return result
