"""The tiny toy-world sweep of tests/learner_fixtures.py's sharded_sweep_config, run by each process of a ``jax.distributed`` group (or alone), for
tests/test_sharding.py.  Usage: python tests/multiprocess_sweep.py OUT.npz scan|host"""
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(__file__))
from lppa_jax.sharding import initialize_distributed  # noqa: E402

initialize_distributed()
import jax  # noqa: E402
from learner_fixtures import sharded_sweep_config  # noqa: E402
from lppa_jax import experiment as ex  # noqa: E402
from lppa_jax.worlds import toy

cfg = sharded_sweep_config()      # the 4-device test's config: its one-device run is this run's reference
world = ex.JaxWorld(toy.execute) if sys.argv[2] == "scan" else toy.host_world(ex.world_key(cfg))
result = ex.run_experiment(cfg, world)
print("process", jax.process_index(), "of", jax.process_count(), "devices", result.n_devices, flush=True)
if jax.process_index() == 0:
    np.savez(sys.argv[1], **{k: v for k, v in ex.run_arrays(result).items() if v.dtype.kind in "biuf"})
