"""A finished sweep's directory read back for comparisons: its verdicts.json, summary.json and the
options of config.json (``python -m experiments.compare``, ``experiments.robustness``). Reads files only."""
from __future__ import annotations

from pathlib import Path

from lppa_jax import formats
from lppa_jax.results import evidence
from lppa_jax.host import recorded_hardware


def _read(run_dir: Path, name: str) -> dict:
    path = run_dir / name
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    read = {"config.json": formats.read_config, "summary.json": formats.read_summary}.get(name, formats.read_json)
    return read(path)


def load(run_dir: str) -> dict:
    """{"verdicts", "summary", "args", "hardware"} of the sweep in ``run_dir`` (``hardware``: config.json's CPU
    and device, as a figure states them); a missing or malformed file raises FileNotFoundError / ValueError
    naming it."""
    d = Path(run_dir)
    if not d.is_dir():
        raise FileNotFoundError(f"{d}: no such sweep directory")
    missing = [name for name in ("config.json", "summary.json") if not (d / name).is_file()]
    if missing:
        raise FileNotFoundError(f"{d} is not a sweep directory: it lacks {' and '.join(missing)}")
    if not (d / "verdicts.json").is_file():     # python -m experiments.plot writes it from the sweep's arrays
        raise FileNotFoundError(f"{d / 'verdicts.json'}: no such file; " + (
            f"write it with python -m experiments.plot {d}" if evidence.held(str(d)) else
            f"nor runs.npz or {evidence.FILE} to compute it from"))
    verdicts, summary, config = (_read(d, name) for name in ("verdicts.json", "summary.json", "config.json"))
    return {"verdicts": verdicts, "summary": summary, "args": config.get("args", {}),
            "hardware": recorded_hardware(config)}
