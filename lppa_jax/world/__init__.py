"""The simulated world: a UR10 with a 3-finger gripper reaching a cylinder (thesis §7, SPEC §1–§3)."""
from lppa_jax.world.action import sample_actions  # noqa: F401
from lppa_jax.world.config import DEFAULT, WorldConfig  # noqa: F401
