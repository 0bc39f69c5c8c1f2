"""The versions of what a sweep writes (config.json, summary.json, checkpoints) and the one place where an
older version is read as the current one.

``FORMAT`` is written into config.json (``"format"``) and into every checkpoint's metadata.  Whatever reads
a sweep's files reads them through ``read_config`` / ``read_summary`` (or ``migrate_*`` on a dict already
loaded), and a checkpoint's configuration digest is checked by ``digest_matches``; nothing else in the
repository knows that an older format existed.

History:

1. (until 2026-12-22; no ``"format"`` field) The tilt tolerance was called ``rot_tol`` (config.json
   ``params``, ``args`` and grid texts, summary.json ``tolerance.rot_tol_rad`` and grid points, the flag
   ``--rot-tol``), although it bounds the tilt of the object's axis, not a rotation.  A checkpoint's digest
   was the ``repr`` of the configuration with exceptions: the peers' fields left out where no peer ran,
   ``readings`` where none was traced, a hand configuration's ``warm_steps`` while None.  config.json's
   ``args`` of sweeps before 2026-12-17 also held ``no_figures``, a choice of one invocation.
2. ``tilt_tol`` everywhere; the digest is the SHA-256 of the configuration as canonical JSON, every field
   in (so a field added since, such as the γ estimator's ``gamma_estimator`` and ``lp_abs``, or the
   strategies as values of the learner's configuration, changes every digest: a checkpoint written before it
   holds another state, and is refused as another configuration's).
"""
from __future__ import annotations

import dataclasses
import hashlib
import json
import re
from pathlib import Path

FORMAT = 2

# Names of format 1 → their names now.  The sweep's CLI still reads the old flag and grid names from them.
RENAMED = {"rot_tol": "tilt_tol"}
_RENAMED_KEYS = {"rot_tol_rad": "tilt_tol_rad"}      # summary.json's tolerance entry


def format_of(document: dict) -> int:
    return int(document.get("format", 1))


def current_name(name: str) -> str:
    """A parameter's name now, given its name in any format."""
    return RENAMED.get(name, name)


def _grid_text(text):
    """A ``--grid`` text with format 1's axis names renamed (``rot_tol=0.5,1`` → ``tilt_tol=0.5,1``)."""
    if not isinstance(text, str):
        return text
    for old, new in RENAMED.items():
        text = re.sub(rf"(?<![A-Za-z0-9_]){old}(?==)", new, text)
    return text


def _rename_keys(value, table: dict):
    """``value`` with every dict key in ``table`` renamed, at any depth."""
    if isinstance(value, dict):
        return {table.get(k, k): _rename_keys(v, table) for k, v in value.items()}
    if isinstance(value, list):
        return [_rename_keys(v, table) for v in value]
    return value


def migrate_config(config: dict) -> dict:
    """A config.json document of any format, as the current format writes it."""
    if format_of(config) >= FORMAT:
        return config
    out = dict(config)
    if isinstance(out.get("params"), dict):
        out["params"] = _rename_keys(out["params"], RENAMED)
    if isinstance(out.get("args"), dict):
        args = _rename_keys({k: v for k, v in out["args"].items() if k != "no_figures"}, RENAMED)
        if "grid" in args:
            args["grid"] = _grid_text(args["grid"])
        out["args"] = args
    out["format"] = FORMAT
    return out


def migrate_summary(summary: dict) -> dict:
    """A summary.json document of any format, as the current format writes it (format 1's tolerance
    entries ``rot_tol_rad`` and grid points ``rot_tol``, at whatever depth)."""
    if format_of(summary) >= FORMAT:
        return summary
    return {**_rename_keys(summary, {**RENAMED, **_RENAMED_KEYS}), "format": FORMAT}


def read_json(path) -> dict:
    """A sweep's other JSON file (verdicts.json …), a JSON object; ValueError naming it if it is not one."""
    return _read(path, Path(path).name)


def read_config(path) -> dict:
    """config.json at ``path`` (a file or a sweep directory), migrated; ValueError naming it if unreadable."""
    return migrate_config(_read(path, "config.json"))


def read_summary(path) -> dict:
    return migrate_summary(_read(path, "summary.json"))


def _read(path, name: str) -> dict:
    path = Path(path)
    path = path / name if path.is_dir() else path
    try:
        data = json.loads(path.read_text())
    except ValueError as err:
        raise ValueError(f"{path}: not valid JSON ({str(err).splitlines()[0]})") from None
    if not isinstance(data, dict):
        raise ValueError(f"{path}: not a sweep's {name} (a JSON object expected)")
    return data


# --- checkpoint digests ------------------------------------------------------------------------------

def _plain(value):
    """A configuration as JSON data: dataclasses as {field: value} (their ``repr=False`` fields left out),
    arrays as nested lists with their dtype."""
    if dataclasses.is_dataclass(value) and not isinstance(value, type):
        return {"__type__": type(value).__qualname__,
                **{f.name: _plain(getattr(value, f.name)) for f in dataclasses.fields(value) if f.repr}}
    if isinstance(value, (list, tuple)):
        return [_plain(v) for v in value]
    if isinstance(value, dict):
        return {str(k): _plain(v) for k, v in value.items()}
    if value is None or isinstance(value, (bool, int, float, str)):
        return value
    if hasattr(value, "dtype") and hasattr(value, "shape"):
        import numpy as np

        a = np.asarray(value)
        return {"dtype": str(a.dtype), "value": a.tolist()}
    return repr(value)


def config_digest(cfg, fmt: int = FORMAT) -> str:
    """What a checkpoint must have been written by: the configuration, whatever its checkpoint interval,
    digested as format ``fmt`` digested it."""
    cfg = dataclasses.replace(cfg, checkpoint_every=0)
    if fmt == 1:
        text = _repr_v1(cfg)
    else:
        text = json.dumps(_plain(cfg), sort_keys=True, separators=(",", ":"))
    return hashlib.sha256(text.encode()).hexdigest()[:16]


def digest_matches(meta: dict, cfg) -> bool:
    """Whether a checkpoint's metadata names this configuration, in the format it was written in."""
    return meta.get("config") == config_digest(cfg, int(meta.get("format", 1)))


_PEER_FIELDS_V1 = {"riac", "alpgmm", "peers", "riac_history"}
_RIAC_FIELDS_V1 = ["window", "p_random", "p_near_error", "near_spread"]   # RiacParams' fields in format 1
_PARAMS_AFTER_V1 = {"gamma_estimator", "lp_abs"}      # LearnerParams fields format 1's repr never held


def _repr_v1(cfg) -> str:
    """Format 1's digest text: ``repr`` as ``dataclasses`` wrote it for format 1's fields, with its exceptions
    (above), under format 1's names.  Format 1's configuration held the peers' parameters as two fields of
    the experiment (``riac``, ``alpgmm``), their names as the learner's ``peers`` and R-IAC's node history as
    the learner's ``riac_history``, where the strategies and their parameters are now."""
    from lppa_jax.hand.config import HandModelConfig
    from lppa_jax.learner.config import LearnerConfig, LearnerParams
    from lppa_jax.names import PEER_STRATEGIES

    resolved = cfg.resolved_learner()
    peers = tuple(s.name for s in resolved.strategies if s.name in PEER_STRATEGIES)
    skip = (set() if peers else _PEER_FIELDS_V1) | (set() if resolved.readings else {"readings"})
    riac, alpgmm = cfg.params_of("riac"), cfg.params_of("alpgmm")
    # format 1's R-IAC split at LPPA's trigger and held four fields; R-IAC's own split rule (its default since)
    # names its fields too, so that no format-1 checkpoint is taken for it
    v1_fields = _RIAC_FIELDS_V1 if riac.split_rule == "lppa" else [
        f.name for f in dataclasses.fields(riac) if f.name != "history"]
    v1_riac = "RiacParams(" + ", ".join(f"{name}={getattr(riac, name)!r}" for name in v1_fields) + ")"

    def text(obj, skip):
        def value(v):
            if isinstance(v, LearnerConfig):
                return text(v, skip)
            if isinstance(v, LearnerParams):       # format 1 held the sizes the reach's feature count now gives
                sizes = v.resolve(resolved)
                return text(dataclasses.replace(v, min_child=sizes.min_child, split_threshold=sizes.split_threshold),
                            _PARAMS_AFTER_V1)
            if isinstance(v, HandModelConfig) and v.warm_steps is None:
                return text(v, {"warm_steps"})
            return repr(v)

        def fields():
            for f in dataclasses.fields(obj):
                if not f.repr:
                    continue
                if isinstance(obj, LearnerConfig) and f.name == "world":   # format 1 held the reach's WorldConfig
                    yield "world", value(getattr(obj.world, "world", obj.world))
                elif isinstance(obj, LearnerConfig) and f.name == "strategies":
                    yield "peers", repr(tuple(s.name for s in obj.strategies if s.name in PEER_STRATEGIES))
                    yield "riac_history", repr(riac.history)
                elif f.name == "strategy_params" and not isinstance(obj, LearnerConfig):
                    yield "riac", v1_riac
                    yield "alpgmm", repr(alpgmm)
                else:
                    yield f.name, value(getattr(obj, f.name))
        return f"{type(obj).__qualname__}(" + ", ".join(f"{name}={v}" for name, v in fields() if name not in skip) + ")"

    out = text(cfg, skip)
    for old, new in RENAMED.items():
        out = out.replace(new, old)
    return out
