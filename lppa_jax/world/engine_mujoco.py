"""MuJoCo's C engine: the batch is split over host workers, each stepping its interactions with
``mj_step(nstep=substeps)`` between control updates.

Workers are threads on small machines (the GIL is released inside mj_step) and processes on machines
with many cores, where the per-period control law (Python, ≈ 1/3 of an interaction's time) would
otherwise serialise on the GIL.  This is the CPU path and, on a GPU host, the engine of narrow batches
(SPEC §11).
"""
from __future__ import annotations

import concurrent.futures
import multiprocessing
import os
import threading

import mujoco
import numpy as np

from lppa_jax.world import control
from lppa_jax.world.config import WorldConfig
from lppa_jax.world.scene import GRIPPER_GEOMS, ROBOT_GEOMS, build_scene


WORKER_KINDS = ("thread", "process")
PROCESS_MIN_CORES = 8   # below this, threads: process start-up and pickling cost more than the GIL


def default_workers() -> str:
    kind = os.environ.get("LPPA_C_WORKERS")
    if kind:
        if kind not in WORKER_KINDS:
            raise ValueError(f"LPPA_C_WORKERS={kind!r}: choose thread or process")
        return kind
    return "process" if (os.cpu_count() or 1) >= PROCESS_MIN_CORES else "thread"


_WORKER_ENGINE = None


def _worker_init(config: WorldConfig) -> None:
    global _WORKER_ENGINE
    _WORKER_ENGINE = CEngine(config, nthread=1, workers="thread")


def _worker_run(arm: np.ndarray, pre_shape: np.ndarray) -> dict[str, np.ndarray]:
    return _WORKER_ENGINE.run(arm, pre_shape)


class CEngine:
    """Runs planned reaches on the C engine.  One instance per config; results do not depend on the
    number or kind of workers (each interaction is simulated from the same initial state)."""

    def __init__(self, config: WorldConfig, nthread: int | None = None, workers: str | None = None):
        self.config = config
        self.scene = build_scene(config)
        self.model = self.scene.model
        self.grip_table, self.robot_table = control.contact_matrices(self.model, GRIPPER_GEOMS, ROBOT_GEOMS)
        self.nthread = nthread or os.cpu_count() or 1
        self.workers = workers or default_workers()
        if self.workers not in WORKER_KINDS:
            raise ValueError(f"workers={self.workers!r}: choose thread or process")
        self._local = threading.local()
        self._pool = None
        if self.nthread > 1 and self.workers == "thread":
            self._pool = concurrent.futures.ThreadPoolExecutor(self.nthread)
        elif self.nthread > 1:
            self._pool = concurrent.futures.ProcessPoolExecutor(
                self.nthread, mp_context=multiprocessing.get_context("spawn"),
                initializer=_worker_init, initargs=(config,))

    def _data(self) -> mujoco.MjData:
        if not hasattr(self._local, "data"):
            self._local.data = mujoco.MjData(self.model)
        return self._local.data

    def _rollout(self, arm: np.ndarray, pre_shape: np.ndarray):
        cfg, m, scene = self.config, self.model, self.scene
        d = self._data()
        mujoco.mj_resetData(m, d)
        d.qpos[:] = scene.qpos0
        d.ctrl[:6] = arm[0]
        mujoco.mj_forward(m, d)
        state = control.initial_period_state(np)
        hand = np.zeros((cfg.n_waypoints, 3))
        for i in range(cfg.n_periods):
            geom, dist = d.contact.geom[: d.ncon], d.contact.dist[: d.ncon]
            grip = control.touching(np, self.grip_table, geom, dist)
            robot = control.touching(np, self.robot_table, geom, dist)
            state, target, record = control.period_control(np, i, state, arm, pre_shape, grip, robot, cfg)
            d.ctrl[:6] = target
            d.ctrl[6:] = state.fingers
            mujoco.mj_step(m, d, nstep=cfg.substeps)
            if record >= 0:
                hand[record] = d.site_xpos[scene.tool_site]
        contact, contact_time = bool(state.contact), int(state.contact_time)
        ok = bool(control.stable(np, d.qpos, d.qvel, scene.qpos0[scene.object_qpos], scene.object_qpos))
        return d.qpos[scene.object_qpos].copy(), hand, contact, contact_time, ok

    def run(self, arm: np.ndarray, pre_shape: np.ndarray) -> dict[str, np.ndarray]:
        """arm (n, 60, 6), pre_shape (n, 9) → final object qpos, hand, contact, contact_time, stable."""
        n = arm.shape[0]
        arm = np.asarray(arm, dtype=np.float64)
        pre_shape = np.asarray(pre_shape, dtype=np.float64)
        if self.workers == "process" and self._pool is not None and n > 1:
            chunks = [c for c in np.array_split(np.arange(n), min(n, self.nthread)) if c.size]
            parts = list(self._pool.map(_worker_run, [arm[c] for c in chunks], [pre_shape[c] for c in chunks]))
            return {k: np.concatenate([p[k] for p in parts]) for k in parts[0]}
        if self._pool is None or n == 1:
            results = [self._rollout(arm[i], pre_shape[i]) for i in range(n)]
        else:
            results = list(self._pool.map(self._rollout, arm, pre_shape))
        obj, hand, contact, ctime, ok = zip(*results) if results else ([], [], [], [], [])
        return {
            "object_qpos": np.asarray(obj, dtype=np.float64).reshape(n, 7),
            "hand": np.asarray(hand, dtype=np.float64).reshape(n, self.config.n_waypoints, 3),
            "contact": np.asarray(contact, dtype=bool).reshape(n),
            "contact_time": np.asarray(ctime, dtype=np.int32).reshape(n),
            "stable": np.asarray(ok, dtype=bool).reshape(n),
        }
