"""Checkpoints of the experiment state: orbax, atomic, keep the last few, verified.

    store = CheckpointStore(directory, keep=2)
    store.save(step, arrays, meta)           # arrays: nested {name: np.ndarray | dict}; meta: JSON-able dict
    step, arrays, meta = store.restore_latest(report=print)

* The payload is a nested dict of numpy arrays (no zero-size arrays: orbax refuses them) (the caller flattens its pytree; ``flatten`` /
  ``unflatten`` below do it against a template treedef) plus a JSON ``meta`` dict.  A flat dict round-trips
  through orbax without any knowledge of the caller's dataclasses, and PRNG keys travel as ``key_data``.
* Atomicity is orbax's: a step is written into ``<step>.orbax-checkpoint-tmp-*`` and renamed to ``<step>``
  when complete (finalisation), so a process killed mid-write leaves only a tmp directory that orbax
  ignores (and cleans up).  Saves are synchronous (``wait_until_finished``): when ``save`` returns the step
  is on disk.
* Integrity: ``meta["sha256"]`` is a digest of every array's name, dtype, shape and bytes, and each step's
  ``MANIFEST`` lists its files with their sizes and SHA-256 digests.  ``restore_latest`` tries the newest step
  first; a file missing, of another size or with other bytes than written (checked before orbax reads any),
  an orbax error or a digest mismatch is reported in one line and the previous step is tried.
  ``NoCheckpointError`` when none is usable.
"""
from __future__ import annotations

import contextlib
import hashlib
import json
import logging
import os
from typing import Callable

import numpy as np

CHECKSUM_KEY = "sha256"
MANIFEST = "lppa_files.json"   # in each step's directory: its files, their sizes and digests at the end of the save


class _DamagedMetadataNotice(logging.Filter):
    """Drops orbax's "Failed to json parse Metadata file" log record: orbax reads a damaged step's
    ``_CHECKPOINT_METADATA`` and carries on; whether the step is usable is this store's one-line report
    (the manifest's sizes and digests, then the arrays' digest), so the record is a second, misleading one."""

    def filter(self, record: logging.LogRecord) -> bool:
        return not record.getMessage().startswith("Failed to json parse Metadata file")


@contextlib.contextmanager
def _quiet_metadata():
    logger, notice = logging.getLogger("absl"), _DamagedMetadataNotice()
    logger.addFilter(notice)
    try:
        yield
    finally:
        logger.removeFilter(notice)


class NoCheckpointError(RuntimeError):
    """No usable checkpoint in the directory (the message says why, in one line)."""


def _walk(tree, prefix=""):
    """(name, array) for every leaf of a nested dict of arrays, names "a/b/c", sorted."""
    for key in sorted(tree):
        value = tree[key]
        if isinstance(value, dict):
            yield from _walk(value, f"{prefix}{key}/")
        else:
            yield f"{prefix}{key}", value


def _to_numpy(tree):
    return {k: _to_numpy(v) if isinstance(v, dict) else np.asarray(v) for k, v in tree.items()}


def digest(arrays: dict) -> str:
    """sha256 over the names, dtypes, shapes and bytes of a nested dict of arrays."""
    h = hashlib.sha256()
    for name, value in _walk(arrays):
        a = np.ascontiguousarray(value)
        h.update(f"{name}|{a.dtype.str}|{a.shape}|".encode())
        h.update(a.tobytes())
    return h.hexdigest()


def file_digest(path: str) -> str:
    """The SHA-256 of a file's bytes (hex), read a MiB at a time."""
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


def flatten(tree) -> dict[str, np.ndarray]:
    """Pytree -> {"00000": leaf, ...} in treedef order (numpy)."""
    import jax

    leaves = jax.tree_util.tree_leaves(tree)
    return {f"{i:05d}": np.asarray(x) for i, x in enumerate(leaves)}


def unflatten(template, arrays: dict[str, np.ndarray]):
    """Inverse of ``flatten`` against a template of the same structure; shapes and dtypes are checked."""
    import jax

    leaves, treedef = jax.tree_util.tree_flatten(template)
    if len(arrays) != len(leaves):
        raise ValueError(f"checkpoint has {len(arrays)} arrays, the experiment state {len(leaves)}")
    out = []
    for i, ref in enumerate(leaves):
        a = np.asarray(arrays[f"{i:05d}"])
        if a.shape != tuple(np.shape(ref)) or a.dtype != np.dtype(ref.dtype):
            raise ValueError(f"checkpoint array {i}: {a.dtype}{a.shape} but the state needs {ref.dtype}{tuple(np.shape(ref))}")
        out.append(a)
    return treedef.unflatten(out)


class CheckpointStore:
    """An orbax ``CheckpointManager`` over ``directory`` keeping the last ``keep`` steps."""

    def __init__(self, directory: str, keep: int = 2):
        import orbax.checkpoint as ocp

        self._ocp = ocp
        self.directory = os.path.abspath(directory)
        with _quiet_metadata():
            self.manager = ocp.CheckpointManager(
                self.directory,
                options=ocp.CheckpointManagerOptions(max_to_keep=keep, create=True, enable_async_checkpointing=False),
                item_names=("arrays", "meta"),
            )

    def steps(self) -> list[int]:
        with _quiet_metadata():
            self.manager.reload()
            return sorted(self.manager.all_steps())

    def save(self, step: int, arrays: dict[str, np.ndarray], meta: dict) -> None:
        ocp = self._ocp
        meta = dict(meta, **{CHECKSUM_KEY: digest(arrays), "step": int(step)})
        with _quiet_metadata():
            if int(step) in self.manager.all_steps():   # e.g. a damaged step being rewritten after a fallback
                self.manager.delete(int(step))
            self.manager.save(int(step), args=ocp.args.Composite(arrays=ocp.args.StandardSave(arrays),
                                                                 meta=ocp.args.JsonSave(meta)), force=True)
            self.manager.wait_until_finished()
        self._write_manifest(int(step))

    def _files(self, step: int) -> dict[str, str]:
        """Each file of the step (relative path) → its full path."""
        root = os.path.join(self.directory, str(step))
        return {os.path.relpath(os.path.join(d, f), root): os.path.join(d, f)
                for d, _, names in os.walk(root) for f in names if f not in (MANIFEST, MANIFEST + ".tmp")}

    def _write_manifest(self, step: int) -> None:
        """Every file of the finished step with its size and SHA-256, beside them (``MANIFEST``), so that a
        missing, truncated or altered file is found before orbax reads it (orbax's failed reads leave its I/O
        threads printing "Event loop is closed" tracebacks after the error is caught)."""
        root = os.path.join(self.directory, str(step))
        if os.path.isdir(root):      # written beside and renamed: a kill leaves the whole manifest or none
            files = {name: [os.path.getsize(path), file_digest(path)] for name, path in self._files(step).items()}
            tmp = os.path.join(root, MANIFEST + ".tmp")
            with open(tmp, "w") as f:
                json.dump(files, f)
            os.replace(tmp, os.path.join(root, MANIFEST))

    def _check_manifest(self, step: int) -> None:
        path = os.path.join(self.directory, str(step), MANIFEST)
        if not os.path.isfile(path):        # not written (yet): orbax and the digest decide
            return
        try:
            with open(path) as f:
                written = json.load(f)
        except ValueError:                  # a manifest cut short by a kill (before it was written atomically):
            return                          # the step is orbax's finished step; orbax and the digest decide
        if not isinstance(written, dict):
            return
        found = self._files(step)
        for name, entry in written.items():
            size, sha = (entry, None) if isinstance(entry, int) else entry   # a size alone: a manifest of the first format
            now = os.path.getsize(found[name]) if name in found else None
            if now != size:
                now = "missing" if now is None else f"{now} bytes"
                raise ValueError(f"file {name} is {now}, written as {size} bytes (truncated or damaged files)")
            if sha is not None and file_digest(found[name]) != sha:
                raise ValueError(f"file {name} holds other bytes than were written (damaged files)")

    def restore(self, step: int) -> tuple[dict[str, np.ndarray], dict]:
        """One step, verified; raises on any problem."""
        ocp = self._ocp
        self._check_manifest(int(step))
        with _quiet_metadata():
            got = self.manager.restore(int(step), args=ocp.args.Composite(arrays=ocp.args.StandardRestore(),
                                                                          meta=ocp.args.JsonRestore()))
        arrays = _to_numpy(dict(got["arrays"]))
        meta = dict(got["meta"])
        if meta.get(CHECKSUM_KEY) != digest(arrays):
            raise ValueError("checksum mismatch (truncated or corrupted files)")
        return arrays, meta

    def restore_meta(self, step: int) -> dict:
        """One step's ``meta`` alone (its arrays unread, unverified); raises on any problem."""
        ocp = self._ocp
        with _quiet_metadata():
            return dict(self.manager.restore(int(step), args=ocp.args.Composite(meta=ocp.args.JsonRestore()))["meta"])

    def restore_latest(self, report: Callable[[str], None] = print, check: Callable | None = None):
        """(step, arrays, meta) of the newest usable step; ``check(arrays, meta)`` may raise to reject one."""
        steps = self.steps()
        if not steps:
            raise NoCheckpointError(f"no checkpoint in {self.directory}")
        for step in reversed(steps):
            try:
                arrays, meta = self.restore(step)
                if check is not None:
                    check(arrays, meta)
                return step, arrays, meta
            except Exception as err:  # noqa: BLE001 — any failure means: not usable, try the previous one
                msg = str(err).strip().splitlines()[0][:200] if str(err).strip() else type(err).__name__
                report(f"warning: checkpoint {step} in {self.directory} is unusable ({type(err).__name__}: {msg}); "
                       f"trying the previous one")
        raise NoCheckpointError(f"no usable checkpoint in {self.directory} (tried steps {', '.join(map(str, steps))})")

    def close(self) -> None:
        self.manager.close()
