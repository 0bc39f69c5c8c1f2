"""Strategies by name, above the learner (which never reads this table): what the command line, the
experiment driver and the verdicts look a ``--strategies`` name up in.

    from lppa_jax import registry
    registry.register(MY_STRATEGY)            # one call; then --strategies lppa,my-name, run_experiment, …

The five built-in strategies are named here without importing them (``names.STRATEGY_NAMES``: LPPA, random,
variance from ``lppa_jax.learner.strategies``; R-IAC, ALP-GMM from ``lppa_jax.peers.hooks``), so that naming and
validating is a light path (no jax).  A strategy's id, stored as ``run_strategy`` in a sweep's arrays, is its
position in ``names()``: the built-ins 0–4, registered ones after them in the order they were registered.
"""
from __future__ import annotations

import importlib

from lppa_jax.names import STRATEGY_NAMES, THESIS_STRATEGIES

__all__ = ["register", "unregister", "names", "strategy_id", "get", "learner_strategies"]

_BUILT_IN = {"lppa": ("lppa_jax.learner.strategies", "LPPA"), "random": ("lppa_jax.learner.strategies", "RANDOM"),
             "variance": ("lppa_jax.learner.strategies", "VARIANCE"), "riac": ("lppa_jax.peers.hooks", "RIAC"),
             "alpgmm": ("lppa_jax.peers.hooks", "ALPGMM")}
_REGISTERED: dict = {}


def register(strategy) -> int:
    """Make ``strategy`` (a ``strategy.Strategy``) available by its name; returns its id.  ValueError if the
    name is taken."""
    from lppa_jax.strategy import Strategy

    if not isinstance(strategy, Strategy):
        raise TypeError(f"register takes a lppa_jax.strategy.Strategy, not {type(strategy).__name__}")
    if strategy.name in names():
        raise ValueError(f"a strategy named {strategy.name!r} is registered already")
    _REGISTERED[strategy.name] = strategy
    return strategy_id(strategy.name)


def unregister(name: str) -> None:
    """Forget a registered strategy (the built-ins stay)."""
    if name not in _REGISTERED:
        raise ValueError(f"{name!r} is not a registered strategy" + (" (it is built in)" if name in _BUILT_IN else ""))
    del _REGISTERED[name]


def names() -> tuple[str, ...]:
    """Every strategy name, in id order."""
    return STRATEGY_NAMES + tuple(_REGISTERED)


def strategy_id(name: str) -> int:
    """The id of a strategy name; ValueError naming the known ones otherwise."""
    known = names()
    if name not in known:
        raise ValueError(f"unknown strategy {name!r}; choose from {', '.join(known)}")
    return known.index(name)


def get(name: str):
    """The ``Strategy`` named ``name``."""
    strategy_id(name)
    if name in _REGISTERED:
        return _REGISTERED[name]
    module, attr = _BUILT_IN[name]
    return getattr(importlib.import_module(module), attr)


def learner_strategies(chosen) -> tuple:
    """The ``LearnerConfig.strategies`` tuple for a sweep of the strategies named ``chosen``: the thesis's three
    first, always (they share one region choice and one cut, so they cost nothing beside each other, and their
    indices 0, 1, 2 equal their ids), then the other chosen ones in id order."""
    others = sorted((n for n in set(chosen) if n not in THESIS_STRATEGIES), key=strategy_id)
    return tuple(get(n) for n in THESIS_STRATEGIES + tuple(others))
