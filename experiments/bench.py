"""Throughput benchmarks: ``python -m experiments.bench {world,split,hand,sweep,physics,peers} [--json FILE]``.

Each subcommand lives in its own module (experiments/bench_<name>.py) exposing ``main(argv)``.
Timings are printed as tables and ratios measured in the same run; tests never assert them.
"""
from __future__ import annotations

import importlib
import sys

SUBCOMMANDS = {
    "world": "physics throughput of each engine at several batch widths",
    "split": "jitted 60-candidate split scoring vs a numpy/sklearn loop (thesis §6.4)",
    "hand": "hand-model LSTM training against the matrix products it is made of",
    "sweep": "targets T1–T4 of the speed-and-scale work",
    "physics": "where a physics step's time goes; candidate cuts judged by their rule",
    "peers": "ALP-GMM's mixture refit: EM in JAX against scikit-learn on the host",
}


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    if not argv or argv[0] in ("-h", "--help") or argv[0] not in SUBCOMMANDS:
        print(f"usage: python -m experiments.bench {{{','.join(SUBCOMMANDS)}}} [--json FILE] [options]\n")
        for name, what in SUBCOMMANDS.items():
            print(f"  {name:7s} {what}")
        print("\neach is also python -m experiments.bench_NAME, e.g. python -m experiments.bench_peers")
        if argv and argv[0] not in ("-h", "--help"):
            print(f"\nerror: unknown benchmark {argv[0]!r}", file=sys.stderr)
            return 2
        return 0
    try:
        module = importlib.import_module(f"experiments.bench_{argv[0]}")
    except ModuleNotFoundError as e:
        if e.name != f"experiments.bench_{argv[0]}":
            raise                      # a missing dependency, not a missing benchmark: say which
        print(f"error: benchmark {argv[0]!r} is not implemented yet", file=sys.stderr)
        return 2
    return module.main(argv[1:])


if __name__ == "__main__":
    sys.exit(main())
