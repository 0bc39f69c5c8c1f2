"""What a strategy beside the thesis's three is to the learner: a ``Peer``, a frozen record of pure functions.

The learner holds one state per peer its static ``LearnerConfig.peers`` names (``LearnerState.peers``, a dict
by name) and calls the peer's hooks at fixed places of ``ask`` and ``tell``; the run's traced strategy id
selects, with ``jnp.where``, whose choice a run uses, so a batch that mixes strategies stays one program.
Every hook takes the peer's own state first and the learner state (read by attribute: ``memory``, ``regions``,
``latent_map``, ``scaler``, ``config``, ``params``, ``key``, ``t``) after; a hook left ``None`` is a step the
peer takes no part in.

To add a strategy: its name in ``lppa_jax.names.STRATEGY_NAMES`` (which gives it its id) and its ``Peer`` in
``lppa_jax.peers.registry.PEERS``.  ``tests/test_peer_plugin.py`` adds one this way.
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable


@dataclasses.dataclass(frozen=True)
class Peer:
    """A strategy's hooks (see the module's doc for the calling convention).

    * ``init(params, config, n_bootstrap, cap) -> state`` (host, at ``learner.init``; ``cap``: the competence
      cap of the run's bootstrap, ``common.competence_cap``);
    * ``ask(state, key, key_action, learner) -> (action (5,), leaf ())``: the run's next interaction, ``key``
      the peer's own (the run's ask key folded with the strategy id), ``key_action`` the one LPPA's box
      sampling uses;
    * ``record(state, learner, action, region, row, error, valid) -> state``: after the interaction at memory
      ``row`` was scored (``error``: the scaled prediction error, ``peers.prediction_error``);
    * ``cut(state, learner, region, dims, values) -> (best, admissible)``: the peer's choice among the
      learner's candidate cuts, where it splits by its own rule;
    * ``inherit(state, learner, region, children, dim, value) -> state``: what the children of a split get;
    * ``refit_due(state, learner) -> () bool`` and ``refit(state, learner) -> state``: work done only at some
      steps (ALP-GMM's mixture), run in one ``lax.cond`` over the batch;
    * ``validate(params, config, n_loop)``: raise ValueError naming a bad parameter, before any compile.
    """

    name: str
    params: type
    init: Callable[..., Any]
    ask: Callable[..., Any]
    record: Callable[..., Any] | None = None
    cut: Callable[..., Any] | None = None
    inherit: Callable[..., Any] | None = None
    refit_due: Callable[..., Any] | None = None
    refit: Callable[..., Any] | None = None
    validate: Callable[..., Any] | None = None
