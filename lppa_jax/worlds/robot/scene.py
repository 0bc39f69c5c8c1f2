"""The MuJoCo model of the scene, built from assets/scene.xml and a WorldConfig.

One MJCF file holds the geometry; everything a user may change (object size, mass and place, gains,
time step) comes from the config and is written into the compiled model here, so the same numbers reach
both engines.
"""
from __future__ import annotations

import functools
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

from lppa_jax.worlds.robot.config import WorldConfig
from lppa_jax.worlds.robot.trajectory import FINGER_OPEN, HOME_Q

ASSET = Path(__file__).resolve().parents[3] / "assets" / "scene.xml"
ARM_JOINTS = ("shoulder_pan", "shoulder_lift", "elbow", "wrist_1", "wrist_2", "wrist_3")
FINGER_JOINTS = tuple(f"f{f}{p}" for f in "abc" for p in "123")
GRIPPER_GEOMS = ("palm",) + FINGER_JOINTS            # every geom of the gripper
ROBOT_GEOMS = GRIPPER_GEOMS + ("wrist_3", "wrist_2", "wrist_1", "forearm")
# WorldConfig.reflex_trigger → the geoms whose contact with the object fires the grasp reflex.
REFLEX_GEOMS = {
    "gripper": GRIPPER_GEOMS,
    "inner": ("palm",) + tuple(f"f{f}{p}" for f in "abc" for p in "12"),
}
SETTLE_INITIAL_STEPS = 400                            # object comes to rest on the table before t = 0


class Scene(NamedTuple):
    model: mujoco.MjModel
    qpos0: np.ndarray          # (nq,) initial state: robot at home, fingers open, object at rest
    object_qpos: slice         # object free joint (x, y, z, qw, qx, qy, qz) in qpos
    arm_qpos: np.ndarray       # (6,) qpos indices of the arm joints
    tool_site: int
    gripper_pair: np.ndarray   # (npair,) bool: contact pair involves the object and a reflex-trigger geom
    robot_pair: np.ndarray     # (npair,) bool: contact pair involves the object and any robot geom


def _edit_spec(spec: mujoco.MjSpec, config: WorldConfig) -> None:
    spec.option.timestep = config.timestep
    body = spec.body("object")
    body.pos = [config.object_xy[0], config.object_xy[1], config.object_height / 2]
    geom = spec.geom("object")
    geom.size = [config.object_radius, config.object_height / 2, 0.0]
    geom.mass = config.object_mass
    geom.friction = [config.object_friction, config.torsional_friction, config.rolling_friction]
    # Explicit pairs take nothing from the geoms or the default classes: set every one
    # (docs/DESIGN.md, "World layout", contacts).
    for pair in spec.pairs:
        sliding = config.table_friction if "table" in (pair.geomname1, pair.geomname2) else config.object_friction
        pair.friction = [sliding, sliding, config.torsional_friction, config.rolling_friction,
                         config.rolling_friction]
        pair.solref = [config.contact_timeconst, config.contact_dampratio]
        pair.solimp = list(config.contact_solimp)
    for name in ARM_JOINTS[:3]:
        spec.joint(name).damping = [config.arm_damping, 0.0, 0.0]
        act = spec.actuator(name)
        act.gainprm[0] = config.arm_kp
        act.biasprm[1] = -config.arm_kp
        act.forcerange = [-config.arm_force_limit, config.arm_force_limit]
    for name in ARM_JOINTS[3:]:
        spec.joint(name).damping = [config.wrist_damping, 0.0, 0.0]
        act = spec.actuator(name)
        act.gainprm[0] = config.wrist_kp
        act.biasprm[1] = -config.wrist_kp
    for name in FINGER_JOINTS:
        spec.joint(name).damping = [config.finger_damping, 0.0, 0.0]
        act = spec.actuator(name)
        act.gainprm[0] = config.finger_kp
        act.biasprm[1] = -config.finger_kp
        act.forcerange = [-config.finger_force_limit, config.finger_force_limit]


@functools.lru_cache(maxsize=8)
def build_scene(config: WorldConfig, path: str | None = None) -> Scene:
    """Compile the model for ``config`` and settle the object once (cached per config)."""
    path = Path(path) if path else ASSET
    if not path.is_file():
        raise FileNotFoundError(f"scene MJCF not found: {path}")
    spec = mujoco.MjSpec.from_file(str(path))
    _edit_spec(spec, config)
    model = spec.compile()
    data = mujoco.MjData(model)
    arm_qpos = np.array([model.jnt_qposadr[model.joint(n).id] for n in ARM_JOINTS])
    finger_qpos = np.array([model.jnt_qposadr[model.joint(n).id] for n in FINGER_JOINTS])
    data.qpos[arm_qpos] = HOME_Q
    data.qpos[finger_qpos] = np.tile(FINGER_OPEN, 3)
    data.ctrl[:6] = HOME_Q
    data.ctrl[6:] = np.tile(FINGER_OPEN, 3)
    mujoco.mj_step(model, data, nstep=SETTLE_INITIAL_STEPS)
    qpos0 = data.qpos.copy()
    obj = model.jnt_qposadr[model.joint("object").id]
    object_geom = model.geom("object").id
    gripper_ids = {model.geom(n).id for n in REFLEX_GEOMS[config.reflex_trigger]}
    robot_ids = {model.geom(n).id for n in ROBOT_GEOMS}

    def pair_mask(ids):
        return np.array([
            (g1 == object_geom and g2 in ids) or (g2 == object_geom and g1 in ids)
            for g1, g2 in zip(model.pair_geom1, model.pair_geom2)
        ])

    return Scene(model, qpos0, slice(obj, obj + 7), arm_qpos, model.site("tool").id,
                 pair_mask(gripper_ids), pair_mask(robot_ids))
