import jax
import jax.numpy as jnp
import numpy as np

from learner_fixtures import boot
from lppa_jax import regions as rg
from lppa_jax.worlds import toy
from lppa_jax.worlds.robot.task import REACH
from lppa_jax.bootstrap import bootstrap
from lppa_jax.worlds.robot.action import action_features_np as features_np
from lppa_jax.labels import Category, Family
from lppa_jax.worlds.robot.action import sample_actions


def test_bootstrap_names_grasp_and_matches_physical_categories():
    b = boot(0)
    fam = np.where(b.labels >= 0, b.region_family[np.maximum(b.labels, 0)], -1)
    used = b.labels >= 0
    assert not b.degenerate, b.note
    assert np.mean((fam[used] == Family.GRASP) == (b.categories[used] == Category.GRASP)) > 0.95
    assert set(b.region_family.tolist()) == {Family.PUSH, Family.GRASP}
    # the latent map is linear and its boxes bound their clusters
    lat = features_np(b.actions) @ b.matrix + b.offset
    jlat = np.asarray(rg.to_latent(rg.LatentMap(jnp.asarray(b.matrix), jnp.asarray(b.offset)), jnp.asarray(b.actions), REACH))
    np.testing.assert_allclose(lat, jlat, atol=1e-4)
    for r in range(2):
        z = lat[b.labels == r]
        assert np.all(z >= b.lo[r]) and np.all(z <= b.hi[r])


def test_bootstrap_degenerate_data_says_so():
    actions = sample_actions(jax.random.key(0), 300)
    out = jax.tree.map(np.asarray, toy.execute(jax.random.key(1), actions))
    pushes = np.asarray(out.lifted) < 0.05
    sub = jax.tree.map(lambda x: x[pushes], out)
    b = bootstrap(np.asarray(actions)[pushes], sub, world=REACH)
    assert b.degenerate and "no cluster raises the object" in b.note and b.cluster_sizes["grasp"] == 0
    few = jax.tree.map(lambda x: x[:5], out)
    b = bootstrap(np.asarray(actions)[:5], few, world=REACH)
    assert b.degenerate and "one region" in b.note and len(b.region_family) == 1


def test_assign_inside_and_nearest():
    reg = rg.make_regions(np.asarray([[0, 0], [2, 0]], np.float32), np.asarray([[1, 1], [3, 1]], np.float32),
                          np.asarray([0, 1]), [np.arange(3), np.arange(3, 5)], 4, 8, 8)
    f = jax.jit(jax.vmap(rg.assign, in_axes=(None, 0)))
    got = f(reg, jnp.asarray([[0.5, 0.5], [2.5, 0.5], [1.4, 0.5], [1.6, 0.5], [9.0, 9.0]]))
    np.testing.assert_array_equal(got, [0, 1, 0, 1, 1])
    np.testing.assert_array_equal(reg.members[1], [-1] * 6 + [3, 4])


def test_subtree_and_assign_among_a_subtree():
    """Slot 0 split into 2 (low x) and 3; 2 split into 4 and 5; slot 6 unused.  The two roots overlap at
    x in [1, 2], where plain ``assign`` prefers root 1; restricted to 0's subtree the point stays there."""
    reg = rg.make_regions(np.asarray([[0, 0], [1, 0]], np.float32), np.asarray([[2, 1], [3, 1]], np.float32),
                          np.asarray([0, 1]), [np.arange(3), np.arange(3, 5)], 7, 8, 8)
    lo = np.asarray([[0, 0], [1, 0], [0, 0], [1, 0], [0, 0], [0, 0.5], [0, 0]], np.float32)
    hi = np.asarray([[2, 1], [3, 1], [1, 1], [2, 1], [1, 0.5], [1, 1], [0, 0]], np.float32)
    reg = reg.replace(lo=jnp.asarray(lo), hi=jnp.asarray(hi),
                      parent=jnp.asarray([-1, -1, 0, 0, 2, 2, -1], jnp.int32),
                      used=jnp.asarray([1, 1, 1, 1, 1, 1, 0], bool), leaf=jnp.asarray([0, 1, 0, 1, 1, 1, 0], bool))
    masks = jax.jit(jax.vmap(rg.subtree, in_axes=(None, 0)))(reg, jnp.arange(7))
    want = np.zeros((7, 7), bool)
    for node, members in {0: [0, 2, 3, 4, 5], 1: [1], 2: [2, 4, 5], 3: [3], 4: [4], 5: [5], 6: []}.items():
        want[node, members] = True
    np.testing.assert_array_equal(masks, want)
    z = jnp.asarray([1.9, 0.2])                        # in 3 (child of 0) and deep inside root 1
    assert int(rg.assign(reg, z)) == 1
    assert int(jax.jit(rg.assign)(reg, z, masks[0])) == 3
    assert int(rg.assign(reg, jnp.asarray([0.5, 0.7]), masks[2])) == 5


def test_sample_in_box_inside_and_fallback():
    b = boot(0)
    lmap = rg.LatentMap(jnp.asarray(b.matrix), jnp.asarray(b.offset))
    f = jax.jit(jax.vmap(lambda k, lo, hi: rg.sample_in_box(k, lo, hi, lmap, REACH, 64)))
    keys = jax.random.split(jax.random.key(0), 3)
    lo = jnp.asarray([b.lo[0], [-0.5, -0.5], [50.0, 50.0]])
    hi = jnp.asarray([b.hi[0], [0.5, 0.5], [51.0, 51.0]])
    actions, found = f(keys, lo, hi)
    assert bool(found[0]) and bool(found[1]) and not bool(found[2])   # an unreachable box falls back
    z = rg.to_latent(lmap, actions, REACH)
    assert bool(rg.in_box(z[1], lo[1], hi[1]))
    assert np.all(np.isfinite(np.asarray(actions)))
