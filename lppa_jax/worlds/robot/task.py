"""The robot's reach (§7.1–§7.2) as the learner's ``task.Task``: what the generic learner core needs from
this world, and nothing it does not."""
from __future__ import annotations

import dataclasses

import numpy as np

from lppa_jax.outcome import GRASP_LIFT_M, categorize
from lppa_jax.task import Task
from lppa_jax.worlds.robot import action as reach
from lppa_jax.worlds.robot import effect
from lppa_jax.worlds.robot.config import DEFAULT, WorldConfig

__all__ = ["ReachTask", "REACH"]


@dataclasses.dataclass(frozen=True)
class ReachTask(Task):
    """The robot's reach (§7.1–§7.2): 5-D actions, 6 features (θ as cos, sin), effects (Δposition, tilt) in the
    object's units; grasp = the cluster that lifts the object by more than ``outcome.GRASP_LIFT_M``."""

    world: WorldConfig = DEFAULT
    family_threshold = GRASP_LIFT_M
    effect_size = 6

    def sample_actions(self, key, n):
        return reach.sample_actions(key, n, self.world)

    def action_features(self, actions):
        return reach.action_features(actions)

    def bootstrap_features(self, actions):
        return reach.action_features_np(actions)

    def learner_effect(self, effect_):
        return effect.learner_effect(effect_)

    def units(self):
        return effect.object_units(self.world)

    def categorize(self, outcome):
        return np.asarray(categorize(outcome))

    def family_score(self, effects):
        return effects[:, 2]


REACH = ReachTask()  # the default world's reach


