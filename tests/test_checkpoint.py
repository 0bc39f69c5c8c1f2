"""lppa_jax.checkpoint: keep-last-2, atomic (tmp dir ignored), verified restore, fallback to the previous step."""
import os

import jax
import numpy as np
import pytest

from lppa_jax import checkpoint
from lppa_jax.checkpoint import CheckpointStore, NoCheckpointError


def _payload(step):
    return {"state": {"00000": np.full((4, 3), step, np.float32), "00001": np.arange(5, dtype=np.int32) + step,
                      "00002": np.asarray(step % 2 == 0)},
            "boot": {"0": {"labels": np.arange(7, dtype=np.int32)}}}


def _data_files(directory, step):
    out = []
    for root, _, files in os.walk(os.path.join(directory, str(step), "arrays")):
        out += [os.path.join(root, f) for f in files if "/d/" in os.path.join(root, f) + "/" or root.endswith("/d")]
    return [f for f in out if os.path.getsize(f) > 0]


def test_keeps_last_two_and_round_trips(tmp_path):
    store = CheckpointStore(str(tmp_path), keep=2)
    for step in (0, 40, 80):
        store.save(step, _payload(step), {"t": step, "notes": ["a"]})
    assert store.steps() == [40, 80]
    step, arrays, meta = store.restore_latest()
    assert step == 80 and meta["t"] == 80 and meta["notes"] == ["a"]
    for name, value in checkpoint._walk(_payload(80)):
        got = dict(checkpoint._walk(arrays))[name]
        assert got.dtype == value.dtype and np.array_equal(got, value), name


def test_partial_tmp_dir_is_not_a_checkpoint(tmp_path):
    """orbax writes <step>.orbax-checkpoint-tmp-* and renames it when complete: a killed write is ignored."""
    store = CheckpointStore(str(tmp_path), keep=2)
    store.save(40, _payload(40), {})
    os.makedirs(tmp_path / "80.orbax-checkpoint-tmp-1234" / "arrays")
    assert CheckpointStore(str(tmp_path)).steps() == [40]


@pytest.mark.parametrize("damage", ["truncate", "corrupt", "delete_meta"])
def test_damaged_newest_falls_back_to_previous(tmp_path, damage):
    store = CheckpointStore(str(tmp_path), keep=2)
    for step in (40, 80):
        store.save(step, _payload(step), {"t": step})
    if damage == "delete_meta":
        os.remove(tmp_path / "80" / "meta" / "metadata")
    else:
        files = _data_files(str(tmp_path), 80)
        assert files
        for f in files:
            size = os.path.getsize(f)
            with open(f, "r+b") as fh:
                if damage == "truncate":
                    fh.truncate(size // 2)
                else:
                    fh.seek(size // 2)
                    fh.write(bytes(reversed(fh.read(1) or b"\0")) + b"\xff" * 8)
    lines = []
    step, arrays, meta = CheckpointStore(str(tmp_path)).restore_latest(report=lines.append)
    assert step == 40 and meta["t"] == 40
    assert len(lines) == 1 and "checkpoint 80" in lines[0] and "\n" not in lines[0]
    # found by the manifest, before orbax read a byte (its failed reads print tracebacks from its I/O threads)
    assert ("other bytes than were written" if damage == "corrupt" else "written as") in lines[0], lines[0]


def test_a_manifest_of_sizes_alone_still_checks_sizes(tmp_path):
    """Steps written before the manifest held digests ({file: size}) are still checked by size."""
    import json

    store = CheckpointStore(str(tmp_path), keep=2)
    store.save(40, _payload(40), {"t": 40})
    path = tmp_path / "40" / checkpoint.MANIFEST
    path.write_text(json.dumps({name: size for name, (size, _) in json.loads(path.read_text()).items()}))
    assert CheckpointStore(str(tmp_path)).restore_latest(report=lambda _: None)[0] == 40
    f = _data_files(str(tmp_path), 40)[0]
    os.truncate(f, os.path.getsize(f) // 2)
    with pytest.raises(NoCheckpointError):
        CheckpointStore(str(tmp_path)).restore_latest(report=lambda _: None)


def test_no_usable_checkpoint_is_a_clear_error(tmp_path):
    store = CheckpointStore(str(tmp_path), keep=2)
    with pytest.raises(NoCheckpointError, match="no checkpoint"):
        store.restore_latest()
    store.save(40, _payload(40), {})
    os.remove(tmp_path / "40" / "meta" / "metadata")
    with pytest.raises(NoCheckpointError, match="no usable checkpoint"):
        CheckpointStore(str(tmp_path)).restore_latest(report=lambda _: None)


def test_flatten_unflatten_checks_shapes():
    tree = {"a": np.zeros((2, 3), np.float32), "b": (np.ones(4, np.int32),)}
    flat = checkpoint.flatten(tree)
    back = checkpoint.unflatten(jax.tree.map(lambda x: jax.ShapeDtypeStruct(x.shape, x.dtype), tree), flat)
    assert np.array_equal(back["b"][0], tree["b"][0])
    flat["00000"] = np.zeros((2, 4), np.float32)
    with pytest.raises(ValueError, match="needs"):
        checkpoint.unflatten(tree, flat)


def test_a_kill_while_the_manifest_is_written_leaves_the_step_usable(tmp_path):
    """The manifest is written after orbax's step is final: it goes beside and is renamed, so a kill leaves
    it whole or absent; one cut short (an empty file, as a SIGKILL left it before the rename) is ignored,
    orbax and the digest decide, and the step restores."""
    store = CheckpointStore(str(tmp_path), keep=2)
    store.save(40, _payload(40), {"t": 40})
    step_dir = tmp_path / "40"
    assert (step_dir / checkpoint.MANIFEST).is_file() and not (step_dir / (checkpoint.MANIFEST + ".tmp")).exists()
    (step_dir / checkpoint.MANIFEST).write_text("")                     # cut short
    lines = []
    step, arrays, meta = CheckpointStore(str(tmp_path)).restore_latest(report=lines.append)
    assert step == 40 and meta["t"] == 40 and lines == []
    assert np.array_equal(dict(checkpoint._walk(arrays))["state/00000"], _payload(40)["state"]["00000"])
