"""Wall time per phase of a sweep (host side): where the seconds of a run go, measured in the run itself.

    with timing.recording(Phases()) as phases:      # run_experiment does this, one Phases per run
        ...
        with timing.phase("loop/tell"):             # anywhere below it: the world, the driver
            states = jax.block_until_ready(tell_jit(...))
    phases.table()

A ``Phases`` accumulates, per phase name, the total time, the number of entries and the first entry's time
(which holds the compile of a jitted phase).  ``phase(name)`` times into the innermost ``recording`` (and
does nothing outside one), so a run's table holds that run's time only, two runs never share one, and
nothing here is read by any computation: timing never changes a result.  Only host code is timed: a phase that launches device work
must wait for it (``block_until_ready``) inside the ``with``, or its time shows up in the next phase that
waits.  The driver's phases block where the next step would wait anyway, so timing costs nothing.

``listening(callback)`` also tells ``callback(name, seconds)`` (``seconds`` None as a phase begins) of every
phase, inside a recording or not: the sweep's progress display follows the set-up and the chunk boundaries
through it without the driver knowing of any display.  ``open_phases()`` names the phases open now, in any
thread: a stop waits for a checkpoint being written (experiments/stopping.py).
"""
from __future__ import annotations

import contextlib
import time


class Phases:
    def __init__(self):
        self.reset()

    def reset(self) -> None:
        self.total: dict[str, float] = {}
        self.count: dict[str, int] = {}
        self.first: dict[str, float] = {}

    @contextlib.contextmanager
    def __call__(self, name: str):
        start = time.perf_counter()
        try:
            yield
        finally:
            dt = time.perf_counter() - start
            if name not in self.total:
                self.total[name], self.count[name], self.first[name] = 0.0, 0, dt
            self.total[name] += dt
            self.count[name] += 1

    def table(self) -> dict[str, dict[str, float]]:
        """{phase: {total_s, count, first_s, rest_mean_s}} (rest_mean_s: mean of the entries after the first)."""
        out = {}
        for name, total in self.total.items():
            n = self.count[name]
            rest = (total - self.first[name]) / (n - 1) if n > 1 else float("nan")
            out[name] = {"total_s": total, "count": n, "first_s": self.first[name], "rest_mean_s": rest}
        return out

    def render(self) -> str:
        return render(self.table())


def render(table: dict[str, dict[str, float]]) -> str:
    """A ``Phases.table()`` (also as read back from summary.json) as a markdown table."""
    rows = ["| phase | total s | calls | first s | mean of the rest, ms |", "| --- | --- | --- | --- | --- |"]
    for name, r in table.items():
        rest = "—" if r["count"] < 2 else f"{1e3 * r['rest_mean_s']:.1f}"
        rows.append(f"| {name} | {r['total_s']:.1f} | {r['count']} | {r['first_s']:.2f} | {rest} |")
    return "\n".join(rows)


_RECORDING: list[Phases] = []      # the recordings open now, innermost last


@contextlib.contextmanager
def recording(phases: Phases):
    """Time every ``phase`` inside this block into ``phases``."""
    _RECORDING.append(phases)
    try:
        yield phases
    finally:
        _RECORDING.remove(phases)


def active() -> Phases | None:
    """The innermost open recording (None: none), e.g. for a stop handler's "where did the time go"."""
    return _RECORDING[-1] if _RECORDING else None


_LISTENING: list = []      # callbacks told of every phase's beginning and end
_OPEN: list[str] = []      # the phases open now (list.append and list.remove are atomic under the GIL)


def open_phases() -> tuple[str, ...]:
    """The names of the phases open now, outermost first."""
    return tuple(_OPEN)


@contextlib.contextmanager
def listening(callback):
    """Call ``callback(name, None)`` as each ``phase`` begins and ``callback(name, seconds)`` as it ends
    (a phase that raises included) inside this block; host side only, like the timing itself."""
    _LISTENING.append(callback)
    try:
        yield callback
    finally:
        _LISTENING.remove(callback)


@contextlib.contextmanager
def phase(name: str):
    """Time this block as ``name`` into the innermost recording (outside any recording, just run it), and
    tell the ``listening`` callbacks."""
    phases, listeners = active(), tuple(_LISTENING)
    _OPEN.append(name)
    try:
        if phases is None and not listeners:
            yield
            return
        for listener in listeners:
            listener(name, None)
        start = time.perf_counter()
        try:
            if phases is None:
                yield
            else:
                with phases(name):
                    yield
        finally:
            for listener in listeners:
                listener(name, time.perf_counter() - start)
    finally:
        _OPEN.remove(name)
