"""experiments.progress_bar: the sweep's display moves through the set-up (reaches done of reaches to do) and
the loop, says what it is doing, prints one plain line per phase where the terminal has no size, and
estimates the time left from the phases still to come (no wall clock here: a scripted clock, and a recorded
sweep's timeline replayed)."""
import io
import json
import os
from types import SimpleNamespace

import pytest

from experiments import progress_bar
from experiments.progress_bar import Estimate, Progress, clock_text, runs_label

HAND = SimpleNamespace(warm_start=False, warm_steps=None, steps=10, retrain_interval=40)


def _cfg(**kw):
    base = dict(n_runs=6, n_seeds=2, strategies=("lppa", "random", "variance"), points=((),), n_bootstrap=120,
                n_test=60, n_interactions=200, chunk=20, hand=HAND, checkpoint_every=40)
    return SimpleNamespace(**{**base, **kw})


class Clock:
    def __init__(self):
        self.now = 1000.0

    def __call__(self):
        return self.now


def _phase(progress, clock, name, seconds, compile_s=0.0):
    progress.listen(name, None)
    if compile_s:
        progress.compiled("/jax/core/compile/backend_compile_duration", clock.now, clock.now + compile_s)
    clock.now += seconds
    progress.listen(name, seconds)


def _script(progress, clock, loop_step_s=0.01):
    """A sweep's events: test set, two bootstraps, the first boundary (test error, hand models, checkpoint),
    then chunks of 20 steps to t = 200 with their boundaries."""
    _phase(progress, clock, "setup/test set", 5.0, 3.0)
    for _ in range(2):
        _phase(progress, clock, "setup/bootstrap world", 1.0)
        _phase(progress, clock, "setup/bootstrap clustering", 2.0)
    _phase(progress, clock, "boundary/test error", 2.0, 1.5)
    _phase(progress, clock, "boundary/hand models", 20.0, 15.0)
    _phase(progress, clock, "boundary/checkpoint", 0.5)
    progress(0)
    for t in range(140, 201, 20):
        progress.listen("loop/scan chunk", None)
        if t == 140:
            progress.compiled("/jax/core/compile/backend_compile_duration", clock.now, clock.now + 10.0)
        clock.now += (10.0 if t == 140 else 0.0) + 20 * loop_step_s
        progress.listen("loop/scan chunk", 0.0)
        _phase(progress, clock, "boundary/test error", 0.1)
        if t in (160, 200):
            _phase(progress, clock, "boundary/hand models", 5.0)
            _phase(progress, clock, "boundary/checkpoint", 0.5)
        progress(t - 120)


def test_the_words_of_the_display():
    cfg = _cfg(n_runs=9, n_seeds=3)
    assert runs_label(cfg) == "9 runs (3 strategies × 3 seeds)"
    assert runs_label(_cfg(n_runs=1, n_seeds=1, strategies=("lppa",))) == "1 run (1 strategy × 1 seed)"
    assert runs_label(_cfg(n_runs=18, n_seeds=3, points=((), ()))) == "18 runs (3 strategies × 3 seeds × 2 grid points)"
    assert clock_text(65) == "1:05" and clock_text(3725) == "1:02:05" and clock_text(-3) == "0:00"


def test_plain_lines_where_the_terminal_has_no_size(monkeypatch):
    """One line per set-up part, one as the loop starts compiling, one at every tenth of the loop."""
    monkeypatch.setenv("COLUMNS", "0")
    assert progress_bar.plain_terminal(io.StringIO())
    clock, out = Clock(), io.StringIO()
    progress = Progress(_cfg(), resumed=False, checkpoints=True, stream=out, clock=clock)
    assert progress.plain
    _script(progress, clock)
    lines = out.getvalue().splitlines()
    assert lines[0].startswith("set-up: the test set of 60 reaches done: 60/300 reaches (0:05)")
    assert lines[1].startswith("set-up: bootstrap of seed 1 of 2 done: 180/300 reaches") and "of set-up left" in lines[1]
    assert lines[2].startswith("set-up: bootstrap of seed 2 of 2 done: 300/300 reaches")
    assert lines[3] == "set-up: training the hand models (t = 120) …"
    assert lines[4].startswith("6 runs (3 strategies × 2 seeds): set-up done") and "t = 120/200, compiling the loop" in lines[4]
    loop = lines[5:]
    assert [line.split(": t = ")[1].split(" ")[0] for line in loop] == ["140/200", "160/200", "180/200", "200/200"]
    assert "(25 % of the loop), about" in loop[0] and "left (" in loop[0] and "interactions/s over all runs" in loop[0]
    assert loop[-1].endswith("done in " + clock_text(clock.now - progress.loop_start))


def test_a_bar_on_a_terminal_moves_through_the_set_up_and_the_loop():
    clock, out = Clock(), io.StringIO()
    progress = Progress(_cfg(), resumed=False, checkpoints=True, stream=out, plain=False, clock=clock)
    _phase(progress, clock, "setup/test set", 5.0)
    shown = out.getvalue().split("\r")[-1]
    assert "set-up: 60/300 reaches" in shown and "the test set of 60 reaches done" in shown
    progress.listen("setup/bootstrap world", None)
    assert "bootstrap of seed 1 of 2" in out.getvalue().split("\r")[-1]
    clock.now += 1
    progress.listen("setup/bootstrap world", 1.0)
    assert "180/300 reaches" in out.getvalue().split("\r")[-1]
    progress(0)
    shown = out.getvalue().split("\r")[-1]
    assert "6 runs (3 strategies × 2 seeds): t = 120/200" in shown and "compiling the loop" in shown
    clock.now += 3
    progress(20)
    shown = out.getvalue().split("\r")[-1]
    assert "t = 140/200" in shown and "interactions/s over all runs" in shown and "left" in shown
    assert progress.stop() == "\n"                  # a stop's line goes below the bar, which then stays still
    progress(40)
    assert "t = 160/200" not in out.getvalue()
    progress.close()


def test_the_estimate_counts_the_phases_still_to_come():
    """Loop steps at their mean (compiles apart), every boundary of each kind at its mean, a new chunk length's
    compile on the scanned driver and the first warm retraining's compile."""
    cfg = _cfg(n_interactions=300, hand=SimpleNamespace(warm_start=True, warm_steps=5, steps=10, retrain_interval=50))
    est = Estimate(cfg, checkpoints=False)
    assert est.remaining(120) is None                      # nothing measured yet
    est.boundary("hand first", 12.0, 8.0)                  # cold: 4 s of training, 8 s compiling
    est.boundary("test error", 1.0, 0.9)
    est.scanned = True
    est.chunk(20, 7.0, 5.0)                                # 0.1 s per step; 5 s of compile for length 20
    # bounds after 140: 160, 170 (hand), 180, 200, 220 (hand), 240, 260, 270 (hand), 280, 300 (hand)
    left = est.remaining(140)
    steps, lengths = 160 * 0.1, [20, 10, 10, 20, 20, 20, 20, 10, 10, 20]
    new_length_compile = 5.0                               # length 10, once
    evals = 8 * 0.1                                        # t = 160 … 300 by 20: test error's run part
    hand = (8.0 + 4.0) * 0.5 + 3 * (4.0 * 0.5)             # half the steps; the first warm point compiles
    assert sum(lengths) == 160
    assert left == pytest.approx(steps + new_length_compile + evals + hand)
    est.boundary("hand", 3.0, 0.0)                         # a warm point measured: the rest at its mean
    assert est.remaining(170) == pytest.approx(130 * 0.1 + 5.0 + 7 * 0.1 + 3 * 3.0)   # length 10 not yet run


def test_the_quick_runs_eta_at_a_quarter_of_its_loop_is_within_30_percent():
    """The README's quick toy run (3 seeds × 1000), its display's events recorded as they came on a 2-core
    machine (tests/data/quick_run_progress.json: every phase's start and end, every compile span, every
    progress call, with their times), replayed through the display: the time left it shows at the first
    update at or after a quarter of the loop is within 30 % of the time the loop then still took."""
    path = os.path.join(os.path.dirname(__file__), "data", "quick_run_progress.json")
    with open(path) as f:
        recorded = json.load(f)
    from experiments.options import resolve_args
    from lppa_jax.driver import build

    args, _ = resolve_args(recorded["argv"])
    cfg = build.experiment_config(args, list(build.strategies_of(args)))
    clock = Clock()
    progress = Progress(cfg, resumed=False, checkpoints=True, stream=io.StringIO(), plain=True, clock=clock)
    for kind, *event in recorded["events"]:
        if kind == "compile":
            event, start, end, name = event
            progress.compiled(event, start, end, fun_name=name)
            continue
        clock.now = event[2]
        progress.listen(event[0], event[1]) if kind == "phase" else progress(event[0])
    history = progress.history
    end = history[-1][1]
    quarter = cfg.n_bootstrap + (cfg.n_interactions - cfg.n_bootstrap) // 4
    t, at, left = next(h for h in history if h[0] >= quarter)
    assert left == pytest.approx(end - at, rel=0.3), (t, left, end - at)
