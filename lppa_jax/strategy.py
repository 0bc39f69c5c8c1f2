"""What a way of exploring is to the learner: a ``Strategy``, a frozen record of pure functions.

The learner's static ``LearnerConfig.strategies`` is a tuple of them and a run's traced
``LearnerParams.strategy`` an index into it; ``learner.ask`` and ``learner.tell`` dispatch on that index with
``lax.switch``, so a batch that mixes strategies stays one vmapped program and only the strategies in the
tuple are traced.  The thesis's three (LPPA, random, variance) and the two peers (R-IAC, ALP-GMM) are five
values of this type (``lppa_jax.learner.strategies``, ``lppa_jax.peers.hooks``); the table from names to strategies
lives above the learner (``lppa_jax.registry``).

A strategy says where the next interaction is, in one of two ways:

* ``choose(own, key, learner) -> leaf ()``: a region; the action is then sampled in its box as LPPA samples
  it (one sampling for every choosing strategy of a batch);
* ``propose(own, key, key_action, learner) -> (action (A,), leaf ())``: the action itself and the leaf that
  owns it; ``key`` is the strategy's own (the run's ask key folded with its index), ``key_action`` the key of
  LPPA's in-box sampling, so candidates drawn from it are shared with the choosing strategies.

and optionally takes part in the rest of the loop:

* ``split_due(own, learner, region) -> () bool``: whether leaf ``region``, just told a valid interaction, is
  to split now (``learner`` already holds the interaction and ``own`` its record); None: LPPA's trigger, more
  than ``split_threshold`` interactions sampled from the region since it was made (§6.4);
* ``cut(own, learner, region, dims, values, scores) -> (best (), admissible ())``: its choice among the
  candidate cuts of ``region`` (``splitting.CandidateScores`` of LPPA's local linear fits), its own smallest
  child and any other admissibility rule included; None: LPPA's predictability rule, the highest accuracy of
  the children, each owning at least ``min_child`` interactions (§6.4);
* ``no_cut(own, learner, region) -> own``: the run's own state after a split of ``region`` was due and no
  candidate was admissible (R-IAC: its leaf forgets its oldest quarter); None: unchanged, and the region is
  tried again at its next interaction;
* ``record(own, learner, action, region, row, error, valid) -> own``: after the interaction at memory ``row``
  was scored (``error``: the scaled prediction error, ``peers.prediction_error``; computed where some strategy
  of the tuple sets ``reads_error``);
* ``inherit(own, learner, region, children, dim, value) -> own``: what the two children of a split get;
* ``refit_due(own, learner) -> () bool`` and ``refit(own, learner) -> own``: work done only at some steps
  (ALP-GMM's mixture), run in one ``lax.cond`` over the batch, only for the runs that are due.

A strategy with state of its own gives ``init(params, config, n_bootstrap, cap) -> own`` (host-side, at
``learner.init``; ``cap``: the competence cap of the run's bootstrap, ``peers.common.competence_cap``) and
its default ``params`` (a value, passed to ``init``; ``learner.init(..., strategy_params={name: …})``
replaces it), with ``validate(params, config, n_loop)`` raising a ``ConfigError`` before any compile.  A
stateless rule gives none of these: its ``own`` is ``None``.  Every hook takes the strategy's own state
first and the learner state second, read-only (``memory``, ``regions``, ``latent_map``, ``scaler``,
``config``, ``params``, ``key``, ``t``).
"""
from __future__ import annotations

import dataclasses
from typing import Any, Callable

__all__ = ["Strategy"]

Hook = Callable[..., Any]


@dataclasses.dataclass(frozen=True)
class Strategy:
    """A strategy's name and hooks (the calling conventions: this module's doc).  Only ``name`` enters a
    configuration's digest and ``repr``."""

    name: str
    choose: Hook | None = dataclasses.field(default=None, repr=False)
    propose: Hook | None = dataclasses.field(default=None, repr=False)
    split_due: Hook | None = dataclasses.field(default=None, repr=False)
    cut: Hook | None = dataclasses.field(default=None, repr=False)
    no_cut: Hook | None = dataclasses.field(default=None, repr=False)
    record: Hook | None = dataclasses.field(default=None, repr=False)
    inherit: Hook | None = dataclasses.field(default=None, repr=False)
    refit_due: Hook | None = dataclasses.field(default=None, repr=False)
    refit: Hook | None = dataclasses.field(default=None, repr=False)
    init: Hook | None = dataclasses.field(default=None, repr=False)
    params: Any = dataclasses.field(default=None, repr=False)
    validate: Hook | None = dataclasses.field(default=None, repr=False)
    reads_error: bool = dataclasses.field(default=False, repr=False)

    def __post_init__(self):
        if not isinstance(self.name, str) or not self.name or "," in self.name or self.name != self.name.strip():
            raise ValueError(f"strategy name {self.name!r}: a non-empty name without commas or outer blanks")
        if (self.choose is None) == (self.propose is None):
            raise ValueError(f"strategy {self.name!r}: give exactly one of choose (a region) or propose (an action)")
        if (self.refit is None) != (self.refit_due is None):
            raise ValueError(f"strategy {self.name!r}: refit and refit_due come together")
        if self.init is None and any(h is not None for h in (self.record, self.inherit, self.no_cut, self.refit)):
            raise ValueError(f"strategy {self.name!r}: record, inherit, no_cut and refit update a state of its own: "
                             "give init")

    @property
    def stateful(self) -> bool:
        """Whether every run carries a state of this strategy's own (``LearnerState.strategy_state``)."""
        return self.init is not None
