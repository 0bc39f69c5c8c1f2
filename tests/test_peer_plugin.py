"""A sixth strategy added as a plug-in (lppa_jax/peers/plugin.py), the way a contributor adds one: a ``Peer`` with
its state and hooks, its name beside the others (here registered for the test only).  "Busiest" always explores
the leaf it has sampled most (a deliberately dull rule, so that what it does is easy to check).  It runs in
one vmapped batch with LPPA under ``jit``, chooses by its own rule, and leaves LPPA's row bit for bit as a
batch without it computes it."""
import dataclasses

import jax
import jax.numpy as jnp
import numpy as np
from flax import struct

from learner_fixtures import CONFIG, PARAMS, boot
from lppa_jax import learner, learner_config, names, toy_world
from lppa_jax.peers import registry
from lppa_jax.peers.plugin import Peer
from lppa_jax.regions import sample_in_box


@struct.dataclass
class BusiestState:
    asked: jax.Array        # () int32 interactions this peer chose (its own bookkeeping, to show record runs)


@dataclasses.dataclass(frozen=True)
class BusiestParams:
    pass


def ask_busiest(g, key, key_action, state):
    """The leaf with the most interactions sampled since it was made (ties: the lowest slot), an action in it."""
    region = jnp.argmax(jnp.where(state.regions.leaf, state.regions.n_sampled, -1)).astype(jnp.int32)
    action, _ = sample_in_box(key_action, state.regions.lo[region], state.regions.hi[region], state.latent_map,
                              state.config.world, state.config.sample_attempts)
    return action, region


BUSIEST = Peer(name="busiest", params=BusiestParams, ask=ask_busiest,
               record=lambda g, state, action, region, row, error, valid: g.replace(asked=g.asked + 1),
               init=lambda params, config, n, cap: BusiestState(asked=jnp.zeros((), jnp.int32)))


def test_a_sixth_strategy_is_one_plug_in(monkeypatch):
    busiest = len(names.STRATEGY_NAMES)                                  # its id: the next one
    monkeypatch.setitem(names.STRATEGY_IDS, "busiest", busiest)          # what a line in names.py gives it
    monkeypatch.setattr(learner_config, "PEER_STRATEGIES", names.PEER_STRATEGIES + ("busiest",))   # its validation
    monkeypatch.setitem(registry.PEERS, "busiest", BUSIEST)              # its registry line

    config = dataclasses.replace(CONFIG, peers=("busiest",))
    params = dataclasses.replace(PARAMS, split_threshold=30)

    def batch(cfg, ids):
        states = [learner.init(jax.random.key(0), cfg, boot(0), dataclasses.replace(params, strategy=s)) for s in ids]
        return jax.tree.map(lambda *xs: jnp.stack(xs), *states)

    ask, tell = jax.jit(learner.ask_runs), jax.jit(learner.tell_runs)
    world = jax.jit(jax.vmap(lambda key, a: toy_world.execute(key, a[None]), in_axes=(None, 0)))
    mixed, plain = batch(config, (names.STRATEGY_IDS["lppa"], busiest)), batch(CONFIG, (names.STRATEGY_IDS["lppa"],))
    for i in range(40):
        keys = jax.random.split(jax.random.key(i), 2)
        n_sampled, leaf = np.asarray(mixed.regions.n_sampled[1]), np.asarray(mixed.regions.leaf[1])
        actions, regions = ask(keys, mixed)
        assert int(regions[1]) == int(np.argmax(np.where(leaf, n_sampled, -1)))    # its own rule, every step
        outcome = jax.tree.map(lambda x: x[:, 0], world(jax.random.key(1000 + i), actions))
        mixed = tell(mixed, actions, regions, outcome)
        a, r = ask(keys[:1], plain)
        plain = tell(plain, a, r, jax.tree.map(lambda x: x[:1], outcome))
    assert np.asarray(mixed.peers["busiest"].asked).tolist() == [40, 40]     # record ran for every row
    # LPPA's row beside the plug-in is LPPA without it, bit for bit (the memory's error column aside)
    old = plain.replace(key=jax.random.key_data(plain.key))
    new = mixed.replace(key=jax.random.key_data(mixed.key), peers={}, memory=mixed.memory.replace(error=None))
    for (path, x), y in zip(jax.tree_util.tree_leaves_with_path(old), jax.tree.leaves(new)):
        np.testing.assert_array_equal(np.asarray(x)[0], np.asarray(y)[0], err_msg=jax.tree_util.keystr(path))
