"""The instrument checked: what the config names is what the compiled model holds, ϑ is an opening, and
the reflex sees every physics step (docs/DESIGN.md, "World layout", reflex)."""
import dataclasses

import jax
import jax.numpy as jnp
import mujoco
import numpy as np
import pytest

from lppa_jax.worlds.robot import DEFAULT, WORLDS, gripper
from lppa_jax.worlds.robot.config import WorldConfig
from lppa_jax.worlds.robot.engine_mujoco import CEngine, sensor_model
from lppa_jax.worlds.robot.execute import plan_batch
from lppa_jax.worlds.robot.scene import REFLEX_GEOMS, build_scene

# A uniform action (seed 3, row 2) whose gripper touches the object for two physics steps between two
# control instants: the object is struck and leaves; a reflex that read contact only at control instants
# never fired for it.
BRIEF_CONTACT_ACTION = (-0.11318880, 0.27782783, -0.01405108, -1.69668221, 0.39392889)


def _pair_values(model):
    return model.pair_friction.copy(), model.pair_solref.copy(), model.pair_solimp.copy()


@pytest.mark.parametrize("name", sorted(WORLDS))
def test_every_contact_pair_holds_the_configured_parameters(name):
    config = WORLDS[name]
    for model in (build_scene(config).model, sensor_model(config)[0]):   # both engines' models
        assert model.npair == 15
        friction, solref, solimp = _pair_values(model)
        table = model.geom("table").id
        for k in range(model.npair):
            sliding = config.table_friction if table in (model.pair_geom1[k], model.pair_geom2[k]) \
                else config.object_friction
            np.testing.assert_allclose(friction[k], [sliding, sliding, config.torsional_friction,
                                                     config.rolling_friction, config.rolling_friction], rtol=1e-12)
            np.testing.assert_allclose(solref[k], [config.contact_timeconst, config.contact_dampratio], rtol=1e-12)
            np.testing.assert_allclose(solimp[k], config.contact_solimp, rtol=1e-12)
        # Gains and the object as configured, too.
        obj = model.geom("object").id
        np.testing.assert_allclose(model.geom_size[obj, :2], [config.object_radius, config.object_height / 2])
        assert model.body_mass[model.geom_bodyid[obj]] == pytest.approx(config.object_mass)
        fa1 = model.actuator("fa1").id
        assert model.actuator_forcerange[fa1, 1] == pytest.approx(config.finger_force_limit)
        assert model.opt.timestep == pytest.approx(config.timestep)


def test_a_changed_contact_parameter_reaches_the_compiled_pairs():
    config = dataclasses.replace(DEFAULT, object_friction=0.55, table_friction=0.35, contact_timeconst=0.015)
    friction, solref, _ = _pair_values(build_scene(config).model)
    assert sorted(set(np.round(friction[:, 0], 6))) == [0.35, 0.55]
    assert np.all(solref[:, 0] == 0.015)


def test_contact_time_constant_below_two_steps_is_refused():
    with pytest.raises(ValueError, match="contact_timeconst"):
        dataclasses.replace(DEFAULT, contact_timeconst=0.004).validate()


def _tip_gap(model, q_finger):
    """Fingertip opening of the compiled model with every finger at ``q_finger`` (3,): distance along the
    gripper's closing axis between the single finger's distal tip and the pair's, minus the radii."""
    data = mujoco.MjData(model)
    for f in "abc":
        for j, q in zip("123", q_finger):
            data.qpos[model.jnt_qposadr[model.joint(f"f{f}{j}").id]] = q
    mujoco.mj_kinematics(model, data)
    grip = data.body("gripper")
    axis_x = grip.xmat.reshape(3, 3)[:, 0]

    def tip(name):   # the end of the distal capsule farther from the finger's base
        g = model.geom(name).id
        centre, axis = data.geom_xpos[g], data.geom_xmat[g].reshape(3, 3)[:, 2]
        ends = centre + np.outer([1.0, -1.0], axis) * model.geom_size[g, 1]
        base = data.xpos[model.body(name[:2] + "1").id]
        return ends[np.argmax(np.linalg.norm(ends - base, axis=1))]

    return float(axis_x @ (tip("fa3") - tip("fb3"))) - 2 * model.geom_size[model.geom("fa3").id, 0]


def test_aperture_is_the_fingertip_opening_linear_over_the_datasheet_stroke():
    model = build_scene(DEFAULT).model
    assert model.geom_size[model.geom("fa3").id, 0] == pytest.approx(gripper.PHALANX_RADIUS)
    apertures = np.linspace(0.0, 5.0, 11)
    targets = np.asarray(jax.jit(jax.vmap(gripper.finger_targets))(jnp.asarray(apertures, jnp.float32)))
    gaps = np.array([_tip_gap(model, t[:3]) for t in targets])
    np.testing.assert_allclose(gaps, gripper.STROKE_M * (1 - apertures / 5), atol=2e-4)
    np.testing.assert_allclose(gaps[0], 0.155, atol=2e-4)
    # Identical fingers, and the pre-shape is within each joint's range.
    np.testing.assert_array_equal(targets[:, :3], targets[:, 3:6])
    lo, hi = model.jnt_range[model.joint("fa1").id]
    assert lo <= targets[:, 0].min() and targets[:, 0].max() <= hi
    # The 7 cm object fits between the tips for ϑ < 5 (1 − 0.07 / 0.155) ≈ 2.7, half the range.
    fits = apertures[gaps > 2 * DEFAULT.object_radius]
    assert fits.max() == pytest.approx(2.5)


def test_the_reflex_fires_on_a_contact_between_control_instants():
    action = np.asarray([BRIEF_CONTACT_ACTION], np.float32)
    plans = plan_batch(action, DEFAULT)
    raw = CEngine(DEFAULT, nthread=1).run(np.asarray(plans.arm), np.asarray(plans.fingers), trace=True)
    touch = raw["reflex_touch"][0]                          # (periods, substeps)
    assert touch.any() and not touch[:, -1].any()          # touched, but never at a period's last step
    assert touch.sum() <= 3                                 # and briefly
    assert bool(raw["reflex"][0]) and bool(raw["contact"][0])
    assert int(raw["contact_time"][0]) == int(np.argmax(touch.any(axis=1))) + 1   # the next control instant


def test_reflex_trigger_sets():
    assert set(REFLEX_GEOMS["inner"]) < set(REFLEX_GEOMS["gripper"])
    assert not any(g.endswith("3") for g in REFLEX_GEOMS["inner"])   # no distal phalanx
    with pytest.raises(ValueError, match="reflex_trigger"):
        dataclasses.replace(DEFAULT, reflex_trigger="wrist").validate()


def test_named_worlds_validate_and_differ_where_documented():
    for name, config in WORLDS.items():
        assert isinstance(config, WorldConfig) and config.validate() is config, name
    assert WORLDS["robot"] == DEFAULT
    assert WORLDS["robot-literal"].theta_concentration == 0.0 == WORLDS["robot-datasheet"].theta_concentration
    assert WORLDS["robot"].theta_concentration > 0.0
    assert dataclasses.replace(WORLDS["robot"], theta_concentration=0.0) == WORLDS["robot-literal"]
    assert dataclasses.replace(WORLDS["robot"], theta_concentration=0.6) == WORLDS["robot-between"]


def test_every_named_world_is_offered_by_the_commands():
    from experiments.options import CHOICES, ROBOT_WORLDS

    assert set(ROBOT_WORLDS) == set(WORLDS) and set(CHOICES["world"]) == set(WORLDS) | {"toy", "control", "control-curves"}


def test_named_worlds_are_the_committed_calibration_result():
    """The presets in lppa_jax/worlds/robot/config.py are what `python -m experiments.calibrate` chose: reads the
    committed record docs/results/calibration/calibration.json (a consistency check of that record)."""
    import json
    from pathlib import Path

    from lppa_jax.worlds.robot import DATASHEET

    result = json.loads((Path(__file__).parents[1] / "docs/results/calibration/calibration.json").read_text())
    for name in ("robot", "robot-literal"):
        assert dataclasses.replace(DATASHEET, **result["chosen"][name]) == WORLDS[name], name
    assert result["verify"]["robot"]["grasp_share_of_contacts"] == pytest.approx(0.33, abs=0.08)
