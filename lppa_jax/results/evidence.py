"""A sweep's compact evidence (``evidence.npz``): what its verdicts, tables and mechanism columns are computed
from, small enough to commit where the full runs.npz is not.

It holds every array of runs.npz except the interaction memory's floats, which it replaces by what the rules
read of them, per memory row:

* ``memory_lifted`` (bool): the object was lifted (Δz > ``outcome.GRASP_LIFT_M``), the physical grasp;
* ``memory_far_side`` (bool): the approach lies on the far side of the object (``verdicts.far_side_share``
  at the reference world's object position, as the §9.4 rule reads it);

and, of the bootstrap rows alone, ``bootstrap_latent`` (R, b, L): their latent images (what the initial
boxes were drawn around; ``experiments.separability``);

and keeps the memory's small per-row arrays as they are (valid, scored, correct, region, family); the γ value
of each row (``memory_gamma``, where the estimator is traced) is left out: no rule or table reads it.  Beside
them, three 0-d strings: ``evidence_command`` (what made the sweep), ``evidence_source_sha256`` (the SHA-256
of the runs.npz it was made from, which that command remakes bit for bit on the same machine) and
``evidence_format``.

The file is an npz (``np.load`` reads it) whose members are LZMA-compressed with fixed member dates, so that
the same arrays give the same bytes.  ``load(directory)`` is the one reader: the evidence where a directory
has it, else runs.npz made compact on the fly, so that every rule reads the same keys whichever file is there.
"""
from __future__ import annotations

import json
import os
import shlex
import zipfile

import numpy as np

from lppa_jax.checkpoint import file_digest as sha256

__all__ = ["FILE", "FORMAT", "KEPT_MEMORY", "META", "compact", "write", "save", "held", "load", "sha256"]

FILE = "evidence.npz"
FORMAT = 2
# the memory's per-row arrays kept as they are
KEPT_MEMORY = ("memory_valid", "memory_scored", "memory_correct", "memory_region", "memory_family")
DERIVED_MEMORY = ("memory_lifted", "memory_far_side")
_ZIP_DATE = (1980, 1, 1, 0, 0, 0)
META = ("evidence_command", "evidence_source_sha256", "evidence_format")


def compact(arrays: dict) -> dict[str, np.ndarray]:
    """The evidence of a runs.npz's arrays (a dict of numpy arrays); an evidence dict is returned unchanged."""
    from lppa_jax.outcome import GRASP_LIFT_M
    from lppa_jax.results.verdicts.hand_claims import DEFAULT_OBJECT_XY, far_side_share

    if "memory_lifted" in arrays:
        return {k: v for k, v in arrays.items()
                if not k.startswith("memory_") or k in KEPT_MEMORY or k in DERIVED_MEMORY}
    out = {k: np.asarray(v) for k, v in arrays.items() if not k.startswith("memory_") or k in KEPT_MEMORY}
    if "memory_effect" in arrays:
        out["memory_lifted"] = np.asarray(arrays["memory_effect"])[..., 2] > GRASP_LIFT_M
    if "memory_actions" in arrays:
        out["memory_far_side"] = far_side_share(np.asarray(arrays["memory_actions"]), DEFAULT_OBJECT_XY)
    if "memory_latent" in arrays and "step_t" in arrays:
        out["bootstrap_latent"] = np.asarray(arrays["memory_latent"])[:, : int(np.asarray(arrays["step_t"])[0])]
    return out


def _command(directory: str) -> str:
    """The command of a sweep directory, from its config.json's argv, quoted as a shell reads it ('' where none
    is recorded)."""
    try:
        with open(os.path.join(directory, "config.json")) as f:
            argv = json.load(f).get("argv")
    except (OSError, ValueError):
        return ""
    return shlex.join(["python", "-m", "experiments.sweep", *map(str, argv)]) if isinstance(argv, list) else ""


def write(directory: str, arrays: dict | None = None) -> str:
    """Write ``directory``/evidence.npz from ``arrays`` (default: the directory's runs.npz); returns its path."""
    runs = os.path.join(directory, "runs.npz")
    if arrays is None:
        with np.load(runs) as z:
            arrays = {k: z[k] for k in z.files}
    out = compact(arrays)
    out["evidence_command"] = np.asarray(_command(directory))
    out["evidence_source_sha256"] = np.asarray(sha256(runs) if os.path.isfile(runs) else "")
    out["evidence_format"] = np.asarray(FORMAT)
    path = os.path.join(directory, FILE)
    save(path, out)
    return path


def save(path: str, arrays: dict) -> None:
    """Write ``arrays`` to ``path`` as an npz of LZMA-compressed members (the same arrays, the same bytes)."""
    tmp = path + ".tmp"
    with zipfile.ZipFile(tmp, "w", compression=zipfile.ZIP_LZMA) as zf:
        for key, value in arrays.items():
            info = zipfile.ZipInfo(key + ".npy", date_time=_ZIP_DATE)
            info.compress_type = zipfile.ZIP_LZMA
            with zf.open(info, "w", force_zip64=True) as f:
                np.lib.format.write_array(f, np.asanyarray(value), allow_pickle=False)
    os.replace(tmp, path)


def held(directory: str) -> bool:
    """Whether ``directory`` holds a sweep's arrays: its evidence.npz or its runs.npz."""
    return any(os.path.isfile(os.path.join(directory, name)) for name in (FILE, "runs.npz"))


def load(directory: str) -> dict[str, np.ndarray]:
    """The evidence of a sweep directory: its evidence.npz, else its runs.npz made compact (FileNotFoundError
    naming both where it has neither)."""
    for name in (FILE, "runs.npz"):
        path = os.path.join(directory, name)
        if os.path.isfile(path):
            with np.load(path) as z:
                return compact({k: z[k] for k in z.files})
    raise FileNotFoundError(f"{directory} holds neither {FILE} nor runs.npz")
