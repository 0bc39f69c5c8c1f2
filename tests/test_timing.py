"""lppa_jax.timing: per-phase wall time (totals, counts, the first entry apart) and its markdown table."""
import math
import time

from lppa_jax.timing import Phases, render


def test_phases_accumulate_and_keep_the_first_entry_apart():
    ph = Phases()
    for dt in (0.03, 0.01, 0.01):
        with ph("loop/tell"):
            time.sleep(dt)
    with ph("setup/state"):
        pass
    t = ph.table()
    assert list(t) == ["loop/tell", "setup/state"]
    assert t["loop/tell"]["count"] == 3 and t["loop/tell"]["first_s"] >= 0.03
    assert t["loop/tell"]["total_s"] >= 0.05
    assert 0.01 <= t["loop/tell"]["rest_mean_s"] < t["loop/tell"]["first_s"]
    assert t["setup/state"]["count"] == 1 and math.isnan(t["setup/state"]["rest_mean_s"])
    ph.reset()
    assert ph.table() == {}


def test_a_phase_that_raises_is_still_timed():
    ph = Phases()
    try:
        with ph("world/physics"):
            raise RuntimeError("diverged")
    except RuntimeError:
        pass
    assert ph.table()["world/physics"]["count"] == 1


def test_render_is_a_markdown_table():
    text = render({"loop/ask": {"total_s": 2.5, "count": 3, "first_s": 1.5, "rest_mean_s": 0.5},
                   "setup/state": {"total_s": 1.0, "count": 1, "first_s": 1.0, "rest_mean_s": float("nan")}})
    lines = text.splitlines()
    assert lines[0].startswith("| phase |") and lines[1].startswith("| --- |")
    assert lines[2] == "| loop/ask | 2.5 | 3 | 1.50 | 500.0 |"
    assert lines[3] == "| setup/state | 1.0 | 1 | 1.00 | — |"


def test_phases_go_to_the_innermost_recording_and_nowhere_outside_one():
    """No global timer: ``phase`` outside a recording only runs its block; inside, it times into the innermost
    open recording, so a run's table (``run_experiment`` opens one per run) holds that run's phases only."""
    from lppa_jax.timing import active, phase, recording

    with phase("world/physics"):          # outside: nothing is recorded anywhere
        pass
    assert active() is None
    outer, inner = Phases(), Phases()
    with recording(outer):
        with phase("setup/state"):
            pass
        with recording(inner):
            assert active() is inner
            with phase("loop/ask"):
                pass
        with phase("loop/tell"):
            pass
    assert active() is None
    assert list(outer.table()) == ["setup/state", "loop/tell"] and list(inner.table()) == ["loop/ask"]
