"""Every strategy beside the thesis's three, by name (``lppa_jax.peers.plugin.Peer``): the one place the learner
looks them up.  A name here must also be in ``lppa_jax.names.PEER_STRATEGIES`` (its id, the command line)."""
from __future__ import annotations

from lppa_jax.names import PEER_STRATEGIES
from lppa_jax.peers.hooks import ALPGMM, RIAC
from lppa_jax.peers.plugin import Peer

PEERS: dict[str, Peer] = {p.name: p for p in (RIAC, ALPGMM)}

if tuple(PEERS) != PEER_STRATEGIES:
    raise ImportError(f"peers.registry {tuple(PEERS)} and names.PEER_STRATEGIES {PEER_STRATEGIES} disagree")
