"""Shared pieces of the figure modules: loading a sweep directory, the skip signal, colours."""
from __future__ import annotations

import dataclasses
import io
import os
import shlex
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from lppa_jax import formats  # noqa: E402
from lppa_jax.results import evidence
from lppa_jax.host import recorded_hardware, utc_now  # noqa: E402
from lppa_jax.labels import Family  # noqa: E402
from lppa_jax.results.verdicts import strategy_rows  # noqa: E402,F401

DPI = 100
FAMILY_COLOURS = {Family.PUSH: "tab:red", Family.GRASP: "tab:green", -1: "tab:gray"}   # thesis: red push, green grasp
FAMILY_NAMES = {Family.PUSH: "push", Family.GRASP: "grasp", -1: "miss/invalid"}
STRATEGY_COLOURS = {"lppa": "tab:blue", "random": "tab:gray", "variance": "tab:orange", "riac": "tab:purple",
                    "alpgmm": "tab:brown"}


class Skip(Exception):
    """A figure that cannot be drawn from these files; the message says why (one line)."""


@dataclasses.dataclass
class Run:
    """The files of one sweep directory."""

    path: Path
    config: dict
    summary: dict
    arrays: dict

    def need(self, *keys: str) -> None:
        missing = [k for k in keys if k not in self.arrays]
        if missing:
            raise Skip(f"runs.npz lacks {', '.join(missing)}" if "memory_lifted" not in self.arrays else
                       f"needs {', '.join(missing)} of runs.npz, which this record keeps only as its evidence "
                       f"(its command remakes it)")

    @property
    def world(self) -> str:
        return str(self.config.get("world", "robot"))

    def single_run(self) -> int:
        """Row of the single run shown in Figs. 8.2–8.6: LPPA, lowest seed."""
        rows = strategy_rows(self.arrays, "lppa") if "run_strategy" in self.arrays else np.array([])
        if rows.size == 0:
            raise Skip("no LPPA run in runs.npz")
        return int(rows[0])

    @property
    def n_bootstrap(self) -> int:
        return int(self.arrays["step_t"][0]) if "step_t" in self.arrays else int(self.config.get("bootstrap", 500))


def load_run(path) -> Run:
    path = Path(path)
    if not path.is_dir():
        raise FileNotFoundError(f"no such sweep directory: {path}")
    files = {n: path / n for n in ("config.json", "summary.json")}
    missing = [n for n, p in files.items() if not p.is_file()]
    if not evidence.held(str(path)):
        missing.append(f"runs.npz or {evidence.FILE}")
    if missing:
        raise FileNotFoundError(f"{path} is not a sweep directory: missing {', '.join(missing)}")
    if (path / "runs.npz").is_file():       # every array; a committed record keeps only its evidence
        with np.load(path / "runs.npz", allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    else:
        arrays = evidence.load(str(path))
    return Run(path, formats.read_config(files["config.json"]), formats.read_summary(files["summary.json"]), arrays)


def provenance(run: Run) -> str:
    """The line every figure of a sweep carries: the command that made its files, the hardware they were
    computed on and the date the sweep finished (config.json's ``argv``, ``host_cpu``, ``device``;
    summary.json's ``timing.finished``, recorded since 2026-12-24; what a sweep did not record is said)."""
    cfg, timing = run.config, run.summary.get("timing", {})
    argv = cfg.get("argv")
    command = _command("python -m experiments.sweep", argv) if argv is not None else "command not recorded"
    if timing.get("resumed_from") is not None:
        command += f" (resumed from t = {timing['resumed_from']})"
    return f"{command} · {recorded_hardware(cfg)} · {timing.get('finished', 'date not recorded')}"


def command_provenance(prog: str, argv, hardware: str) -> str:
    """The provenance line of a figure a command draws directly: ``prog`` and its arguments, the hardware
    (e.g. ``lppa_jax.host.machine_cpu()``), now."""
    return f"{_command(prog, argv)} · {hardware} · {utc_now()}"


def _command(prog: str, argv) -> str:
    return " ".join([prog, *(shlex.quote(str(a)) for a in argv)])


STAMP_POINTS = 5      # the provenance line's type size


def stamp_lines(fig, line: str) -> list[str]:
    """``line`` broken at its spaces into lines that each fit the figure's width at the stamp's type size
    (an average character is taken as 0.6 of the type size wide), so that a narrow figure shows all of it."""
    import textwrap

    width = max(20, int(0.98 * fig.get_figwidth() * 72 / (0.6 * STAMP_POINTS)))
    return textwrap.wrap(line, width, break_long_words=True, break_on_hyphens=False) or [""]


def stamp(fig, line: str) -> float:
    """``line`` in small grey type along the figure's bottom edge, wrapped to its width and right-aligned;
    returns the height it takes, as a fraction of the figure's."""
    lines = stamp_lines(fig, line)
    fig.text(0.995, 0.004, "\n".join(lines), ha="right", va="bottom", fontsize=STAMP_POINTS, color="0.4",
             linespacing=1.15)
    return len(lines) * 1.15 * STAMP_POINTS / (72 * fig.get_figheight())


def save(fig, path, line: str, caption: str | None = None, dpi: int = DPI) -> None:
    """Lay out, write and close ``fig`` with its provenance ``line`` (``provenance(run)``,
    ``command_provenance``); ``caption``: a small note under the axes (one or two lines)."""
    stamp_height = stamp(fig, line)
    if caption:
        fig.text(0.5, 0.035 + max(0.0, stamp_height - 0.03), caption, ha="center", va="bottom", fontsize=6.5)
    bottom = (0.12 if caption else 0.035) + max(0.0, stamp_height - 0.03)
    fig.tight_layout(rect=(0, bottom, 1, 1))
    write_png(fig, path, dpi)
    plt.close(fig)


def write_png(fig, path, dpi: int = DPI) -> None:
    """``fig`` as a palette PNG (a path ending in .png; any other format as matplotlib writes it)."""
    if not str(path).lower().endswith(".png"):
        fig.savefig(path, dpi=dpi)
        return
    buf = io.BytesIO()
    fig.savefig(buf, format="png", dpi=dpi)
    buf.seek(0)
    from PIL import Image

    with Image.open(buf) as image:
        palette_png(image, path)


def palette_png(image, path) -> None:
    """Write ``image`` to ``path`` as a PNG of at most 256 colours: about a third of the size of matplotlib's
    RGBA PNG for these figures, with a mean channel error under 0.3 of 255 (white stays white; no dither)."""
    from PIL import Image

    rgb = image.convert("RGB")
    tmp = f"{path}.tmp"   # moved into place: a figure linked to another record's copy is replaced, not written through
    rgb.quantize(256, method=Image.Quantize.MAXCOVERAGE, kmeans=2, dither=Image.Dither.NONE).save(
        tmp, format="PNG", optimize=True)
    os.replace(tmp, path)


def band(ax, t, mean, std, colour, label):
    t, mean, std = (np.asarray(x, dtype=float) for x in (t, mean, std))
    ax.plot(t, mean, "s-", color=colour, label=label, markersize=3)
    ax.fill_between(t, mean - std, mean + std, color=colour, alpha=0.2, linewidth=0)
