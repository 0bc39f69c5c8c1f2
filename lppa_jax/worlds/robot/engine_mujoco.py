"""MuJoCo's C engine: the batch advances in lockstep, one control period at a time, in two lanes.

Each control period is one ``mujoco.rollout`` call: the C thread pool steps every interaction of the
batch ``substeps`` times (no Python, no GIL), and between periods the control law of ``control.py`` runs
once, vectorised over the batch, in numpy.  The batch is split into lanes (two by default), each a Python
thread with its own rollout pool of ``nthread / lanes`` threads: while one lane's Python runs its control
law, the other's physics keeps the cores busy.  The reflex reads contact sensors (one per robot geom
against the object, "found") at *every* physics step of the period — rollout returns the sensors of each
step — so a touch that comes and goes between two control instants still fires it at the next one, as in
the MJX engine.  The hand position is a ``framepos`` sensor of the tool site at the period's last step.
The sensors are added to a copy of the model; they do not change the dynamics.  This is the CPU path and,
on a GPU host, the engine of narrow batches (docs/PERFORMANCE.md, "The GPU host (H100 + 16 cores), measured").

What the C engine cannot carry between rollout calls is the constraint solver's warm start (the
rollout state is ``mjSTATE_FULLPHYSICS``); each period's first step starts the Newton solver from the
unconstrained acceleration instead.  The solver converges within its tolerance either way.
"""
from __future__ import annotations

import copy
import functools
import os
from collections.abc import Sequence
from concurrent.futures import ThreadPoolExecutor

import mujoco
import numpy as np
from mujoco import rollout

from lppa_jax.worlds.robot import control
from lppa_jax.worlds.robot.config import WorldConfig
from lppa_jax.worlds.robot.scene import ASSET, REFLEX_GEOMS, ROBOT_GEOMS, _edit_spec, build_scene

STATE = mujoco.mjtState.mjSTATE_FULLPHYSICS
CONTROL = mujoco.mjtState.mjSTATE_CTRL


@functools.lru_cache(maxsize=8)
def sensor_model(config: WorldConfig) -> tuple[mujoco.MjModel, np.ndarray, np.ndarray, slice]:
    """(model with sensors, reflex-trigger sensor columns, robot sensor columns, tool-position columns)."""
    spec = mujoco.MjSpec.from_file(str(ASSET))
    _edit_spec(spec, config)
    for name in ROBOT_GEOMS:
        spec.add_sensor(name=f"touch_{name}", type=mujoco.mjtSensor.mjSENS_CONTACT,
                        objtype=mujoco.mjtObj.mjOBJ_GEOM, objname=name,
                        reftype=mujoco.mjtObj.mjOBJ_GEOM, refname="object", intprm=[1, 0, 1])  # data="found", num=1
    spec.add_sensor(name="tool_pos", type=mujoco.mjtSensor.mjSENS_FRAMEPOS, objtype=mujoco.mjtObj.mjOBJ_SITE,
                    objname="tool")
    model = spec.compile()
    col = {name: model.sensor_adr[model.sensor(f"touch_{name}").id] for name in ROBOT_GEOMS}
    tool = model.sensor_adr[model.sensor("tool_pos").id]
    return (model, np.asarray([col[n] for n in REFLEX_GEOMS[config.reflex_trigger]]), np.asarray([col[n] for n in ROBOT_GEOMS]),
            slice(tool, tool + 3))


def _check_compatible(configs: tuple[WorldConfig, ...]) -> None:
    """Worlds batched in one call must share the time base (the lockstep advances every row one control
    period of ``substeps`` physics steps at a time) and the trajectory's waypoints."""
    if not configs:
        raise ValueError("CEngine needs at least one WorldConfig")
    for name in ("timestep", "substeps", "segment_waypoints"):
        values = {getattr(c, name) for c in configs}
        if len(values) > 1:
            raise ValueError(f"worlds run in one CEngine must share {name}; got {sorted(values)}")


def _with_options(model: mujoco.MjModel, options: dict | None) -> mujoco.MjModel:
    """A copy of ``model`` with the mjOption fields ``options`` names set (the cached model is left alone)."""
    if not options:
        return model
    model = copy.copy(model)
    for name, value in options.items():
        if not hasattr(model.opt, name):
            raise ValueError(f"options: mjOption has no field {name!r}")
        setattr(model.opt, name, value)
    return model


def _lanes_from_environment() -> int | None:
    text = os.environ.get("LPPA_C_LANES", "").strip()
    if not text:
        return None
    if not text.isdigit() or int(text) < 1:
        raise ValueError(f"LPPA_C_LANES={text!r}: a whole number ≥ 1 of C-engine lanes")
    return int(text)


class CEngine:
    """Runs planned reaches on the C engine.  Results do not depend on ``nthread`` or ``lanes`` (each
    interaction is simulated from the same initial state by one thread at a time).

    ``config``: one WorldConfig, or several — candidate worlds run side by side in one call, each row
    with its own compiled model (``mujoco.rollout`` takes a model per row), initial state, reflex
    trigger, closing speed, reflex pause and length; ``run(..., world=w)`` says which row is which.
    The worlds must share the time step, the substeps and the waypoints.  A row gives the same
    result whichever worlds share its call.

    ``options``: mjOption fields to override on the compiled models, e.g. ``{"cone": 1, "impratio": 10}``
    (probes of the contact model, ``experiments.world --sensitivity``; the named worlds set none).

    ``lanes``: Python threads the batch is split over, each with a rollout pool of ``nthread // lanes``
    threads (default: the environment's ``LPPA_C_LANES`` where set, a machine's tuning like
    ``OMP_NUM_THREADS``, else 2 where ``nthread`` ≥ 2: on the 2-core machine 2 lanes of 1 thread ran 10–30 %
    more interactions per second than 1 lane of 2 threads; docs/DESIGN.md, "C-engine lanes")."""

    def __init__(self, config: WorldConfig | Sequence[WorldConfig], nthread: int | None = None,
                 lanes: int | None = None, options: dict | None = None):
        configs = (config,) if isinstance(config, WorldConfig) else tuple(config)
        _check_compatible(configs)
        self.configs, self.config = configs, configs[0]
        scenes = [build_scene(c) for c in configs]
        sensed = [sensor_model(c) for c in configs]
        self.models = tuple(_with_options(m, options) for m, *_ in sensed)
        self.model = self.models[0]
        _, _, self._robot_cols, self._tool_cols = sensed[0]
        self._object_qpos = scenes[0].object_qpos
        nsensor = self.model.nsensordata
        self._grip_mask = np.zeros((len(configs), nsensor), bool)   # (worlds, sensors): reflex-trigger columns
        for w, (_, grip_cols, _, _) in enumerate(sensed):
            self._grip_mask[w, grip_cols] = True
        params = [control.control_params(c) for c in configs]
        self._pause = np.asarray([p.pause_periods for p in params])
        self._max_delta = np.asarray([p.max_delta for p in params], dtype=np.float64)
        self._periods = np.asarray([c.n_periods for c in configs])
        ends = {c.interaction_end for c in configs}
        if len(ends) > 1:
            raise ValueError(f"worlds run in one CEngine must share interaction_end; got {sorted(ends)}")
        self._end = configs[0].interaction_end
        self._settle = np.asarray([c.settle_periods for c in configs])
        dof = self.model.jnt_dofadr[self.model.joint("object").id]
        self._object_dof = slice(dof, dof + 6)
        self._object0 = np.stack([sc.qpos0[sc.object_qpos] for sc in scenes])
        self._state0 = np.empty((len(configs), mujoco.mj_stateSize(self.model, STATE)))
        self._sensor0 = np.empty((len(configs), nsensor))
        for w, (m, sc) in enumerate(zip(self.models, scenes)):
            d = mujoco.MjData(m)
            d.qpos[:] = sc.qpos0
            mujoco.mj_forward(m, d)
            mujoco.mj_getState(m, d, self._state0[w], STATE)
            self._sensor0[w] = d.sensordata
        self.nthread = max(1, nthread or os.cpu_count() or 1)
        lanes = lanes or _lanes_from_environment() or (2 if self.nthread >= 2 else 1)
        self.lanes = max(1, min(lanes, self.nthread))
        per_lane = self.nthread // self.lanes
        self._pools = [rollout.Rollout(nthread=per_lane if per_lane > 1 else 0) for _ in range(self.lanes)]
        self._datas = [[mujoco.MjData(self.model) for _ in range(per_lane)] for _ in range(self.lanes)]
        self._executor = ThreadPoolExecutor(self.lanes, "c-engine-lane") if self.lanes > 1 else None
        nq, nv = self.model.nq, self.model.nv
        self._qpos = slice(1, 1 + nq)            # FULLPHYSICS layout: time, qpos, qvel, act, …
        self._qvel = slice(1 + nq, 1 + nq + nv)

    def close(self) -> None:
        if self._executor is not None:
            self._executor.shutdown()
        for pool in self._pools:
            pool.close()

    def run(self, arm: np.ndarray, pre_shape: np.ndarray, world: np.ndarray | None = None,
            trace: bool = False) -> dict[str, np.ndarray]:
        """arm (n, 60, 6), pre_shape (n, 9) → final object qpos, hand, contact, contact_time, stable.

        ``world``: (n,) index into the engine's worlds of each row (default: all the first).
        ``trace``: also return ``reflex_touch`` (n, periods, substeps) bool, whether a reflex-trigger geom
        touched the object at each physics step (to see what the reflex saw; one world only)."""
        arm = np.asarray(arm, dtype=np.float64)
        pre_shape = np.asarray(pre_shape, dtype=np.float64)
        world = np.zeros(arm.shape[0], np.int64) if world is None else np.asarray(world, np.int64)
        if world.shape != arm.shape[:1] or (world.size and not 0 <= world.min() <= world.max() < len(self.configs)):
            raise ValueError(f"world must be {arm.shape[0]} indices in [0, {len(self.configs)}); got shape "
                             f"{world.shape}, range [{world.min() if world.size else '-'}, {world.max() if world.size else '-'}]")
        if trace and len(set(world.tolist())) > 1:
            raise ValueError("trace=True runs one world at a time")
        parts = [p for p in np.array_split(np.arange(arm.shape[0]), self.lanes) if len(p)]
        if self._executor is None or len(parts) < 2:
            return self._run_lane(0, arm, pre_shape, world, trace)
        futures = [self._executor.submit(self._run_lane, lane, arm[p], pre_shape[p], world[p], trace)
                   for lane, p in enumerate(parts)]
        results = [f.result() for f in futures]
        return {key: np.concatenate([r[key] for r in results]) for key in results[0]}

    def _run_lane(self, lane: int, arm: np.ndarray, pre_shape: np.ndarray, world: np.ndarray,
                  trace: bool) -> dict[str, np.ndarray]:
        cfg = self.config
        pool, datas = self._pools[lane], self._datas[lane]
        n = arm.shape[0]
        state, sensors = self._state0[world], self._sensor0[world]
        out_state = np.empty((n, cfg.substeps, state.shape[1]))
        out_sensor = np.empty((n, cfg.substeps, sensors.shape[1]))
        ctrl = np.empty((n, cfg.substeps, self.model.nu))
        hand = np.zeros((n, cfg.n_waypoints, 3))
        ps = control.initial_period_state(np)
        ps = control.PeriodState(*(np.broadcast_to(x, (n,) + np.shape(x)).copy() for x in ps))
        params = control.ControlParams(self._pause[world], self._max_delta[world][:, None])
        periods, settle = self._periods[world], self._settle[world]
        models = [self.models[w] for w in world]
        grip_mask = self._grip_mask[world]
        n_periods = int(periods.max()) if n else 0
        touch_trace = np.zeros((n, n_periods, cfg.substeps), bool) if trace else None
        rows = np.arange(n)
        stepped = np.zeros(n, np.int32)       # control periods each row was stepped (``interaction_end``)
        # Touches seen during the previous period, at any of its physics steps (the initial state first).
        grip = np.any((sensors > 0) & grip_mask, axis=1)
        robot = np.any(sensors[:, self._robot_cols] > 0, axis=1)
        for i in range(n_periods):
            new, target, record = control.period_control(np, i, ps, arm, pre_shape, grip, robot, params)
            # Rows of shorter worlds (a shorter reflex pause) and rows that have finished (``interaction_end``)
            # are done: hold them.
            qvel_obj = state[:, self._qvel][:, self._object_dof]
            live = (i < periods) & ~control.finished(np, self._end, ps, cfg.n_waypoints, settle, qvel_obj, robot)
            if live.all():
                ps, step = new, None
            else:
                ps = control.PeriodState(*(np.where(live.reshape((n,) + (1,) * (np.ndim(a) - 1)), a, b)
                                           for a, b in zip(new, ps)))
                record = np.where(live, record, -1)
                step = np.flatnonzero(live)
            ctrl[:] = np.concatenate([target, ps.fingers], axis=1)[:, None, :]
            stepped += live
            if step is None and n:
                pool.rollout(models, datas, state, ctrl, control_spec=CONTROL.value, skip_checks=True,
                             nstep=cfg.substeps, state=out_state, sensordata=out_sensor)
            elif step is not None and len(step):
                sub_state, sub_sensor = out_state[step], out_sensor[step]
                pool.rollout([models[j] for j in step], datas, state[step], ctrl[step], control_spec=CONTROL.value,
                             skip_checks=True, nstep=cfg.substeps, state=sub_state, sensordata=sub_sensor)
                out_state[step], out_sensor[step] = sub_state, sub_sensor
            state, sensors = out_state[:, -1].copy(), out_sensor[:, -1].copy()   # rollout writes out_* next period
            per_step = np.any((out_sensor > 0) & grip_mask[:, None, :], axis=2)
            grip = np.any(per_step, axis=1)
            if trace:
                touch_trace[:, i] = per_step
            robot = np.any(out_sensor[:, :, self._robot_cols] > 0, axis=(1, 2))
            rec = record >= 0
            hand[rows[rec], record[rec]] = sensors[rec, self._tool_cols]
        qpos, qvel = state[:, self._qpos], state[:, self._qvel]
        extra = {"reflex_touch": touch_trace} if trace else {}
        return extra | {
            "object_qpos": qpos[:, self._object_qpos].copy(),
            "hand": hand,
            "contact": np.asarray(ps.contact, dtype=bool),
            "reflex": np.asarray(ps.reflex, dtype=bool),
            "contact_time": np.asarray(ps.contact_time, dtype=np.int32),
            "stable": np.asarray(control.stable(np, qpos, qvel, self._object0[world], self._object_qpos), dtype=bool),
            "periods": stepped,
        }
