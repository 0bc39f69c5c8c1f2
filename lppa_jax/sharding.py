"""The run axis over devices (docs/DESIGN.md, "Scale: sharding and hyper-parameter grids"): one ``Mesh``
axis ``"runs"``, ``NamedSharding`` on every array whose leading axis is the run axis, everything else
replicated.

The learner, the hand models and a pure-JAX world are written for one run and ``vmap``ped over runs, and
runs never exchange data, so sharding the leading axis is all it takes: ``jit`` partitions the same
programs over the devices (the one cross-run operation, "does any run need a split this step?", becomes
an all-reduce).  Nothing else in the driver changes, and a sharded sweep gives the same results as an
unsharded one (``tests/test_sharding.py``).

Several processes (multi-host): call ``initialize_distributed()`` first (it reads the standard
``JAX_COORDINATOR_ADDRESS`` / ``JAX_NUM_PROCESSES`` / ``JAX_PROCESS_ID`` variables); the mesh then spans
every process's devices and ``to_host`` gathers a sharded array on every process.
"""
from __future__ import annotations

import os

import jax
import numpy as np
from jax.sharding import Mesh, NamedSharding, PartitionSpec

RUNS = "runs"


def initialize_distributed() -> bool:
    """``jax.distributed.initialize()`` when the environment names a coordinator; True if it did."""
    if not os.environ.get("JAX_COORDINATOR_ADDRESS"):
        return False
    jax.distributed.initialize(
        coordinator_address=os.environ["JAX_COORDINATOR_ADDRESS"],
        num_processes=int(os.environ.get("JAX_NUM_PROCESSES", "1")),
        process_id=int(os.environ.get("JAX_PROCESS_ID", "0")),
    )
    return True


def mesh_size(n_runs: int, n_devices: int) -> int:
    """The most devices (≤ n_devices) over which n_runs split evenly."""
    return max(d for d in range(1, n_devices + 1) if n_runs % d == 0)


def run_mesh(n_runs: int, devices=None) -> Mesh | None:
    """A 1-D mesh over the most visible devices that divide ``n_runs`` evenly; None for one device."""
    devices = list(jax.devices() if devices is None else devices)
    n = mesh_size(n_runs, len(devices))
    if n == 1:
        return None
    return Mesh(np.asarray(devices[:n]), (RUNS,))


def _put(x, sharding):
    if jax.dtypes.issubdtype(getattr(x, "dtype", np.float32), jax.dtypes.prng_key):
        return jax.random.wrap_key_data(_put(jax.random.key_data(x), sharding))
    if jax.process_count() > 1:
        # Every process holds the same full value (the driver is deterministic): each supplies its slices.
        host = np.asarray(x)
        return jax.make_array_from_callback(host.shape, sharding, lambda index: host[index])
    return jax.device_put(x, sharding)


def shard_runs(tree, mesh: Mesh | None, n_runs: int):
    """Place every array leaf of ``tree`` — each must have the leading run axis ``n_runs`` — split over
    ``mesh``.  Arrays shared by all runs go through ``replicate``: which is which is said, never guessed."""
    if mesh is None or tree is None:
        return tree
    split = NamedSharding(mesh, PartitionSpec(RUNS))

    def place(x):
        if not hasattr(x, "shape"):
            return x
        if np.ndim(x) < 1 or x.shape[0] != n_runs:
            raise ValueError(f"shard_runs: a leaf of shape {tuple(x.shape)} has no leading run axis of {n_runs}; "
                             "replicate() is for arrays shared by all runs")
        return _put(x, split)

    return jax.tree.map(place, tree)


def replicate(tree, mesh: Mesh | None):
    """Place every array leaf of ``tree`` whole on every device of ``mesh`` (identity without a mesh)."""
    if mesh is None or tree is None:
        return tree
    whole = NamedSharding(mesh, PartitionSpec())
    return jax.tree.map(lambda x: _put(x, whole) if hasattr(x, "shape") else x, tree)


def to_host(x) -> np.ndarray:
    """A (possibly sharded, possibly multi-process) array as one numpy array on this host."""
    if isinstance(x, jax.Array) and not x.is_fully_addressable:
        from jax.experimental import multihost_utils

        return np.asarray(multihost_utils.process_allgather(x, tiled=True))
    return np.asarray(x)


def tree_to_host(tree):
    """``to_host`` of every leaf; one batched device-to-host copy when every leaf is addressable here."""
    leaves = jax.tree.leaves(tree)
    if all(not isinstance(x, jax.Array) or x.is_fully_addressable for x in leaves):
        return jax.tree.map(np.asarray, jax.device_get(tree))
    return jax.tree.map(to_host, tree)


def describe(mesh: Mesh | None) -> str:
    if mesh is None:
        return f"1 device ({jax.devices()[0].platform})"
    return f"{mesh.devices.size} devices ({mesh.devices.flat[0].platform}), run axis sharded"
