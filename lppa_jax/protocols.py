"""What a world is, at the bottom of the package: every layer above (the toy, control and robot worlds, the
driver) imports these and none of them is imported from here.

Two kinds of world, both batch first (actions (n, 5) -> ``Outcome`` with (n, …) fields):

* ``JaxWorld(execute)`` — pure JAX, ``execute(key, actions)``; the sweep's loop is a ``lax.scan`` around it
  (the toy and control worlds, ``worlds.toy.execute``, ``worlds.positive_control.execute``).
* ``HostWorld(execute)`` — a host callable, ``execute(call, actions numpy)``; ``call`` is the index of
  the world call (``driver.worlds.WorldCalls``), so a world that draws random numbers folds it into its key
  and a resumed sweep continues at the right call.  Any plain callable ``world(actions)`` (the robot world,
  whose physics is deterministic) is a host world that ignores the index (``as_world``).

And the two pieces every world path shares: an outcome in the learner's dtypes (``typed_outcome``), and
rows padded to a fixed width with copies of the first (``pad_rows``, ``in_chunks``): worlds whose every new
width is a compile (the IK planner, MJX) run at a few fixed widths and cut the padding off.
"""
from __future__ import annotations

import dataclasses
from typing import Callable

import jax
import jax.numpy as jnp
import numpy as np

from lppa_jax.outcome import Outcome


@dataclasses.dataclass(frozen=True)
class JaxWorld:
    """A pure JAX world: ``execute(key, actions (n, 5)) -> Outcome`` (batch first).

    ``setup_width``: None (default) runs each set-up call (test set, bootstrap) as one call of its own
    width.  An int W runs them in chunks of W rows through the same jitted function, the last chunk padded
    with copies of its first row and the padding cut off, all chunks with the call's key: for a world whose
    rows are independent and whose outcome does not depend on the key (the robot world on MJX, where every
    width is a compile of minutes on a CPU), so that set-up and loop share one compiled width."""

    execute: Callable
    setup_width: int | None = None


@dataclasses.dataclass(frozen=True)
class HostWorld:
    """A host world: ``execute(call: int, actions (n, 5) numpy) -> Outcome`` (batch first)."""

    execute: Callable


def as_world(world) -> JaxWorld | HostWorld:
    """``world`` itself if it is a ``JaxWorld`` or ``HostWorld``; a plain callable ``world(actions)`` as a
    ``HostWorld`` that ignores the call index."""
    if isinstance(world, (JaxWorld, HostWorld)):
        return world
    if not callable(world):
        raise TypeError(f"a world is a JaxWorld, a HostWorld or a callable world(actions); got {type(world).__name__}")
    return HostWorld(lambda call, actions: world(actions))


def typed_outcome(out) -> Outcome:
    """Any world's outcome (numpy or JAX fields, any dtypes) in the learner's dtypes, as JAX arrays."""
    cast = lambda x, dtype: None if x is None else jnp.asarray(x, dtype)     # a robot extra may be None
    return Outcome(effect=jnp.asarray(out.effect, jnp.float32), hand=cast(out.hand, jnp.float32),
                   contact=cast(out.contact, bool), contact_time=cast(out.contact_time, jnp.int32),
                   valid=jnp.asarray(out.valid, bool), lifted=cast(out.lifted, jnp.float32))


def pad_rows(x, total: int):
    """``x`` (n, …), n ≥ 1, with copies of its first row appended up to ``total`` rows (numpy in, numpy out;
    a JAX array in, a JAX array out, traceable)."""
    xp = np if isinstance(x, np.ndarray) else jnp
    n = x.shape[0]
    return x if total == n else xp.concatenate([x, xp.broadcast_to(x[:1], (total - n,) + x.shape[1:])])


def in_chunks(fn: Callable, width: int, *rows):
    """``fn(*rows)`` for row arrays of n rows, computed in calls of exactly ``width`` rows: the last call padded
    with copies of its first row (``pad_rows``) and the padding cut off, the pieces joined (numpy leaves).
    For a batch-first ``fn`` whose rows are independent and whose every new width is a compile."""
    rows = [np.asarray(x) for x in rows]
    n, pieces = rows[0].shape[0], []
    for start in range(0, n, width):
        k = min(width, n - start)
        padded = [pad_rows(x[start:start + k], width) for x in rows]
        pieces.append(jax.tree.map(lambda y, k=k: np.asarray(y)[:k], fn(*padded)))
    return jax.tree.map(lambda *xs: np.concatenate(xs), *pieces)
