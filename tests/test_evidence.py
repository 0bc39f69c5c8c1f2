"""lppa_jax.results.evidence: a sweep's compact evidence gives every verdict and table number its runs.npz gives."""
import json
import shutil

import numpy as np
import pytest

from experiments import multiverse
from lppa_jax import formats
from lppa_jax.results import evidence
from lppa_jax.results import verdicts as V
from lppa_jax.outcome import GRASP_LIFT_M
from lppa_jax.results.verdicts.hand_claims import DEFAULT_OBJECT_XY, far_side_share



@pytest.fixture(scope="module")
def sweep(sweeps):
    return sweeps[0]             # the suite's tiny toy sweep (tests/conftest.py), with its runs.npz


@pytest.fixture(scope="module")
def full(sweep):
    with np.load(f"{sweep}/runs.npz") as z:
        return {k: z[k] for k in z.files}


def test_the_evidence_keeps_what_the_rules_read_and_drops_the_memory_floats(full):
    ev = evidence.compact(full)
    assert not {"memory_actions", "memory_latent", "memory_effect"} & set(ev)
    np.testing.assert_array_equal(ev["memory_lifted"], full["memory_effect"][..., 2] > GRASP_LIFT_M)
    np.testing.assert_array_equal(ev["memory_far_side"], far_side_share(full["memory_actions"], DEFAULT_OBJECT_XY))
    for key in ("step_lp", "step_family", "split_t", "test_error", "memory_correct", "region_used"):
        np.testing.assert_array_equal(ev[key], full[key])
    assert evidence.compact(ev) == ev                                   # compact twice: the same


def test_every_verdict_is_the_same_from_the_evidence(full, sweep):
    summary, config = formats.read_summary(sweep), formats.read_config(sweep)
    a = {cid: v.as_dict() for cid, _, v in V.all_verdicts(summary, full, config.get("world"))}
    b = {cid: v.as_dict() for cid, _, v in V.all_verdicts(summary, evidence.compact(full), config.get("world"))}
    assert a == b and len(a) >= 9


def test_write_load_and_the_multiverse_table_from_evidence_alone(tmp_path, full, sweep):
    source = sweep
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    for f in ("config.json", "summary.json", "runs.npz"):
        shutil.copy(f"{source}/{f}", sweep)
    path = evidence.write(str(sweep))
    with np.load(path) as z:
        assert str(z["evidence_source_sha256"]) == evidence.sha256(str(sweep / "runs.npz"))
        assert str(z["evidence_command"]).startswith("python -m experiments.sweep")
    with_runs = multiverse.judge_sweep(str(sweep))
    (sweep / "runs.npz").unlink()                                     # the record as committed: no runs.npz
    alone = multiverse.judge_sweep(str(sweep))
    assert json.dumps(with_runs["points"]) == json.dumps(alone["points"])
    assert evidence.load(str(sweep)).keys() == evidence.compact(full).keys() | set(evidence.META)


def test_far_side_flags_refuse_another_object_position(full):
    ev = evidence.compact(full)
    rows = np.arange(3)
    with pytest.raises(ValueError, match="far-side flags"):
        V.far_side_shares(ev, rows, (0.5, 0.5))


def test_a_directory_without_runs_is_named(tmp_path):
    with pytest.raises(FileNotFoundError, match="neither evidence.npz nor runs.npz"):
        evidence.load(str(tmp_path))
