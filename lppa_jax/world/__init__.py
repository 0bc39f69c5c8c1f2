"""The simulated world: a UR10 with a 3-finger gripper reaching a cylinder (thesis §7).

Public API: ``sample_actions(key, n)`` and ``execute(actions, backend="auto")``.  The configurations
(``lppa_jax.world.config``: ``WORLDS``, ``DEFAULT`` …) import nothing heavy; the functions that need jax and
MuJoCo are imported on first use, so that reading a world's configuration (the command line's choices, its
``--help``) does not import jax.
"""
from lppa_jax.world.config import BETWEEN, DATASHEET, DEFAULT, LITERAL, WORLDS, WorldConfig  # noqa: F401

_LAZY = {"sample_actions": "lppa_jax.world.action",
         **{name: "lppa_jax.world.execute" for name in
            ("BACKENDS", "auto_mjx_from", "choose_backend", "execute", "execute_with_plans")}}


def __getattr__(name):
    if name in _LAZY:
        import importlib

        value = getattr(importlib.import_module(_LAZY[name]), name)
        globals()[name] = value
        return value
    raise AttributeError(f"module 'lppa_jax.world' has no attribute {name!r}")


__all__ = ["BETWEEN", "DATASHEET", "DEFAULT", "LITERAL", "WORLDS", "WorldConfig", *_LAZY]
