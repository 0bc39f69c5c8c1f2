"""The sweep's progress display: what it is doing, how far it is, how long is left.

    progress = Progress(cfg, resumed=False, checkpoints=True)
    with timing.listening(progress.listen):           # the set-up and the chunk boundaries, as phases
        run_experiment(cfg, world, progress=progress)  # the loop, as progress(steps) at each chunk's end
    progress.close()

Two stretches, each in the user's units:

* set-up: reaches done of reaches to do (the test set, then each seed's bootstrap);
* the loop: each run's interaction t, from the bootstrap's end to ``--interactions`` (runs in lockstep).

The time left (``Estimate``) is a model of the phases still to come, fitted to those measured so far:
the loop's remaining steps at its mean seconds per step, compiles apart; each remaining test-error
evaluation, hand-model retraining and checkpoint at the mean of its kind, compiles apart; and the
compiles still to come at what the measured ones took: on the scanned driver the first chunk of each new
chunk length lowers and compiles the chunk again (its trace is kept), as the first chunk did; with a warm
start the first warm retraining compiles its own program, and a warm point trains ``--hand-warm-steps``
of the cold point's ``--hand-steps``, both taken as that share of the cold point's training and compile
(on the quick toy run its compile measured 0.37–0.49 of the cold one's, its training 0.42–0.58, against a
share of 0.5: docs/PERFORMANCE.md, "The progress estimate").  Compile time is what jax reports through
``jax.monitoring`` (tracing, lowering, XLA), overlaps counted once.  So a run of fast chunks between two retraining points does not read
as the rate, nor a retraining as a collapse of it.

Where stderr is a terminal with a size, a tqdm bar; elsewhere (a pipe, a file, ``COLUMNS=0``) one plain line
per set-up part, when the loop starts compiling, and at every tenth of the loop.
"""
from __future__ import annotations

import os
import sys
import threading
import time

from lppa_jax.driver.config import schedule

TRACE_EVENT = "/jax/core/compile/jaxpr_trace_duration"
COMPILE_EVENTS = (TRACE_EVENT, "/jax/core/compile/jaxpr_to_mlir_module_duration",
                  "/jax/core/compile/backend_compile_duration")


def runs_label(cfg) -> str:
    """What the runs of a sweep are, in the user's words: "9 runs (3 strategies × 3 seeds)"."""
    parts = [f"{len(cfg.strategies)} strateg{'y' if len(cfg.strategies) == 1 else 'ies'}",
             f"{cfg.n_seeds} seed{'s' * (cfg.n_seeds != 1)}"]
    if len(cfg.points) > 1:
        parts.append(f"{len(cfg.points)} grid points")
    return f"{cfg.n_runs} run{'s' * (cfg.n_runs != 1)} ({' × '.join(parts)})"


def clock_text(seconds: float) -> str:
    """1:05 (minutes:seconds) or 1:02:05."""
    s = int(round(max(seconds, 0.0)))
    return f"{s // 3600}:{s % 3600 // 60:02d}:{s % 60:02d}" if s >= 3600 else f"{s // 60}:{s % 60:02d}"


def plain_terminal(stream) -> bool:
    """Whether ``stream`` needs plain lines: not a terminal, or one of no size (``COLUMNS=0``)."""
    if os.environ.get("COLUMNS", "").strip() == "0":
        return True
    try:
        return not stream.isatty() or os.get_terminal_size(stream.fileno()).columns <= 0
    except (AttributeError, OSError, ValueError):
        return True


class Estimate:
    """Seconds left of the loop, from the schedule (``driver.config.schedule``) and the measured phases."""

    def __init__(self, cfg, checkpoints: bool):
        sch = schedule(cfg)
        self.t0, self.t_end, self.bounds = cfg.n_bootstrap, cfg.n_interactions, sch.bounds
        self.eval_t, self.hand_t = set(sch.eval_t), set(sch.hand_t)
        self.ckpt_t = set(sch.checkpoint_t) if checkpoints else set()
        hand = cfg.hand
        self.warm = hand is not None and bool(hand.warm_start)
        self.warm_share = (hand.warm_steps or hand.steps) / hand.steps if self.warm else 1.0
        self.scanned = False                       # the scanned driver: a new chunk length compiles
        self.loop_s, self.loop_steps = 0.0, 0      # loop seconds without compiles, and their steps
        self.chunk_compile: dict[int, float] = {}  # chunk length → compile seconds of its first chunk
        self.kinds: dict[str, list[tuple[float, float]]] = {}   # boundary kind → [(seconds, compile seconds)]

    def boundary(self, kind: str, seconds: float, compile_s: float) -> None:
        """A boundary phase ended: "test error", "hand first" (t = bootstrap), "hand" or "checkpoint"."""
        self.kinds.setdefault(kind, []).append((seconds, min(compile_s, seconds)))

    def chunk(self, steps: int, seconds: float, compile_s: float, recompile_s: float | None = None) -> None:
        """A chunk of ``steps`` loop steps took ``seconds`` (boundaries excluded), ``compile_s`` of it compiling;
        ``recompile_s``: what another chunk length would compile again (lowering and XLA: jax keeps the traces)."""
        self.loop_s += max(seconds - compile_s, 0.0)
        self.loop_steps += steps
        self.chunk_compile.setdefault(steps, compile_s if recompile_s is None else recompile_s)

    def _run(self, kind: str) -> float | None:
        got = self.kinds.get(kind)
        return None if not got else sum(s - c for s, c in got) / len(got)

    def remaining(self, t: int) -> float | None:
        """Seconds from boundary ``t`` to the loop's end; None before the first chunk is measured."""
        if self.loop_steps == 0:
            return None
        per_step = self.loop_s / self.loop_steps
        first_compile = max(self.chunk_compile.values(), default=0.0) if self.scanned else 0.0
        lengths = set(self.chunk_compile)
        first = self.kinds.get("hand first", [(0.0, 0.0)])[0]
        cold_run, cold_compile = first[0] - first[1], first[1]
        later = self._run("hand")                # a retraining after the first, measured
        warm_compiled = False
        left, prev = 0.0, t
        for b in (b for b in self.bounds if b > t):
            length, prev = b - prev, b
            left += length * per_step
            if length not in lengths:
                left += first_compile
                lengths.add(length)
            if b in self.eval_t:
                left += self._run("test error") or 0.0
            if b in self.hand_t:
                if later is not None:
                    left += later
                elif not self.warm:                  # the program of the first point, compiled
                    left += cold_run
                else:                                # warm: fewer steps, and the first of them compiles
                    left += (cold_run + (0.0 if warm_compiled else cold_compile)) * self.warm_share
                    warm_compiled = True
            if b in self.ckpt_t:
                got = self.kinds.get("checkpoint")
                left += sum(s for s, _ in got) / len(got) if got else 0.0
        return left


LOOP_FORMAT = "{desc}: t = {n_fmt}/{total_fmt} {bar} [{elapsed}{postfix}]"
SETUP_FORMAT = "{desc}: {n_fmt}/{total_fmt} reaches {bar} [{elapsed}{postfix}]"


class Progress:
    """The display (tqdm bar or plain lines on ``stream``) over ``Estimate``; see the module's docstring.

    ``listen`` is the ``timing.listening`` callback, ``__call__(steps)`` the driver's progress callback,
    ``stop()`` silences the display for a stop's line (experiments/stopping.py) and says what to write
    before it.  ``history``: (t, seconds since the loop started, estimated seconds left) at every update.
    """

    def __init__(self, cfg, resumed: bool, checkpoints: bool, stream=None, plain: bool | None = None,
                 clock=time.time):
        self.cfg, self.resumed, self.clock = cfg, resumed, clock
        self.stream = sys.stderr if stream is None else stream
        self.plain = plain_terminal(self.stream) if plain is None else plain
        self.estimate = Estimate(cfg, checkpoints)
        self.label = runs_label(cfg)
        self.reaches = 0 if resumed else cfg.n_test + cfg.n_seeds * cfg.n_bootstrap
        self.done_reaches, self.seeds_done, self.seed_ends = 0, 0, []
        self.started = self.clock()
        self.loop_start = self.last = self.first_t = None
        self.t = None
        self.compile_spans: list[tuple[float, float]] = []
        self.open: dict[str, float] = {}         # boundary phase → when it began
        self.since = [0.0, 0.0, 0.0]             # boundary seconds, their compile seconds, those without tracing
        self.tenth = -1
        self.history: list[tuple[int, float, float | None]] = []
        self.stopped = False
        self.lock = threading.Lock()             # the display's writes against a stop's line (``stop``)
        self.bar = None
        if not self.plain:
            from tqdm import tqdm

            self.bar = tqdm(total=max(self.reaches, 1), desc="set-up", file=self.stream, dynamic_ncols=True,
                            bar_format=SETUP_FORMAT if not resumed else LOOP_FORMAT)
            self._note("restoring the checkpoint …" if resumed else
                       f"the test set ({cfg.n_test} reaches) and {cfg.n_seeds} bootstraps of {cfg.n_bootstrap}, "
                       f"compiling …")
        elif resumed:
            self._line(f"{self.label}: restoring the checkpoint …")

    # -- the sources ------------------------------------------------------------------------------

    def compiled(self, event: str, start: float, end: float, **_) -> None:
        """The ``jax.monitoring`` time-span listener: compile spans."""
        if event in COMPILE_EVENTS:
            self.compile_spans.append((start, end, event))

    def compile_between(self, a: float, b: float, traces: bool = True) -> float:
        """Seconds of [a, b] spent compiling (the union of the spans: nested ones count once), tracing
        included or not."""
        total, reach = 0.0, a
        for start, end, _ in sorted(s for s in self.compile_spans if traces or s[2] != TRACE_EVENT):
            start, end = max(start, reach), min(end, b)
            if end > start:
                total += end - start
                reach = end
        return total

    def listen(self, name: str, seconds: float | None) -> None:
        now = self.clock()
        if name == "loop/scan chunk":
            self.estimate.scanned = True
        if not name.startswith(("setup/", "boundary/")):
            return
        if seconds is None:                       # a phase begins
            if name.startswith("boundary/"):
                self.open[name] = now
            if name == "boundary/hand models" and self.loop_start is None and not self.resumed:
                self._say(f"training the hand models (t = {self.cfg.n_bootstrap}) …")
            elif name == "boundary/hand models":
                self._say(f"retraining the hand models (t = {self._next_t()}) …", plain=False)
            elif name == "setup/bootstrap world":
                self._say(f"bootstrap of seed {self.seeds_done + 1} of {self.cfg.n_seeds} …", plain=False)
            return
        if name.startswith("boundary/"):
            began = self.open.pop(name, now - seconds)
            compile_s = self.compile_between(began, now)
            kind = name.split("/", 1)[1]
            if kind == "hand models":
                kind = "hand first" if self.loop_start is None and not self.resumed else "hand"
            self.estimate.boundary(kind, seconds, compile_s)
            self.since[0] += seconds
            self.since[1] += compile_s
            self.since[2] += self.compile_between(began, now, traces=False)
        elif name == "setup/test set":
            self._reached(self.cfg.n_test, f"the test set of {self.cfg.n_test} reaches done")
        elif name == "setup/bootstrap world":
            self._reached(self.cfg.n_bootstrap, None)
        elif name == "setup/bootstrap clustering":
            self.seeds_done += 1
            self.seed_ends.append(now)
            self._reached(0, f"bootstrap of seed {self.seeds_done} of {self.cfg.n_seeds} done")

    def __call__(self, steps: int) -> None:
        now, t = self.clock(), self.cfg.n_bootstrap + steps
        if self.loop_start is None:               # where the loop starts: the bootstrap's end, or the resumed t
            self.loop_start, self.last, self.t, self.first_t = now, now, t, t
            self.since = [0.0, 0.0, 0.0]
            self.compile_spans = [s for s in self.compile_spans if s[1] > now]
            done = t >= self.cfg.n_interactions
            self._loop_bar(t, "done" if done else "compiling the loop …")
            if self.plain:
                self._line(f"{self.label}: set-up done ({clock_text(now - self.started)}); t = {t}/"
                           f"{self.cfg.n_interactions}, " + ("done" if done else "compiling the loop …"))
            return
        compile_s = self.compile_between(self.last, now) - self.since[1]
        recompile_s = self.compile_between(self.last, now, traces=False) - self.since[2]
        self.estimate.chunk(t - self.t, now - self.last - self.since[0], compile_s, recompile_s)
        left = self.estimate.remaining(t)
        self.history.append((t, now - self.loop_start, left))
        self.compile_spans = [s for s in self.compile_spans if s[1] > now]
        self.last, self.t, self.since = now, t, [0.0, 0.0, 0.0]
        note = self._loop_note(t, left)
        if self.bar is not None:
            with self.lock:
                if not self.stopped:
                    self.bar.update(t - self.bar.n)
            self._note(note)
        else:
            loop = self.cfg.n_interactions - self.cfg.n_bootstrap
            tenth = 10 * (t - self.cfg.n_bootstrap) // max(loop, 1)
            if tenth > self.tenth or t >= self.cfg.n_interactions:
                self.tenth = tenth
                self._line(f"{self.label}: t = {t}/{self.cfg.n_interactions} "
                           f"({100 * (t - self.cfg.n_bootstrap) / max(loop, 1):.0f} % of the loop), {note}")

    def stop(self) -> str:
        """Silence the display for the stop's line; what to write before it (a newline after a bar).  Called
        from the stop's thread: a write of the display's in progress finishes first."""
        got = self.lock.acquire(timeout=0.5)
        try:
            self.stopped = True
            if self.bar is None:
                return ""
            self.bar.disable = True
            return "\n"
        finally:
            if got:
                self.lock.release()

    def close(self) -> None:
        with self.lock:
            if self.bar is not None and not self.stopped:
                self.bar.close()

    # -- the display --------------------------------------------------------------------------------

    def _next_t(self) -> int:
        later = [b for b in self.estimate.bounds if self.t is None or b > self.t]
        return later[0] if later else self.cfg.n_interactions

    def _loop_note(self, t: int, left: float | None) -> str:
        if t >= self.cfg.n_interactions:
            return f"done in {clock_text(self.clock() - self.loop_start)}"
        if left is None:
            return "measuring …"
        whole = self.clock() - self.loop_start + left          # the loop's time, as now estimated
        rate = self.cfg.n_runs * (self.cfg.n_interactions - self.first_t) / max(whole, 1e-9)
        return f"about {clock_text(left)} left ({rate:,.0f} interactions/s over all runs and the whole loop)"

    def _reached(self, reaches: int, text: str | None) -> None:
        self.done_reaches += reaches
        if self.bar is not None:
            with self.lock:
                if not self.stopped:
                    self.bar.update(reaches)
                    self.bar.refresh()
            if text is not None:
                self._note(text + self._setup_left())
        elif text is not None:
            self._line(f"set-up: {text}: {self.done_reaches}/{self.reaches} reaches "
                       f"({clock_text(self.clock() - self.started)}){self._setup_left()}")

    def _setup_left(self) -> str:
        """The set-up's time left, by the last seed's bootstrap time (the first one's compile apart)."""
        left = self.cfg.n_seeds - self.seeds_done
        if not self.seed_ends or left <= 0:
            return ""
        ends = self.seed_ends
        per_seed = ends[-1] - ends[-2] if len(ends) > 1 else ends[0] - self.started
        return f"; about {clock_text(left * per_seed)} of set-up left"

    def _loop_bar(self, t: int, note: str) -> None:
        if self.bar is None:
            return
        with self.lock:
            if self.stopped:
                return
            self.bar.reset(total=self.cfg.n_interactions)
            self.bar.desc, self.bar.bar_format = self.label, LOOP_FORMAT
            self.bar.n = self.bar.initial = t
        self._note(note)

    def _say(self, text: str, plain: bool = True) -> None:
        if self.bar is not None:
            self._note(text)
        elif plain:
            self._line(f"set-up: {text}")

    def _note(self, text: str) -> None:
        with self.lock:
            if self.bar is not None and not self.stopped:
                self.bar.set_postfix_str(text, refresh=False)
                self.bar.refresh()

    def _line(self, text: str) -> None:
        with self.lock:
            if not self.stopped:
                self.stream.write(text + "\n")
                self.stream.flush()

    def write(self, line: str) -> None:
        """A line of the run's own (a checkpoint warning) above the bar, or among the plain lines."""
        if self.bar is None:
            self._line(line)
            return
        with self.lock:
            if not self.stopped:
                self.bar.write(line, file=self.stream)
