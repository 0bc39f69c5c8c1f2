import os

# vmapped mjx.step deadlocks XLA's CPU thread pool on small machines without the first flag (docs/PERFORMANCE.md, "MJX on a CPU").
# The second compiles at XLA's optimisation level 0: most of the suite's time is compiling small programs
# that then run for milliseconds, and level 0 compiles them in about half the time (docs/DESIGN.md, "test
# compile level").  The MJX programs, which run for minutes at level 0, compile at level 2 in a process of
# their own (tests/mjx_runs.py, the `mjx_runs` fixture below): on this CPU level 2 runs an MJX interaction
# ≈ 7× faster than XLA's default level 3, and compiles it a little faster too.
XLA_CPU_SCHEDULER = "--xla_cpu_enable_concurrency_optimized_scheduler=false"
os.environ.setdefault("XLA_FLAGS", XLA_CPU_SCHEDULER + " --xla_backend_optimization_level=0")
XLA_FLAGS_MJX = XLA_CPU_SCHEDULER + " --xla_backend_optimization_level=2"
os.environ.setdefault("MUJOCO_GL", "egl")
os.environ.setdefault("JAX_PLATFORMS", "cpu")

# One persistent XLA compilation cache for the whole run, shared by both xdist workers and every subprocess a
# test starts (they inherit the environment): a program that two processes compile, e.g. the learner's step
# under the same config in two test files or a sweep and its resumed subprocess, is compiled once.  A fresh
# directory per run (made by the first process, removed by it at the end), so nothing carries over between
# runs and a timing of the suite is a timing from cold.  Compiles under 0.3 s are not worth a file.
import atexit  # noqa: E402
import shutil  # noqa: E402
import tempfile  # noqa: E402

if "JAX_COMPILATION_CACHE_DIR" not in os.environ:
    _cache_dir = tempfile.mkdtemp(prefix="lppa-jax-test-xla-cache-")
    os.environ["JAX_COMPILATION_CACHE_DIR"] = _cache_dir
    atexit.register(shutil.rmtree, _cache_dir, ignore_errors=True)
os.environ.setdefault("JAX_PERSISTENT_CACHE_MIN_COMPILE_TIME_SECS", "0.3")


# --- the small toy sweep shared by the sweep-CLI, plot, evidence and results-command tests ----------------
import signal  # noqa: E402
import subprocess  # noqa: E402
import sys  # noqa: E402
import threading  # noqa: E402
import time  # noqa: E402

import pytest  # noqa: E402

SMALL = ["--world", "toy", "--seeds", "2", "--interactions", "200",
         "--bootstrap", "120", "--test", "60", "--chunk", "20", "--hand-interval", "40", "--hand-steps", "10",
         "--hand-hidden", "8", "--hand-warm-steps", "0", "--checkpoint-every", "40"]   # cold: hand_budget replays it


def steps(out):
    d = os.path.join(out, "checkpoints")
    return sorted(int(n) for n in os.listdir(d) if n.isdigit()) if os.path.isdir(d) else []


@pytest.fixture(scope="session")
def sweeps(tmp_path_factory):
    """A: uninterrupted (in-process, figures and report drawn); B: subprocess SIGKILLed once its first
    checkpoint exists, then resumed without figures (its arrays are what the resume tests compare).  Shared by
    the sweep-CLI, plot and evidence tests and by the results commands' tests (multiverse, robustness, the
    γ-estimator record's commands), which read A as their fixture in place of a committed record."""
    root = tmp_path_factory.mktemp("sweeps")
    out_a, out_b = str(root / "a"), str(root / "b")
    env = dict(os.environ, PYTHONPATH=os.getcwd())
    proc = subprocess.Popen([sys.executable, "-m", "experiments.sweep", *SMALL, "--out", out_b],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=env)
    killed_at = {}

    def killer():
        while proc.poll() is None:
            if steps(out_b):
                killed_at["steps"] = steps(out_b)
                os.kill(proc.pid, signal.SIGKILL)
                return
            time.sleep(0.05)

    thread = threading.Thread(target=killer)
    thread.start()
    from experiments import sweep

    assert sweep.main([*SMALL, "--out", out_a]) == 0
    thread.join(timeout=600)
    proc.wait(timeout=60)
    assert proc.returncode == -signal.SIGKILL, "the sweep finished before it could be killed"
    assert not os.path.exists(os.path.join(out_b, "summary.json"))
    assert sweep.main(["--resume", out_b, "--no-figures"]) == 0     # A draws the figures (tests/test_plots.py)
    return out_a, out_b, killed_at


# --- every MJX program of the suite, in one subprocess at optimisation level 2 ---------------------------------
@pytest.fixture(scope="session")
def mjx_started(tmp_path_factory):
    """tests/mjx_runs.py started in the background (its output in files beside its results), so that the
    C-engine tests of its group run while it compiles; ``mjx_runs`` waits for it."""
    out = tmp_path_factory.mktemp("mjx")
    env = dict(os.environ, XLA_FLAGS=XLA_FLAGS_MJX, PYTHONPATH=os.getcwd())
    log = open(out / "mjx_runs.log", "w")
    proc = subprocess.Popen([sys.executable, os.path.join(os.path.dirname(__file__), "mjx_runs.py"), str(out)],
                            stdout=log, stderr=subprocess.STDOUT, text=True, env=env)
    yield out, proc
    if proc.poll() is None:
        proc.kill()
    log.close()


@pytest.fixture(scope="session")
def mjx_runs(mjx_started):
    """tests/mjx_runs.py's results, once, for the engine parity (test_world_engines.py): one MJX compile,
    minutes on the 2-core CPU, most of it compiling."""
    out, proc = mjx_started
    code = proc.wait(timeout=1800)
    assert code == 0, (out / "mjx_runs.log").read_text()[-3000:]
    return out


# --- two workers (pytest-xdist; `-n auto` in pyproject.toml) ------------------------------------------------
# Each worker runs whole groups: one per test file, so that a file's module fixtures and compiled functions
# are built once, and the sweep-CLI and figure tests together, because they share the `sweeps` fixture (the
# engine tests use `mjx_runs`).
# The heaviest groups go first so that no long file is left to run alone at the end.  (A custom scheduler
# rather than `--dist loadgroup`, whose group marks pytest 9 no longer sees.)
SHARED_GROUPS = {"test_plots": "sweeps", "test_sweep_cli": "sweeps", "test_evidence": "sweeps",
                 "test_multiverse": "sweeps", "test_robustness": "sweeps", "test_gamma_commands": "sweeps",
                 "test_world_engines": "mjx_runs"}
HEAVY_FIRST = ("mjx_runs", "test_sharding", "sweeps", "test_interrupt", "test_peer_behaviour", "test_preliminary",
               "test_experiment", "test_driver_fingerprint", "test_learner_peers", "test_hand_model",
               "test_data_quality")


def _group(path: str) -> str:
    name = os.path.splitext(os.path.basename(path))[0]
    return SHARED_GROUPS.get(name, name)


def pytest_collection_modifyitems(config, items):
    rank = {g: i for i, g in enumerate(HEAVY_FIRST)}
    items.sort(key=lambda item: rank.get(_group(str(item.fspath)), len(rank)))   # stable within a group


@pytest.hookimpl(optionalhook=True)
def pytest_xdist_make_scheduler(config, log):
    from xdist.scheduler import LoadScopeScheduling

    class FileGroups(LoadScopeScheduling):
        def _split_scope(self, nodeid: str) -> str:
            return _group(nodeid.split("::", 1)[0])

    config.option.loadscopereorder = False        # keep the heavy-first order above
    return FileGroups(config, log)

