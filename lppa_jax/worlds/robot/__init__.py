"""The simulated world: a UR10 with a 3-finger gripper reaching a cylinder (thesis §7).

The named worlds and their parameters are here (``config``: ``WORLDS``, ``DEFAULT`` …; importing them
imports neither jax nor MuJoCo, so that a command's ``--help`` stays fast). The functions live in their
modules: ``action.sample_actions(key, n)``, ``execute.execute(actions, backend="auto")``, the engines
``engine_mujoco`` and ``engine_mjx``, the learner's view of a reach ``task.ReachTask``.
"""
from lppa_jax.worlds.robot.config import BETWEEN, DATASHEET, DEFAULT, LITERAL, WORLDS, WorldConfig

__all__ = ["BETWEEN", "DATASHEET", "DEFAULT", "LITERAL", "WORLDS", "WorldConfig"]
