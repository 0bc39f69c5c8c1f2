"""The simulated world: a UR10 with a 3-finger gripper reaching a cylinder (thesis §7).

Public API: ``sample_actions(key, n)`` and ``execute(actions, backend="auto")``.  The configurations
(``lppa_jax.world.config``: ``WORLDS``, ``DEFAULT`` …) import nothing heavy; the functions that need jax and
MuJoCo are imported on first use, so that reading a world's configuration (the command line's choices, its
``--help``) does not import jax.
"""
import importlib
import sys
import types

from lppa_jax.world.config import BETWEEN, DATASHEET, DEFAULT, LITERAL, WORLDS, WorldConfig  # noqa: F401

_LAZY = {"sample_actions": "lppa_jax.world.action",
         **{name: "lppa_jax.world.execute" for name in
            ("BACKENDS", "auto_mjx_from", "choose_backend", "execute", "execute_with_plans")}}


class _Package(types.ModuleType):
    """The package, whose lazy names resolve to the functions on first use, also after Python has bound
    the submodule ``lppa_jax.world.execute`` to the package attribute of the same name on importing it.  A
    value set on the package (``monkeypatch.setattr``) is what a later lookup returns."""

    def __getattribute__(self, name):
        if name in _LAZY:
            value = super().__getattribute__("__dict__").get(name)
            if value is None or isinstance(value, types.ModuleType):      # not loaded, or the submodule
                value = getattr(importlib.import_module(_LAZY[name]), name)
                super().__setattr__(name, value)
            return value
        return super().__getattribute__(name)


sys.modules[__name__].__class__ = _Package
__all__ = ["BETWEEN", "DATASHEET", "DEFAULT", "LITERAL", "WORLDS", "WorldConfig", *_LAZY]
