"""The one loop step, ask → world → tell, used by both drivers (``run``), and the pure driver's chunk.

    states, hand, record = step(states, hand, run_keys, t, calls, execute)

The key numbering lives here and in ``worlds.WorldCalls``: interaction t of a run asks with
``fold_in(run_key, t)``; the step that starts at t is world call ``calls.loop(t)``, passed to ``execute``
explicitly (a resumed sweep passes the index of its step, nothing is written into a world).

With ``batch = K`` one step is K interactions per run: all K asked from the same learner states (keys folded
with t, t + 1, …, t + K − 1, as K single steps would use), the world runs all R·K actions in one call, and
the K outcomes are told in order, so memory time, hand rows and records stay per interaction.  An action
whose region an earlier outcome of its group split is credited to ``learner.current_leaf``.  K = 1 is the
thesis's one-at-a-time loop.

The pure driver traces ``step`` inside a ``lax.scan`` (``make_scan_chunk``); the host driver calls it in a
Python loop with jitted, timed halves (``ask_jit``, ``tell_jit``) around the host world.
"""
from __future__ import annotations

import functools
from typing import Callable

import jax
import jax.numpy as jnp

from lppa_jax import learner
from lppa_jax.driver.state import StepRecord
from lppa_jax.driver.worlds import WorldCalls
from lppa_jax.protocols import JaxWorld, typed_outcome
from lppa_jax.learner import LearnerState
from lppa_jax.outcome import Outcome


def ask_group(states: LearnerState, run_keys: jax.Array, t: jax.Array, k: int):
    """Every run's k interactions at memory times t … t + k − 1, all asked from the same states:
    (actions (R, k, 5), regions (R, k), records (R, k, …) without ``valid``)."""
    def at(tj):
        keys = jax.vmap(lambda key: jax.random.fold_in(key, tj))(run_keys)
        lp = jax.vmap(learner.family_lp)(states)
        region_lp = jax.vmap(learner.region_lp)(states)
        nonzero = jnp.any(region_lp != 0.0, axis=-1)
        actions, regions = learner.ask_runs(keys, states)
        family = jnp.take_along_axis(states.regions.family, regions[:, None], axis=1)[:, 0]
        chosen = jnp.take_along_axis(region_lp, regions[:, None], axis=1)[:, 0]
        return actions, regions, StepRecord(region=regions, family=family, lp=lp,
                                            valid=jnp.zeros_like(regions, bool), lp_nonzero=nonzero,
                                            lp_chosen=chosen)

    if k == 1:
        return jax.tree.map(lambda x: x[:, None], at(t))
    return jax.vmap(at, out_axes=1)(t + jnp.arange(k, dtype=jnp.int32))


def store_hand(hand: jax.Array | None, t: jax.Array, outcome_hand: jax.Array | None) -> jax.Array | None:
    """Write every run's hand trajectory of interaction t into memory row t (the row ``tell`` writes);
    nothing with hand models off (``hand`` None: a world need not report a hand at all)."""
    if hand is None:
        return None
    return hand.at[:, t].set(outcome_hand.astype(hand.dtype), mode="drop")


def tell_group(states: LearnerState, hand, t: jax.Array, actions: jax.Array, regions: jax.Array,
               outcome: Outcome):
    """Tell the k outcomes of ``ask_group`` ((R, k, …)) in order, storing each hand trajectory."""
    k = regions.shape[1]
    if k == 1:
        first = lambda x: x[:, 0]
        return (learner.tell_runs(states, first(actions), first(regions), jax.tree.map(first, outcome)),
                store_hand(hand, t, None if hand is None else outcome.hand[:, 0]))

    def one(carry, j):
        states, hand = carry
        at = lambda x: x[:, j]
        out = jax.tree.map(at, outcome)
        leaf = jax.vmap(learner.current_leaf)(states, at(actions), at(regions))
        states = learner.tell_runs(states, at(actions), leaf, out)
        return (states, store_hand(hand, t + j, out.hand)), None

    (states, hand), _ = jax.lax.scan(one, (states, hand), jnp.arange(k, dtype=jnp.int32))
    return states, hand


def step(states: LearnerState, hand, run_keys: jax.Array, t, calls: WorldCalls, execute: Callable,
         ask: Callable = ask_group, tell: Callable = tell_group):
    """One loop step of every run at memory time t: ask → world → tell.

    ``execute(call, actions (R, k, 5)) -> Outcome (R, k, …)``; ``ask`` / ``tell`` default to the traceable
    halves (the pure driver), the host driver passes them jitted.  Returns (states, hand, records (R, k)).
    """
    actions, regions, record = ask(states, run_keys, t, calls.batch)
    outcome = execute(calls.loop(t), actions)
    states, hand = tell(states, hand, t, actions, regions, outcome)
    return states, hand, record.replace(valid=outcome.valid)


def flat(tree):
    """(R, k, …) → (R·k, …): one world call for the group (rows run-major)."""
    return jax.tree.map(lambda x: x.reshape((-1,) + x.shape[2:]), tree)


def grouped(tree, k: int):
    """(R·k, …) → (R, k, …)."""
    return jax.tree.map(lambda x: x.reshape((-1, k) + x.shape[1:]), tree)


@functools.lru_cache(maxsize=8)
def make_scan_chunk(world: JaxWorld, calls: WorldCalls):
    """The pure driver: jit(chunk(states, run_keys, world_key, hand, ts) -> (states, hand, records)), a
    ``lax.scan`` of ``step`` over the group starts ts (every k-th memory time); records (G, R, k, …)."""

    def body(carry, t):
        states, run_keys, wkey, hand = carry

        def execute(call, actions):
            return grouped(typed_outcome(world.execute(jax.random.fold_in(wkey, call), flat(actions))), calls.batch)

        states, hand, record = step(states, hand, run_keys, t, calls, execute)
        return (states, run_keys, wkey, hand), record

    @jax.jit
    def chunk(states, run_keys, wkey, hand, ts):
        (states, _, _, hand), records = jax.lax.scan(body, (states, run_keys, wkey, hand), ts)
        return states, hand, records

    return chunk


ask_jit = jax.jit(ask_group, static_argnums=3)
tell_jit = jax.jit(tell_group)
