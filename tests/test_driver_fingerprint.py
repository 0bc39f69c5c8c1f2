"""The driver's numbers do not move under a refactor: a tiny toy sweep on both drivers (fused scan and host
loop), K = 1 and K = 4, and runs killed after their first checkpoint and resumed, fingerprinted array by
array (SHA-256 of the bytes of every ``run_arrays`` entry, the test and hand errors, the final learner
states and LSTM parameters) against ``tests/data/driver_fingerprint.json``.

The fingerprints were recorded before the split of ``experiment.py`` (one step function, driver
modules, the learner's ask / tell), under this suite's XLA flags (``tests/conftest.py``).  Bit-identity
holds for one jax / jaxlib version on one platform with the same XLA flags; elsewhere the test skips.  ``LPPA_RECORD_FINGERPRINT=1`` adds this machine's recording (for a CPU kind not yet
recorded, from code known to be right; a change meant to change the numbers replaces them all, with the reason
in the commit).
"""
import dataclasses
import hashlib
import json
import os
import platform

import jax
import jaxlib
import numpy as np
import pytest

from learner_fixtures import CONFIG, PARAMS
from lppa_jax import experiment as ex, formats, toy_world
from lppa_jax.driver.build import machine_cpu
from lppa_jax.hand_model import HandModelConfig

PATH = os.path.join(os.path.dirname(__file__), "data", "driver_fingerprint.json")
HAND = HandModelConfig(hidden_size=8, steps=10, batch_size=8, retrain_interval=40)
CFG = ex.ExperimentConfig(n_seeds=2, strategies=("lppa", "random"), n_interactions=200, n_bootstrap=120,
                          n_test=100, chunk=40, learner=CONFIG, params=PARAMS, hand=HAND)
RECORD = os.environ.get("LPPA_RECORD_FINGERPRINT") == "1"
# Arrays added after the recording: the open readings' switches (docs/design/learner.md, "Open readings") and the
# chosen region's LP.  Every recorded array must still match bit for bit, which is how the readings' defaults
# are shown to leave a sweep as it was.
ADDED_SINCE_RECORDING = {"states.params.boot_weight", "states.params.gamma_clock", "states.params.lp_partial",
                         "states.params.sampling", "run_arrays/step_lp_chosen"}


def _digest(x) -> dict:
    x = np.ascontiguousarray(np.asarray(x))
    return {"dtype": str(x.dtype), "shape": list(x.shape), "sha256": hashlib.sha256(x.tobytes()).hexdigest()[:20]}


def _fingerprint(result) -> dict:
    out = {f"run_arrays/{k}": _digest(v) for k, v in sorted(ex.run_arrays(result).items())}
    out["test_error"], out["hand_error"] = _digest(result.test_error), _digest(result.hand_error)
    states = result.states.replace(key=jax.random.key_data(result.states.key))
    for path, leaf in jax.tree_util.tree_leaves_with_path(states):
        out["states" + jax.tree_util.keystr(path)] = _digest(leaf)
    for path, leaf in jax.tree_util.tree_leaves_with_path(result.hand_params):
        out["hand_params" + jax.tree_util.keystr(path)] = _digest(leaf)
    return out


def _world(kind: str, cfg):
    return ex.JaxWorld(toy_world.execute) if kind == "scan" else toy_world.host_world(ex.world_key(cfg))


class Killed(Exception):
    pass


def _run(kind: str, k: int, resumed: bool, tmp_path) -> dict:
    cfg = dataclasses.replace(CFG, batch=k, checkpoint_every=40 if resumed else 0)
    if not resumed:
        return _fingerprint(ex.run_experiment(cfg, _world(kind, cfg)))

    def kill(done):
        if done >= 40:
            raise Killed

    with pytest.raises(Killed):
        ex.run_experiment(cfg, _world(kind, cfg), progress=kill, checkpoint_dir=str(tmp_path))
    return _fingerprint(ex.run_experiment(cfg, _world(kind, cfg), checkpoint_dir=str(tmp_path), resume=True,
                                          report=lambda line: None))


CASES = {"scan K=1": ("scan", 1, False), "host K=1": ("host", 1, False), "scan K=4": ("scan", 4, False),
         "host K=4": ("host", 4, False), "scan K=1 resumed": ("scan", 1, True), "host K=4 resumed": ("host", 4, True)}


def _environment() -> dict:
    return {"jax": jax.__version__, "jaxlib": jaxlib.__version__, "machine": platform.machine(),
            "backend": jax.default_backend(), "xla_flags": os.environ.get("XLA_FLAGS", "")}


@pytest.fixture(scope="module")
def recorded():
    if RECORD:
        return None
    with open(PATH) as f:
        return json.load(f)["recordings"]


def _mismatches(got: dict, cases: dict) -> list[str]:
    out = []
    for name, want in cases.items():
        # recorded under format 1's names (lppa_jax/formats.py: rot_tol is tilt_tol since format 2)
        want = {".".join(map(formats.current_name, key.split("."))): d for key, d in want.items()}
        if not (set(got[name]) - set(want) <= ADDED_SINCE_RECORDING and set(want) <= set(got[name])):
            out.append(f"{name}: arrays {sorted(set(got[name]) ^ set(want))}")
        out += [f"{name}: {key}" for key, d in want.items() if key in got[name] and got[name][key] != d]
    return out


def test_record_or_compare(recorded, tmp_path_factory):
    """Every array equals one recording made on a CPU of some kind (XLA compiles for the host's vector
    units: on an AVX-512 Xeon the LSTMs' parameters, the latent projection and the test errors differ from
    the first recording in their last bits, everything else is equal; each kind has its own recording)."""
    got = {name: _run(*case, tmp_path_factory.mktemp("ckpt")) for name, case in CASES.items()}
    if RECORD:
        with open(PATH) as f:
            doc = json.load(f)
        doc["recordings"].append({"cpu": machine_cpu(), "environment": _environment(), "cases": got})
        with open(PATH, "w") as f:
            json.dump(doc, f, indent=1, sort_keys=True)
        pytest.skip(f"added a recording to {PATH}")
    here = [r for r in recorded if r["environment"] == _environment()]
    if not here:
        pytest.skip(f"fingerprints recorded under {[r['environment'] for r in recorded]}, not this environment")
    misses = [(r["cpu"], _mismatches(got, r["cases"])) for r in here]
    assert any(not m for _, m in misses), "equal to no recording: " + "; ".join(
        f"{cpu}: {len(m)} differ, first {m[:3]}" for cpu, m in misses) + f" (this CPU: {machine_cpu()})"
