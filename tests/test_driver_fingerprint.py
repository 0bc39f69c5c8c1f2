"""The driver's numbers do not move under a refactor: a tiny toy sweep on both drivers (fused scan and host
loop), K = 1 and K = 4, and runs killed after their first checkpoint and resumed, fingerprinted array by
array (SHA-256 of the bytes of every ``run_arrays`` entry, the test and hand errors, the final learner
states and LSTM parameters) against ``tests/data/driver_fingerprint.json``.

XLA's CPU kernels (the matrix products above all) are chosen for the host's vector units, so the floats that
pass through them (the LSTMs' parameters and errors, the latent projection, the test errors: ``CPU_SENSITIVE``)
differ in their last bits from one CPU kind to another, while every array the learner decides with (regions,
splits, choices, actions, effects, LP) is equal on every kind recorded.  So each CPU kind has its own
recording, and on a kind with none the test still asserts: the learner's arrays bit for bit, the
CPU-sensitive ones within a tolerance of the values in ``tests/data/driver_fingerprint_values.npz``.

The fingerprints were recorded before the split of ``experiment.py`` (one step function, driver
modules, the learner's ask / tell), under this suite's XLA flags (``tests/conftest.py``).  Bit-identity
holds for one jax / jaxlib version on one platform with the same XLA flags; elsewhere the test skips.  ``LPPA_RECORD_FINGERPRINT=1`` adds this machine's recording (for a CPU kind not yet
recorded, from code known to be right) and writes the values file where there is none; a change meant to change
the numbers replaces both files, with the reason in the commit.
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
from lppa_jax import experiment as ex, formats
from lppa_jax.worlds import toy
from lppa_jax.host import machine_cpu
from lppa_jax.hand.model import HandModelConfig

PATH = os.path.join(os.path.dirname(__file__), "data", "driver_fingerprint.json")
HAND = HandModelConfig(hidden_size=8, steps=10, batch_size=8, retrain_interval=40)
CFG = ex.ExperimentConfig(n_seeds=2, strategies=("lppa", "random"), n_interactions=200, n_bootstrap=120,
                          n_test=100, chunk=40, learner=CONFIG, params=PARAMS, hand=HAND)
RECORD = os.environ.get("LPPA_RECORD_FINGERPRINT") == "1"
# Arrays added after the recording: the open readings' switches (docs/design/learner.md, "Open readings"; the γ
# estimator and |LP| among them) and the chosen region's LP.  Every recorded array must still match bit for bit, which is how the readings' defaults
# are shown to leave a sweep as it was.
ADDED_SINCE_RECORDING = {"states.params.boot_weight", "states.params.gamma_clock", "states.params.lp_partial",
                         "states.params.sampling", "states.params.gamma_estimator", "states.params.lp_abs",
                         "run_arrays/step_lp_chosen"}


VALUES = os.path.join(os.path.dirname(__file__), "data", "driver_fingerprint_values.npz")
CPU_SENSITIVE = {"hand_error", "test_error", "run_arrays/hand_error", "run_arrays/test_error",
                 "run_arrays/memory_latent", "states.memory.latent"}
RTOL = 1e-3        # of each array's largest magnitude: last-bit differences compound to ~1e-6 of it; a changed formula
                   # moves these numbers by percent


def _cpu_sensitive(name: str) -> bool:
    return name in CPU_SENSITIVE or name.startswith("hand_params")


def _digest(x) -> dict:
    x = np.ascontiguousarray(np.asarray(x))
    return {"dtype": str(x.dtype), "shape": list(x.shape), "sha256": hashlib.sha256(x.tobytes()).hexdigest()[:20]}


def _arrays(result) -> dict:
    out = {f"run_arrays/{k}": np.asarray(v) for k, v in sorted(ex.run_arrays(result).items())}
    out["test_error"], out["hand_error"] = np.asarray(result.test_error), np.asarray(result.hand_error)
    states = result.states.replace(key=jax.random.key_data(result.states.key))
    for path, leaf in jax.tree_util.tree_leaves_with_path(states):
        out["states" + jax.tree_util.keystr(path)] = np.asarray(leaf)
    for path, leaf in jax.tree_util.tree_leaves_with_path(result.hand_params):
        out["hand_params" + jax.tree_util.keystr(path)] = np.asarray(leaf)
    return out


def _world(kind: str, cfg):
    return ex.JaxWorld(toy.execute) if kind == "scan" else toy.host_world(ex.world_key(cfg))


class Killed(Exception):
    pass


def _run(kind: str, k: int, resumed: bool, tmp_path) -> dict:
    cfg = dataclasses.replace(CFG, batch=k, checkpoint_every=40 if resumed else 0)
    if not resumed:
        return _arrays(ex.run_experiment(cfg, _world(kind, cfg)))

    def kill(done):
        if done >= 40:
            raise Killed

    with pytest.raises(Killed):
        ex.run_experiment(cfg, _world(kind, cfg), progress=kill, checkpoint_dir=str(tmp_path))
    return _arrays(ex.run_experiment(cfg, _world(kind, cfg), checkpoint_dir=str(tmp_path), resume=True,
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


def _mismatches(got: dict, cases: dict, keep=lambda name: True) -> list[str]:
    """What in ``got`` (case → name → digest) differs from one recording, among the names ``keep`` admits."""
    out = []
    for name, want in cases.items():
        # recorded under format 1's names (lppa_jax/formats.py: rot_tol is tilt_tol since format 2)
        want = {".".join(map(formats.current_name, key.split("."))): d for key, d in want.items()}
        if not (set(got[name]) - set(want) <= ADDED_SINCE_RECORDING and set(want) <= set(got[name])):
            out.append(f"{name}: arrays {sorted(set(got[name]) ^ set(want))}")
        out += [f"{name}: {key}" for key, d in want.items()
                if key in got[name] and keep(key) and got[name][key] != d]
    return out


def _far_from_values(arrays: dict) -> list[str]:
    """The CPU-sensitive arrays further than ``RTOL`` of their scale from the values file's."""
    with np.load(VALUES) as want:
        out = []
        for key in want.files:
            case, name = key.split("|")
            w, g = want[key], arrays[case][name]
            scale = float(np.nanmax(np.abs(w))) if w.size else 0.0
            if g.shape != w.shape or not np.allclose(g, w, rtol=0.0, atol=RTOL * max(scale, 1e-6), equal_nan=True):
                out.append(f"{case}: {name}")
        return out


def test_recordings_differ_only_in_the_cpu_sensitive_arrays(recorded):
    """What the tolerant comparison leaves to a tolerance is exactly what differs between the CPU kinds recorded."""
    if RECORD:
        pytest.skip("recording")
    assert len(recorded) >= 2
    for other in recorded[1:]:
        differ = {m.split(": ", 1)[1] for m in _mismatches(other["cases"], recorded[0]["cases"],
                                                          keep=lambda name: name not in ADDED_SINCE_RECORDING)}
        differ = {name for name in differ if not name.startswith("arrays ")}
        assert differ and all(_cpu_sensitive(name) for name in differ), sorted(differ)
    with np.load(VALUES) as values:
        assert {k.split("|")[1] for k in values.files} == {n for n in next(iter(recorded[-1]["cases"].values()))
                                                           if _cpu_sensitive(n)}


def test_record_or_compare(recorded, tmp_path_factory):
    """Every array equals one recording made on a CPU of some kind; on a CPU kind without one, every array but
    the CPU-sensitive ones equals a recording and those lie within ``RTOL`` of the values file's."""
    arrays = {name: _run(*case, tmp_path_factory.mktemp("ckpt")) for name, case in CASES.items()}
    got = {case: {name: _digest(x) for name, x in a.items()} for case, a in arrays.items()}
    if RECORD:
        with open(PATH) as f:
            doc = json.load(f)
        doc["recordings"].append({"cpu": machine_cpu(), "environment": _environment(), "cases": got})
        with open(PATH, "w") as f:
            json.dump(doc, f, indent=1, sort_keys=True)
        if not os.path.exists(VALUES):
            np.savez_compressed(VALUES, **{f"{case}|{name}": x for case, a in arrays.items()
                                           for name, x in a.items() if _cpu_sensitive(name)})
        pytest.skip(f"added a recording to {PATH}")
    here = [r for r in recorded if r["environment"] == _environment()]
    if not here:
        pytest.skip(f"fingerprints recorded under {[r['environment'] for r in recorded]}, not this environment")
    misses = [(r["cpu"], _mismatches(got, r["cases"])) for r in here]
    if any(not m for _, m in misses):
        return
    decided = [(r["cpu"], _mismatches(got, r["cases"], keep=lambda name: not _cpu_sensitive(name))) for r in here]
    assert any(not m for _, m in decided), "the learner's arrays equal no recording: " + "; ".join(
        f"{cpu}: {len(m)} differ, first {m[:3]}" for cpu, m in decided) + f" (this CPU: {machine_cpu()})"
    far = _far_from_values(arrays)
    assert not far, (f"this CPU ({machine_cpu()}) has no recording; the learner's arrays equal one, but "
                     f"{len(far)} CPU-sensitive arrays lie further than {RTOL} of their scale from the recorded "
                     f"values, first {far[:3]}")


def test_the_tolerance_passes_last_bits_and_catches_a_change():
    with np.load(VALUES) as values:
        arrays = {}
        for key in values.files:
            case, name = key.split("|")
            arrays.setdefault(case, {})[name] = values[key]
    assert not _far_from_values(arrays)
    nudged = {case: {name: np.nextafter(x, np.inf) for name, x in a.items()} for case, a in arrays.items()}
    assert not _far_from_values(nudged)
    case, name = "host K=1", "test_error"
    changed = {c: dict(a) for c, a in arrays.items()}
    changed[case][name] = arrays[case][name] * 1.01
    assert _far_from_values(changed) == [f"{case}: {name}"]
