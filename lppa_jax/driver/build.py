"""An experiment from its options: the one library path from a sweep's named options to a configuration
and a world, so that every command (``python -m experiments.sweep``, ``gamma_check``, ``hand_budget``, a
downstream script) builds the same experiment from the same options.

    cfg = build.experiment_config(options)            # ExperimentConfig (validate() it before running)
    world, device, engine = build.world(options, cfg)   # the world, "platform:device kind", engine record
    result = experiment.run_experiment(cfg, world)

``options`` is anything with the sweep's option names as attributes (an ``argparse.Namespace``; a finished
sweep's, as config.json's ``args`` hold them: ``experiments.options.resolve_args(["--resume", DIR])``): ``world``, ``backend``, ``seeds``, ``strategies`` (comma-separated),
``interactions``, ``bootstrap``, ``test``, ``chunk``, ``seed``, ``batch``, ``checkpoint_every``, ``grid`` (text,
``parse_grid``), the hand-model options, one per ``LearnerParams`` field (None: the learner's default) and one
per peer parameter (``riac_window``, ``alpgmm_fit_window``, …; None: the paper's).  The command line's own table
of these options, with defaults and help, is ``experiments.options``.
"""
from __future__ import annotations

import dataclasses
import itertools
import json
import os

from lppa_jax import formats
from lppa_jax.config_error import ConfigError
from lppa_jax.learner import LearnerParams
from lppa_jax.learner.config import INTEGER_PARAMS
from lppa_jax.peers.alpgmm import AlpGmmParams
from lppa_jax.peers.riac import RiacParams

PEER_PARAMS = {"riac": RiacParams, "alpgmm": AlpGmmParams}
# option name → (peer, field): riac_window → ("riac", "window"), …
PEER_FIELDS = {f"{peer}_{f.name}": (peer, f.name) for peer, cls in PEER_PARAMS.items() for f in dataclasses.fields(cls)}
GRID_NAMES = tuple(f.name for f in dataclasses.fields(LearnerParams) if f.name != "strategy")
GRID_INTS = tuple(name for name in GRID_NAMES if name in INTEGER_PARAMS)
GRID_FLOATS = tuple(name for name in GRID_NAMES if name not in GRID_INTS)


def strategies_of(opts) -> tuple[str, ...]:
    """The options' strategy names (comma-separated text, or a list), blanks dropped."""
    text = opts.strategies
    names = text.split(",") if isinstance(text, str) else list(text)
    return tuple(s.strip() for s in names if s.strip())


def parse_grid(text: str | None) -> tuple:
    """"name=v1,v2 name2=w1" → the Cartesian product as ((("name", v1), ("name2", w1)), ...); groups
    separated by ';' are concatenated in order ("a=1; b=2,3" → three points); a point given twice is refused.
    A bad text raises ValueError starting "grid:"."""
    if not text:
        return ()
    points = []
    for group in text.split(";"):
        if not group.strip():
            raise ValueError(f"grid: an empty group in {text!r} (groups are separated by ';')")
        points.extend(_grid_product(group))
    seen = set()
    for point in points:
        key = tuple(sorted(point))
        if key in seen:
            raise ValueError(f"grid: the point {', '.join(f'{n}={v}' for n, v in point)} is given twice")
        seen.add(key)
    return tuple(points)


def _grid_product(text: str) -> list:
    axes = []
    for part in text.split():
        name, sep, values = part.partition("=")
        if not sep or not values:
            raise ValueError(f"grid: {part!r} is not name=value[,value…]")
        name = formats.current_name(name)
        if name not in GRID_NAMES:
            raise ValueError(f"grid: unknown parameter {name!r}; choose from {', '.join(GRID_INTS + GRID_FLOATS)}")
        if name in (a[0] for a in axes):
            raise ValueError(f"grid: {name} given twice")
        try:
            vals = [int(v) if name in GRID_INTS else float(v) for v in values.split(",")]
        except ValueError:
            kind = "integers" if name in GRID_INTS else "numbers"
            raise ValueError(f"grid: values of {name} must be {kind} (got {values!r})") from None
        axes.append((name, vals))
    return [tuple(zip([a[0] for a in axes], combo)) for combo in itertools.product(*[a[1] for a in axes])]


def pure_worlds() -> dict:
    """name → (execute, its config) of the analytic worlds (``names.PURE_WORLDS``)."""
    from lppa_jax.worlds import positive_control, progress_control, toy

    return {"toy": (toy.execute, toy.TOY_DEFAULT),
            "control": (positive_control.execute, positive_control.CONTROL_DEFAULT),
            "control-curves": (progress_control.execute, progress_control.PROGRESS_CONTROL_DEFAULT)}


def experiment_config(opts, strategies: tuple[str, ...] | None = None):
    """The ``ExperimentConfig`` the options describe (not yet validated; ``strategies``: instead of the
    options' own list)."""
    from lppa_jax.driver.config import ExperimentConfig
    from lppa_jax.hand.model import HandModelConfig
    from lppa_jax.learner import LearnerConfig
    from lppa_jax.worlds.robot import WORLDS
    from lppa_jax.worlds.robot.task import ReachTask

    given = {name: getattr(opts, name, None) for name in GRID_NAMES}
    params = LearnerParams(**{name: value for name, value in given.items() if value is not None})
    pure = pure_worlds()
    action_space = pure[opts.world][1].world if opts.world in pure else WORLDS[opts.world]
    hand = None
    if opts.hand_interval > 0:
        warm = opts.hand_warm_steps > 0
        hand = dataclasses.replace(HandModelConfig(), retrain_interval=opts.hand_interval, steps=opts.hand_steps,
                                   hidden_size=opts.hand_hidden, warm_start=warm,
                                   warm_steps=min(opts.hand_warm_steps, opts.hand_steps) if warm else None)
    peer = {name: {} for name in PEER_PARAMS}
    for name, (which, field) in PEER_FIELDS.items():
        if getattr(opts, name, None) is not None:
            peer[which][field] = getattr(opts, name)
    return ExperimentConfig(
        strategy_params={name: PEER_PARAMS[name](**fields) for name, fields in peer.items() if fields},
        n_seeds=opts.seeds, strategies=strategies_of(opts) if strategies is None else tuple(strategies),
        n_interactions=opts.interactions, n_bootstrap=opts.bootstrap, n_test=opts.test, chunk=opts.chunk,
        seed=opts.seed, params=params, hand=hand, hand_models=opts.hand_models,
        checkpoint_every=opts.checkpoint_every, grid=parse_grid(opts.grid), batch=opts.batch,
        learner=LearnerConfig(world=ReachTask(action_space)),
    )


def world(opts, cfg=None, engine: dict | None = None):
    """(world for ``experiment.run_experiment``, device description, engine record).

    The engine record says every engine choice the world makes, for config.json: ``backend`` (the option's
    value, or the world's own for toy / control), ``engine`` (what runs: for ``auto`` on the robot, MJX from
    batch width ``mjx_from_width`` on, None for never, the C engine below) and ``plans_on`` (the platform of
    the IK plans).  ``engine``: a resumed sweep's record, whose choices are kept instead of asking the
    machine again (its calibration file may have changed since).  ``cfg``: the sweep's config (no world
    depends on it)."""
    import jax

    from lppa_jax.protocols import JaxWorld

    device = f"{jax.devices()[0].platform}:{jax.devices()[0].device_kind}"
    platform = jax.default_backend()
    pure = pure_worlds()
    if opts.world in pure:
        return JaxWorld(pure[opts.world][0]), device, {"backend": f"{opts.world} (pure JAX)",
                                                                  "engine": "jax", "plans_on": None}
    try:
        from lppa_jax.worlds.robot import WORLDS
        from lppa_jax.worlds.robot.execute import auto_mjx_from, execute, mjx_backend
    except ImportError as err:
        raise RuntimeError(f"--world {opts.world} is not available ({err}); use --world toy") from None

    backend, config = opts.backend, WORLDS[opts.world]
    mjx_impl = mjx_backend()      # wherever MJX runs: Warp's physics is not the JAX backend's (docs/PERFORMANCE.md)
    if backend == "auto":
        mjx_from = engine["engine"]["mjx_from_width"] if engine and isinstance(engine.get("engine"), dict) \
            else auto_mjx_from()
        record = {"backend": "auto", "engine": {"mjx_from_width": mjx_from, "below": "mujoco", "mjx": mjx_impl},
                  "plans_on": platform}
    else:
        mjx_from = None
        record = {"backend": backend, "engine": f"mjx ({mjx_impl})" if backend == "mjx" else backend,
                  "plans_on": platform}
    _same_mjx(engine, record, backend == "mjx" or mjx_from is not None)
    return (lambda actions: execute(actions, backend=backend, config=config, mjx_from=mjx_from)), device, record


def _same_mjx(stored: dict | None, record: dict, mjx_runs: bool) -> None:
    """A resumed sweep whose MJX ran on one backend (Warp, JAX) continues on the same one, or not at all."""
    def impl(r):
        e = r.get("engine") if isinstance(r, dict) else None
        if isinstance(e, dict):
            return e.get("mjx")
        return e[len("mjx ("):-1] if isinstance(e, str) and e.startswith("mjx (") else None

    was, now = impl(stored), impl(record)
    if mjx_runs and was is not None and was != now:
        raise RuntimeError(f"this sweep ran MJX's {was} backend and this machine has {now}: its physics would change "
                           f"mid-run; resume it where {was} is available")


def world_config(opts) -> dict:
    """Every parameter of the options' world (its ``WorldConfig``, or the toy / control world's config), as
    plain JSON values: what config.json records beside the engine, so that a run's physics is on file."""
    from lppa_jax.worlds.robot import WORLDS

    pure = pure_worlds()
    config = pure[opts.world][1] if opts.world in pure else WORLDS[opts.world]
    return json.loads(json.dumps(dataclasses.asdict(config), default=str))


def mjx_on_cpu_note(backend: str, device: str) -> str | None:
    """The line to print when MJX runs on a CPU, where the C engine is the fast engine."""
    if backend.startswith("mjx") and device.startswith("cpu"):
        return ("note: MJX on a CPU runs ≈ 25× slower than the C engine (--backend mujoco, or auto). If you want "
                "MJX here, XLA_FLAGS=--xla_backend_optimization_level=2 ran it ≈ 7× faster than XLA's default on a "
                "2-core CPU (docs/PERFORMANCE.md, \"MJX on a CPU\")")
    return None


def memory_estimate(cfg) -> dict[str, int]:
    """Bytes a run of ``cfg`` holds: every array of its fixed-shape state, read from
    ``codec.state_template`` (``jax.eval_shape`` of the one state constructor: exact, nothing compiled, cheap
    for any size), grouped by what it is, plus the bootstrap's clustering workspace (pairwise distances of
    one seed's effects, host side).  Keys name the parts."""
    import jax
    import numpy as np

    from lppa_jax.driver.codec import state_template

    template = state_template(cfg)

    def nbytes(tree) -> int:
        return sum(int(np.prod(x.shape)) * np.dtype(x.dtype).itemsize for x in jax.tree.leaves(tree))

    learners = template.learners
    parts = {
        "interaction memory": nbytes(learners.memory),
        "region buffers": nbytes(learners.regions),
        "split logs, keys, counters": nbytes(learners.replace(memory=None, regions=None, strategy_state={}))
                                      + nbytes(template.run_keys) + nbytes(template.t),
        "records": nbytes(template.records),
        "test set and errors": nbytes((template.test, template.test_error)),
        # bootstrap.cluster_effects: (n, n, 6) float64 differences and their squares, (n, n) distances,
        # triangle indices and the affinity matrix (one seed at a time)
        "bootstrap clustering": 112 * cfg.n_bootstrap ** 2,
    }
    if learners.strategy_state:
        parts["strategies' own states"] = nbytes(learners.strategy_state)
    if cfg.hand is not None:
        parts["hand buffers"] = nbytes((template.hand, template.test_hand))
        parts["hand models"] = nbytes((template.hand_params, template.hand_error))
    return parts


def check_memory(cfg, memory_bytes: int | None) -> None:
    """Refuse (``ConfigError``) a valid configuration whose state and bootstrap
    workspace (``memory_estimate``) would not fit ``memory_bytes`` (None: unknown, nothing refused)."""
    if memory_bytes is None:
        return
    parts = memory_estimate(cfg)
    need = sum(parts.values())
    if need > memory_bytes:
        def gib(n):
            x = n / 2**30
            return f"{x:.2g} GiB" if x < 10 else f"{x:,.0f} GiB"
        top = ", ".join(f"{k} {gib(v)}" for k, v in sorted(parts.items(), key=lambda kv: -kv[1])[:3])
        raise ConfigError(
            f"{cfg.n_runs} runs ({{}} × {len(cfg.points)} grid point(s) × {len(cfg.strategies)} strategies) of {{}} "
            f"would need ≈ {gib(need)} of memory for their fixed-shape state ({top}, …), more than this machine's "
            f"{gib(memory_bytes)}; use fewer seeds, strategies or interactions, or no hand models",
            ("n_seeds", cfg.n_seeds), ("n_interactions", cfg.n_interactions))


def machine_memory() -> int | None:
    """Bytes of memory this process may use: the physical memory, or a smaller cgroup limit (None: unknown)."""
    sizes = []
    try:
        sizes.append(os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES"))
    except (ValueError, OSError, AttributeError):
        pass
    try:
        with open("/sys/fs/cgroup/memory.max") as f:
            sizes.append(int(f.read().strip()))
    except (OSError, ValueError):   # no cgroup v2 limit ("max") or not Linux
        pass
    return min(sizes) if sizes else None
