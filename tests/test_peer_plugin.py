"""A sixth strategy, added the way a contributor adds one: a ``Strategy`` value defined here and one public
call, ``registry.register``; no module of the package is patched.  "Busiest" always explores the leaf it has
sampled most (a deliberately dull rule, so that what it does is easy to check) and counts its asks in a state
of its own.  It runs in one jitted batch with LPPA, chooses by its own rule, leaves LPPA's row bit for bit as a
batch without it computes it, and runs through ``run_experiment`` and ``python -m experiments.sweep``."""
import dataclasses
import json

import jax
import jax.numpy as jnp
import numpy as np
import pytest
from flax import struct

from learner_fixtures import CONFIG, PARAMS, boot
from lppa_jax import experiment as ex, learner, registry
from lppa_jax.worlds import toy
from lppa_jax.learner.strategies import THESIS
from lppa_jax.strategy import Strategy


@struct.dataclass
class Asked:
    n: jax.Array            # () int32 interactions recorded (its own bookkeeping, to show record runs)


def busiest_leaf(own, key, state):
    """The leaf with the most interactions sampled since it was made (ties: the lowest slot)."""
    return jnp.argmax(jnp.where(state.regions.leaf, state.regions.n_sampled, -1)).astype(jnp.int32)


BUSIEST = Strategy("busiest", choose=busiest_leaf,
                   init=lambda params, config, n, cap: Asked(n=jnp.zeros((), jnp.int32)),
                   record=lambda own, state, action, region, row, error, valid: own.replace(n=own.n + 1))
# A stateless rule is one line: no state, no params, no init.
FIRST_LEAF = Strategy("first-leaf", choose=lambda own, key, state: jnp.argmax(state.regions.leaf).astype(jnp.int32))


@pytest.fixture
def registered():
    ids = [registry.register(BUSIEST), registry.register(FIRST_LEAF)]
    yield ids
    registry.unregister("busiest")
    registry.unregister("first-leaf")


def test_registering_names_the_strategy_for_the_whole_package(registered):
    assert registered == [len(registry.names()) - 2, len(registry.names()) - 1]
    assert registry.get("busiest") is BUSIEST
    with pytest.raises(ValueError, match="registered already"):
        registry.register(BUSIEST)
    with pytest.raises(ValueError, match="exactly one of choose"):
        Strategy("neither")


def test_a_sixth_strategy_runs_beside_lppa_in_one_jitted_batch(registered):
    config = dataclasses.replace(CONFIG, strategies=THESIS + (BUSIEST, FIRST_LEAF))
    params = dataclasses.replace(PARAMS, split_threshold=30)

    def batch(cfg, names):
        states = [learner.init(jax.random.key(0), cfg, boot(0), dataclasses.replace(params, strategy=cfg.index(n)))
                  for n in names]
        return jax.tree.map(lambda *xs: jnp.stack(xs), *states)

    ask, tell = jax.jit(learner.ask_runs), jax.jit(learner.tell_runs)
    world = jax.jit(jax.vmap(lambda key, a: toy.execute(key, a[None]), in_axes=(None, 0)))
    mixed = batch(config, ("lppa", "busiest", "first-leaf"))
    plain = batch(CONFIG, ("lppa",))
    for i in range(40):
        keys = jax.random.split(jax.random.key(i), 3)
        n_sampled, leaf = np.asarray(mixed.regions.n_sampled[1]), np.asarray(mixed.regions.leaf[1])
        first = int(np.argmax(np.asarray(mixed.regions.leaf[2])))
        actions, regions = ask(keys, mixed)
        assert int(regions[1]) == int(np.argmax(np.where(leaf, n_sampled, -1)))    # its own rule, every step
        assert int(regions[2]) == first
        outcome = jax.tree.map(lambda x: x[:, 0], world(jax.random.key(1000 + i), actions))
        mixed = tell(mixed, actions, regions, outcome)
        a, r = ask(keys[:1], plain)
        plain = tell(plain, a, r, jax.tree.map(lambda x: x[:1], outcome))
    assert np.asarray(mixed.strategy_state["busiest"].n).tolist() == [40, 40, 40]   # record ran for every row
    assert set(mixed.strategy_state) == {"busiest"}                              # the stateless rule holds none
    assert int(np.asarray(mixed.splits.n)[1]) >= 1                              # the plug-in's run split too
    # LPPA's row beside the plug-ins is LPPA without them, bit for bit
    old = plain.replace(key=jax.random.key_data(plain.key))
    new = mixed.replace(key=jax.random.key_data(mixed.key), strategy_state={})
    for (path, x), y in zip(jax.tree_util.tree_leaves_with_path(old), jax.tree.leaves(new)):
        np.testing.assert_array_equal(np.asarray(x)[0], np.asarray(y)[0], err_msg=jax.tree_util.keystr(path))


def test_a_registered_strategy_runs_through_run_experiment_and_the_sweep_command(registered, tmp_path):
    from experiments import sweep

    cfg = ex.ExperimentConfig(n_seeds=1, strategies=("lppa", "busiest"), n_interactions=200, n_bootstrap=120,
                              n_test=60, chunk=40, learner=CONFIG, params=PARAMS, hand=None)
    result = ex.run_experiment(cfg, ex.JaxWorld(toy.execute))
    assert result.run_strategy.tolist() == [0, registry.strategy_id("busiest")]
    assert int(np.asarray(result.states.strategy_state["busiest"].n)[1]) == 80
    assert list(ex.summarize(result)["strategies"]) == ["lppa", "busiest"]

    out = tmp_path / "sweep"
    code = sweep.main(["--world", "toy", "--strategies", "lppa,busiest", "--seeds", "1", "--interactions", "200",
                       "--bootstrap", "120", "--test", "60", "--chunk", "40", "--hand-interval", "0", "--no-figures",
                       "--out", str(out)])
    assert code in (0, None)
    summary = json.loads((out / "summary.json").read_text())
    assert list(summary["strategies"]) == ["lppa", "busiest"]
