"""The simulated world: a UR10 with a 3-finger gripper reaching a cylinder (thesis §7).

Public API: ``sample_actions(key, n)`` and ``execute(actions, backend="auto")``.
"""
from lppa_jax.world.action import sample_actions  # noqa: F401
from lppa_jax.world.config import BETWEEN, DATASHEET, DEFAULT, LITERAL, WORLDS, WorldConfig  # noqa: F401
from lppa_jax.world.execute import BACKENDS, auto_mjx_from, choose_backend, execute, execute_with_plans  # noqa: F401
