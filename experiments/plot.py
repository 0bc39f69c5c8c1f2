"""Redraw every figure of a sweep directory and its report.md from the files alone (no re-running).

    python -m experiments.plot DIR [--only 8.8,9.1]

Writes DIR/figures/*.png, DIR/report.md and DIR/verdicts.json.
"""
from __future__ import annotations

# Offscreen rendering (Fig. 8.6) must pick its GL back end before mujoco is first imported.
from lppa_jax.gl import prefer_egl

prefer_egl()

import sys

from experiments.cli import OneLineParser   # errors: one line, exit status 2


def main(argv=None) -> int:
    p = OneLineParser(prog="python -m experiments.plot", description=__doc__.splitlines()[0])
    p.add_argument("dir", help="a sweep output directory (config.json, summary.json, runs.npz)")
    p.add_argument("--only", default="", help="comma-separated figure ids to draw (default: all)")
    p.add_argument("--no-report", action="store_true", help="draw the figures only")
    args = p.parse_args(argv)
    from pathlib import Path
    if not Path(args.dir).is_dir():
        print(f"error: no such sweep directory: {args.dir}", file=sys.stderr)
        return 2
    from lppa_jax.results.plots import FIGURES, draw_all
    only = tuple(x.strip() for x in args.only.split(",") if x.strip()) or None
    known = {f[0] for f in FIGURES}
    if only and set(only) - known:
        print(f"error: unknown figure id(s) {sorted(set(only) - known)}; known: {sorted(known)}", file=sys.stderr)
        return 2
    try:
        figures = draw_all(args.dir, only)
    except (FileNotFoundError, NotADirectoryError, ValueError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for f in figures:
        print(f"Fig. {f.fig:4s} {'skipped' if f.skipped else f.file}" + (f"  ({f.note[9:]})" if f.skipped else ""))
    if not args.no_report:
        from lppa_jax.results.plots import FigureResult
        from lppa_jax.results.report import write_report, write_verdicts
        results = write_verdicts(args.dir)
        if only:   # the report still shows the figures drawn earlier that this call did not redraw
            figures += [FigureResult(fid, f"figures/{name}", "drawn earlier", caption)
                        for fid, name, _, _, caption in FIGURES
                        if fid not in only and (Path(args.dir) / "figures" / name).is_file()]
        print(f"wrote {write_report(args.dir, figures, results)} and verdicts.json")
    return 0


if __name__ == "__main__":
    sys.exit(main())
