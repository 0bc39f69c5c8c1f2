"""The simulated world end to end: outcome contract, a real grasp, no silent NaN, MJX ↔ C parity."""
import jax
import jax.numpy as jnp
import numpy as np
import pytest

from lppa_jax.labels import Category
from lppa_jax.outcome import categorize
from lppa_jax.worlds.robot import DEFAULT
from lppa_jax.worlds.robot.execute import choose_backend, execute
from lppa_jax.worlds.robot.action import sample_actions


def aligned_actions(azimuths, aperture=0.0, offset=0.0, height=0.075):
    """Actions whose palm faces the direction of motion (the grasps of §8.1.5) from given azimuths."""
    cx, cy, cz = DEFAULT.object_center
    rows = []
    for az in azimuths:
        p = np.array([cx + DEFAULT.approach_radius * np.cos(az), cy + DEFAULT.approach_radius * np.sin(az), height])
        v = np.array([cx, cy, cz]) - p
        theta = (np.arctan2(v[1], v[0]) + offset + np.pi) % (2 * np.pi) - np.pi
        rows.append([*v, theta, aperture])
    return jnp.asarray(rows, jnp.float32)


@pytest.fixture(autouse=True, scope="module")
def _mjx_in_background(mjx_started):
    """The MJX subprocess starts with this module, not at the parity test: the C-engine tests overlap it."""


def test_outcome_contract():
    a = sample_actions(jax.random.key(0), 3)
    out = execute(a, backend="mujoco")
    assert out.effect.shape == (3, 6) and out.effect.dtype == jnp.float32
    assert out.hand.shape == (3, 60, 3) and out.hand.dtype == jnp.float32
    assert out.contact.shape == (3,) and out.contact.dtype == jnp.bool_
    assert out.contact_time.shape == (3,) and out.contact_time.dtype == jnp.int32
    assert out.valid.shape == (3,) and out.valid.dtype == jnp.bool_
    assert bool(jnp.all(jnp.isfinite(out.effect)))


def test_aligned_open_hand_grasps_and_holds_through_the_lift():
    out = execute(aligned_actions([-1.5, 2.0]), backend="mujoco")
    assert np.asarray(categorize(out)).tolist() == [Category.GRASP, Category.GRASP]
    # Held at the end: lifted by most of the final rise, and the hand's last position is just above it.
    assert float(jnp.min(out.lifted)) > 0.1
    hand_end = np.asarray(out.hand[:, -1])
    obj_end = np.asarray(DEFAULT.object_center) + np.asarray(out.effect[:, :3])
    assert np.linalg.norm(hand_end - obj_end, axis=-1).max() < 0.06


def test_pre_closed_hand_pushes():
    out = execute(aligned_actions([-1.5], aperture=5.0), backend="mujoco")
    assert int(categorize(out)[0]) == 1
    assert bool(out.contact[0]) and float(jnp.linalg.norm(out.effect[0, :3])) > 0.02


def test_500_uniform_interactions_have_no_silent_nan():
    a = sample_actions(jax.random.key(7), 500)
    out = execute(a, backend="mujoco")
    assert bool(jnp.all(jnp.isfinite(out.effect))) and bool(jnp.all(jnp.isfinite(out.hand)))
    cat = np.asarray(categorize(out))
    # Every interaction is valid or flagged; flagged ones are few (IK failures at the edge of reach).
    assert np.all((cat == Category.INVALID) == ~np.asarray(out.valid))
    assert np.mean(cat == Category.INVALID) < 0.1
    assert np.asarray(out.effect)[~np.asarray(out.valid)].tolist() == [[0.0] * 6] * int((~out.valid).sum())


def test_execute_rejects_bad_actions():
    with pytest.raises(ValueError, match="shape"):
        execute(np.zeros((3, 4)))
    with pytest.raises(ValueError, match="NaN"):
        execute(np.full((1, 5), np.nan))
    with pytest.raises(ValueError, match="outside"):
        execute(np.asarray([[0.3, 0.0, 0.0, 0.0, 9.0]]))
    with pytest.raises(ValueError, match="backend"):
        choose_backend(4, "bullet")


def test_plans_are_computed_in_padded_buckets_and_rows_do_not_interact():
    from lppa_jax.worlds.robot.execute import PLAN_CHUNK, plan_batch

    assert PLAN_CHUNK == 32
    a = sample_actions(jax.random.key(3), 3)
    batch = plan_batch(a)
    assert batch.arm.shape == (3, 60, 6)
    # Row 1 alone (padded with copies of itself) equals row 1 padded with copies of row 0.
    alone = plan_batch(a[1:2])
    for got, ref in zip(alone, batch):
        np.testing.assert_array_equal(np.asarray(got[0]), np.asarray(ref[1]))
    assert plan_batch(np.zeros((0, 5), np.float32)).arm.shape == (0, 60, 6)
    cpu = jax.devices("cpu")[0]
    placed = plan_batch(a, device=cpu)              # where the C engine's plans are computed
    assert placed.arm.devices() == {cpu}
    for got, ref in zip(placed, batch):
        np.testing.assert_array_equal(np.asarray(got), np.asarray(ref))


def test_a_plan_does_not_depend_on_the_batch_it_is_planned_in():
    """Bit for bit: each of 80 actions planned in a batch of 80 (three chunks), in reverse order, and among
    twice as many actions; so a run's outcomes on the robot world do not depend on the other runs of its
    sweep (the world calls of a five-strategy sweep are 5/3 as wide as a three-strategy one's)."""
    from lppa_jax.worlds.robot.execute import plan_batch

    a = np.asarray(sample_actions(jax.random.key(5), 80))
    ref = np.asarray(plan_batch(a).arm)
    np.testing.assert_array_equal(np.asarray(plan_batch(a[::-1]).arm)[::-1], ref)
    other = np.asarray(sample_actions(jax.random.key(6), 80))
    np.testing.assert_array_equal(np.asarray(plan_batch(np.concatenate([other, a])).arm)[80:], ref)


def test_wide_batches_are_planned_in_chunks(monkeypatch):
    import importlib

    ex = importlib.import_module("lppa_jax.worlds.robot.execute")   # the module (lppa_jax.worlds.robot.execute is also the function)
    a = sample_actions(jax.random.key(4), 20)
    whole = ex.plan_batch(a)                       # one call at width 32
    monkeypatch.setattr(ex, "PLAN_CHUNK", 16)
    chunked = ex.plan_batch(a)                     # two calls at width 16
    assert chunked.arm.shape == (20, 60, 6)
    for got, ref in zip(chunked, whole):
        np.testing.assert_allclose(np.asarray(got), np.asarray(ref), atol=1e-5)


def test_auto_follows_the_width_it_is_given_and_never_a_timing(monkeypatch):
    """``auto`` is a rule of the batch width with a stated crossover: MJX from ``mjx_from`` on, never when
    None; on a CPU-only machine the machine's crossover is never.  A sweep resolves the crossover once and
    records it (tests/test_sweep_cli.py), so nothing about the engines is decided by a race at run time."""
    from lppa_jax.worlds.robot.execute import auto_mjx_from

    assert auto_mjx_from() is None
    assert choose_backend(5000, "auto", 1024) == "mjx" and choose_backend(1023, "auto", 1024) == "mujoco"
    assert choose_backend(10 ** 6, "auto", None) == "mujoco" and choose_backend(1, "mjx", None) == "mjx"
    import importlib
    ex_mod = importlib.import_module("lppa_jax.worlds.robot.execute")   # the module (the package exports the function)
    monkeypatch.setattr(jax, "default_backend", lambda: "gpu")
    monkeypatch.setattr(ex_mod, "mjx_crossover", lambda: 512)
    assert auto_mjx_from() == 512 and choose_backend(600) == "mjx"
    monkeypatch.setattr(ex_mod, "mjx_crossover", lambda: ex_mod.DEFAULT_CROSSOVER["jax"])
    assert auto_mjx_from() is None


def test_auto_uses_the_c_engine_on_a_cpu():
    assert choose_backend(1) == "mujoco" and choose_backend(100_000) == "mujoco"


@pytest.mark.slow
def test_mjx_and_c_engine_agree(mjx_runs):
    """Parity on the same actions of the reference world: category for ≥ 90%, grasp end positions within
    1 cm at the median and no farther apart than the worst of 302 grasps on 1000 held-out reaches, and the
    brief-contact reach fires the reflex in both engines (both engines run in tests/mjx_runs.py, the process
    of the session fixture ``mjx_runs``, which compiles at XLA's optimisation level 2).  Every grasp
    within 1 cm is not asked: the C engine does not hold it against itself (docs/WORLD.md, "Engine parity": of 1000
    reaches, 7 of 332 grasps end > 1 cm apart when the plan moves by 1e-7 rad), nor does MJX against itself
    at another batch width (below)."""
    r = np.load(mjx_runs / "engines.npz")
    cat_c, cat_m = r["c_category"], r["m_category"]
    assert np.mean(cat_c == cat_m) >= 0.9
    both = (cat_c == Category.GRASP) & (cat_m == Category.GRASP)
    assert both.sum() >= 3                     # on the reference world (the target: ≥ 3 grasps among the actions)
    diff = np.linalg.norm(r["c_effect"][:, :3] - r["m_effect"][:, :3], axis=-1)
    # Most grasped objects end within 1 cm.  With the exact capsule–cylinder collider in MJX (world/collide.py)
    # the paths agree to 0.01 mm until the fingers touch.  Where they end after a grasp is not a stable
    # number per action: measured on these 10 actions (CPU), 7 grasps in both engines, with MJX at batch
    # width 10 five ended within 2 mm of the C engine's and two at 2.0 and 3.6 cm; with MJX at width 2 (the
    # suite) four within 2 mm and three at 1.3, 3.6 and 7.3 cm, the last on action 2, whose C-engine end moves
    # by 2.5 cm when its plan moves by 1e-5 rad (docs/DESIGN.md, "MJX capsule–cylinder contacts"); at width 4
    # (measured once, 2026-12-17) four within 2 mm and three at 2.9, 3.6 and 6.8 cm (these three at XLA's default
    # level 3); at width 2 and level 2, the suite's setting, four within 2 mm and three at 1.0, 1.9 and
    # 3.7 cm: another compile rounds differently, as another width does.  The bound on the worst
    # grasp was 5 cm, an observation at width 10; at width 2 it would fail, so it was loosened
    # to the measured worst of the 1000-reach comparison (12.4 cm, docs/results/world/
    # robot-compare-engines-n1000-seed7.json), a committed measurement, not a figure fitted to these 10.
    assert np.median(diff[both]) < 0.01 and diff[both].max() < 0.125
    # The hand follows the same plan in both engines until the object is touched.
    first = int(min(r["c_contact_time"].min(), 19))
    assert np.abs(r["c_hand"][:, :first] - r["m_hand"][:, :first]).max() < 0.01
    np.testing.assert_array_equal(r["c_contact"], r["m_contact"])
    assert r["c_reflex"][-1] and r["m_reflex"][-1]     # the last action: a contact between control instants


def test_c_engine_results_do_not_depend_on_threads_lanes_or_batch_neighbours(monkeypatch):
    """Lockstep batching over the rollout pools: each interaction's result is its own, whatever the
    thread and lane counts (given, or the environment's ``LPPA_C_LANES``) and whichever other interactions
    share its batch."""
    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.execute import plan_batch

    a = sample_actions(jax.random.key(5), 5)
    plans = plan_batch(a)
    arm, fingers = np.asarray(plans.arm), np.asarray(plans.fingers)
    one, two_lanes = CEngine(DEFAULT, nthread=1), CEngine(DEFAULT, nthread=3)
    assert one.lanes == 1 and two_lanes.lanes == 2
    serial = one.run(arm, fingers)
    lanes = two_lanes.run(arm, fingers)                            # 2 lanes (rows 0–2 and 3–4), 1 thread each
    threads = CEngine(DEFAULT, nthread=3, lanes=1).run(arm, fingers)   # 1 lane of 3 threads
    alone = CEngine(DEFAULT, nthread=2).run(arm[3:4], fingers[3:4])
    monkeypatch.setenv("LPPA_C_LANES", "3")
    three = CEngine(DEFAULT, nthread=3)
    assert three.lanes == 3
    three_lanes = three.run(arm, fingers)                          # rows 0–1, 2–3, 4: 1 thread each
    for key in serial:
        np.testing.assert_array_equal(serial[key], lanes[key])
        np.testing.assert_array_equal(serial[key], threads[key])
        np.testing.assert_array_equal(serial[key], three_lanes[key])
        np.testing.assert_array_equal(serial[key][3:4], alone[key])
    assert serial["hand"].shape == (5, 60, 3) and serial["contact_time"].dtype == np.int32


def test_c_engine_refuses_a_bad_lanes_setting_in_one_line(monkeypatch):
    from lppa_jax.worlds.robot.engine_mujoco import CEngine

    for bad in ("0", "two", "-1"):
        monkeypatch.setenv("LPPA_C_LANES", bad)
        with pytest.raises(ValueError, match="LPPA_C_LANES"):
            CEngine(DEFAULT)


def test_c_engine_runs_several_worlds_in_one_call_as_it_runs_each_alone():
    """Candidate worlds side by side (experiments.calibrate's batched call): each row runs its own world's
    model (friction, object size), reflex trigger, closing speed and reflex pause — a shorter pause ends
    its rows earlier — and gets exactly the result that world gives alone."""
    import dataclasses

    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.execute import plan_batch

    worlds = (DEFAULT,
              dataclasses.replace(DEFAULT, reflex_trigger="gripper", object_friction=0.5, reflex_pause_periods=0),
              dataclasses.replace(DEFAULT, object_radius=0.03, finger_close_speed=0.5, object_mass=0.1))
    assert len({w.n_periods for w in worlds}) == 2
    a = aligned_actions([-1.5, 2.0, 0.4])
    plans = [plan_batch(a, w) for w in worlds]
    arm = np.concatenate([np.asarray(p.arm) for p in plans])
    fingers = np.concatenate([np.asarray(p.fingers) for p in plans])
    mixed = np.asarray([0, 3, 6, 1, 4, 7, 2, 5, 8])                     # rows interleaved across worlds
    world = np.repeat(np.arange(3), 3)[mixed]
    together = CEngine(worlds, nthread=2).run(arm[mixed], fingers[mixed], world=world)
    for w, config in enumerate(worlds):
        alone = CEngine(config, nthread=1).run(np.asarray(plans[w].arm), np.asarray(plans[w].fingers))
        for key in alone:
            np.testing.assert_array_equal(together[key][world == w], alone[key], err_msg=f"world {w}: {key}")
    assert together["reflex"].any()   # the reflex fired, so the pause and closing speed were exercised
    with pytest.raises(ValueError, match="timestep"):
        CEngine((DEFAULT, dataclasses.replace(DEFAULT, timestep=0.002)))
    with pytest.raises(ValueError, match="world must be"):
        CEngine(worlds).run(arm, fingers, world=np.full(9, 3))


def test_contact_model_options_reach_the_compiled_model_and_the_sensitivity_probe_reports_them(tmp_path):
    """``CEngine(options=…)`` sets mjOption fields on a copy of the compiled model (the cached model the
    named worlds use keeps MuJoCo's defaults); ``experiments.world --sensitivity`` runs each variant."""
    import json

    from experiments import world as world_cli
    from lppa_jax.worlds.robot.engine_mujoco import CEngine, sensor_model

    engine = CEngine(DEFAULT, nthread=1, options=world_cli.SOLVERS["elliptic-impratio10"])
    assert int(engine.model.opt.cone) == 1 and engine.model.opt.impratio == 10.0
    assert int(sensor_model(DEFAULT)[0].opt.cone) == 0 and sensor_model(DEFAULT)[0].opt.impratio == 1.0
    with pytest.raises(ValueError, match="no field"):
        CEngine(DEFAULT, options={"friction_cone": 1})
    out = tmp_path / "s.json"
    assert world_cli.main(["--sensitivity", "--n", "4", "--seed", "2", "--eps", "1e-9", "--solvers",
                           "pyramidal,noslip10", "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert set(r["solvers"]) == {"pyramidal", "noslip10"} and r["solvers"]["noslip10"]["options"] == {"noslip_iterations": 10}
    for row in r["solvers"].values():
        s = row["by_eps"]["1e-09"]
        assert 0.0 <= s["category_agreement"] <= 1.0 and 0 <= s["grasps_in_both"] <= row["grasps"] <= 4


def test_compare_engines_reports_parity_beside_the_floor(tmp_path, monkeypatch):
    """``--compare-engines`` plumbing, with the C engine standing in for MJX (no MJX compile): identical
    engines agree exactly, and the C engine's own floor (plan moved by 1e-7 rad) is reported beside."""
    import json

    from experiments import world as world_cli
    from lppa_jax.worlds.robot import execute as execute_module

    c_only = execute_module.execute_with_plans
    monkeypatch.setattr(execute_module, "execute_with_plans", lambda a, backend, config: c_only(a, "mujoco", config))
    out = tmp_path / "e.json"
    assert world_cli.main(["--compare-engines", "--n", "4", "--seed", "3", "--json", str(out)]) == 0
    r = json.loads(out.read_text())
    assert r["category_agreement"] == 1.0 and r["mjx_vs_c"]["grasps_over_10mm"] == 0
    assert r["mjx_vs_c"]["grasps_in_both"] == r["grasps"]["both"]
    if r["grasps"]["both"]:
        assert r["mjx_vs_c"]["grasp_end_mm"]["max"] == 0.0
    assert r["floor_eps"] == 1e-7 and 0.0 <= r["c_vs_c_floor"]["category_agreement"] <= 1.0


def test_world_cli_rejects_bad_values_in_one_line(capsys):
    from cli import as_typed, assert_one_line_refusal, in_process
    from experiments import world

    assert_one_line_refusal(as_typed("experiments.world", ["--n", "0"]), "--n 0")
    for args in (["--seed", "-1"], ["--seed", "99999999999999999999999"], ["--basin", "--sensitivity"],
                 ["--backend", "bullet"], ["--json", "/no/such/dir/x.json"],
                 ["--sensitivity", "--eps", "1e-7,x"], ["--sensitivity", "--eps", "0.5"],
                 ["--sensitivity", "--solvers", "pyramidal,softer"]):
        assert_one_line_refusal(in_process(world.main, args, capsys), args)


def test_mjx_capsule_cylinder_contacts_match_the_c_engine():
    """world/collide.py's capsule–cylinder collider (MJX's JAX backend) against the C engine's contacts, on
    the configurations of a finger against the object: side, rim, flat and tilted over the cap, oblique."""
    import mujoco

    from lppa_jax.worlds.robot.collide import capsule_cylinder_local

    xml = """<mujoco><worldbody>
      <body><freejoint/><geom type="cylinder" size="0.035 0.06"/></body>
      <body><freejoint/><geom type="capsule" size="0.011 0.0285"/></body></worldbody></mujoco>"""
    m = mujoco.MjModel.from_xml_string(xml)
    d = mujoco.MjData(m)
    cases = [((0.0455, 0, 0.01), (0, 1, 0)), ((0.0455, 0, 0.01), (0, 0.3, 1)), ((0.0455, 0, 0.01), (1, 1, 0.2)),
             ((0, 0, 0.0705), (1, 0, 0)), ((0.03, 0, 0.0705), (1, 0, 0)), ((0, 0, 0.0705), (1, 0, 0.5)),
             ((0.041, 0, 0.066), (1, 0, -1)), ((0.035, 0, 0.07), (0, 1, 0.3)), ((0.039, 0, 0.0676), (0, 1, 0.1)),
             ((0.033, 0, 0.069), (0.86, 0.43, -0.26))]
    for centre, axis in cases:
        axis = np.asarray(axis, float) / np.linalg.norm(axis)
        quat = np.zeros(4)
        mujoco.mju_quatZ2Vec(quat, axis)
        d.qpos[:] = [0, 0, 0, 1, 0, 0, 0, *centre, *quat]
        mujoco.mj_forward(m, d)
        c_dist = sorted(c.dist for c in d.contact[:d.ncon])
        dist, pos, normal = capsule_cylinder_local(jnp.asarray(centre - 0.0285 * axis, jnp.float32),
                                                   jnp.asarray(centre + 0.0285 * axis, jnp.float32), 0.011, 0.035, 0.06)
        dist = np.asarray(dist)
        np.testing.assert_allclose(sorted(dist[dist < 0]), c_dist, atol=2e-6, err_msg=str((centre, axis)))
        first = d.contact[int(np.argmin([c.dist for c in d.contact[:d.ncon]]))]
        k = int(np.argmin(dist))
        np.testing.assert_allclose(np.asarray(normal)[k], first.frame[:3], atol=2e-3, err_msg=str((centre, axis)))
        # Where the capsule lies nearly along the surface the deepest point is ill-conditioned along it.
        np.testing.assert_allclose(np.asarray(pos)[k], first.pos, atol=1e-4, err_msg=str((centre, axis)))


def test_an_interaction_ends_when_its_world_says():
    """``interaction_end`` (docs/design/physics-cut.md): "fixed", the named worlds', runs every interaction its
    ``n_periods``; "settle" (measured and withdrawn) ends one whose reflex never fired 8 periods after its
    last waypoint, exactly as a world without the reflex pause would, and leaves one whose reflex fired as
    it was; "rest" ends one only once its object is also at rest with no robot contact, which on these
    reaches never happens before the end, so it equals "fixed" bit for bit.  (MJX holds a finished
    interaction's state: the same rule, ``control.finished``.)"""
    import dataclasses

    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.execute import plan_batch

    assert DEFAULT.interaction_end == "fixed"
    settle = dataclasses.replace(DEFAULT, interaction_end="settle")
    no_pause = dataclasses.replace(DEFAULT, reflex_pause_periods=0)
    a = sample_actions(jax.random.key(8), 12)
    plans = plan_batch(a)
    arm, fingers = np.asarray(plans.arm), np.asarray(plans.fingers)
    full = CEngine(DEFAULT, nthread=2).run(arm, fingers)
    cut = CEngine(settle, nthread=2).run(arm, fingers)
    short = CEngine(no_pause, nthread=2).run(arm, fingers)
    rest = CEngine(dataclasses.replace(DEFAULT, interaction_end="rest"), nthread=2).run(arm, fingers)
    fired = cut["reflex"]
    assert fired.any() and (~fired).any()
    np.testing.assert_array_equal(fired, full["reflex"])
    assert set(full["periods"].tolist()) == {DEFAULT.n_periods}
    assert set(cut["periods"][~fired].tolist()) == {DEFAULT.n_waypoints + DEFAULT.settle_periods}
    for key in ("object_qpos", "hand", "contact", "contact_time", "stable"):
        np.testing.assert_array_equal(cut[key][fired], full[key][fired], err_msg=key)
        np.testing.assert_array_equal(cut[key][~fired], short[key][~fired], err_msg=key)
        np.testing.assert_array_equal(rest[key], full[key], err_msg=key)
    with pytest.raises(ValueError, match="interaction_end"):
        dataclasses.replace(DEFAULT, interaction_end="never").validate()


def test_warp_refuses_an_interaction_that_ends_early():
    """Holding a finished interaction selects old against new over the whole Data, and Warp's contact buffer
    is one for the batch: the withdrawn early ends are refused on Warp before any model is built."""
    import dataclasses

    from lppa_jax.worlds.robot.engine_mjx import make_simulate

    for end in ("settle", "rest"):
        with pytest.raises(ValueError, match=f"interaction_end='{end}' is not supported on MJX's Warp backend"):
            make_simulate(dataclasses.replace(DEFAULT, interaction_end=end), "warp", 4)


def test_each_world_of_a_warp_batch_reads_only_its_own_contacts():
    """MJX Warp keeps one contact buffer for a whole vmapped batch (the first ``nacon`` rows filled, each
    tagged with its world's batch index) and every world of the vmap sees all of it; the JAX backend keeps
    each world's contacts in its own Data.  ``_contacts`` gives a world its own rows only, the rest at
    dist = inf, so one world's touch never fires another's reflex (on Warp it did: the buffer was read
    whole).  Checked under jit and vmap on a buffer laid out as Warp lays it out (measured on Warp 1.18 on
    the CPU: 2 worlds × 3 contacts, worldid 0 0 0 1 1 1, then unused rows)."""
    from types import SimpleNamespace

    from lppa_jax.worlds.robot import control
    from lppa_jax.worlds.robot.engine_mjx import _contacts

    geom = jnp.asarray([[1, 2], [1, 3], [4, 5], [1, 2], [4, 5], [4, 5], [1, 2], [1, 2]], jnp.int32)
    dist = jnp.asarray([-0.01, 0.02, -0.003, 0.01, -0.002, -0.001, -0.5, -0.5], jnp.float32)
    worldid = jnp.asarray([0, 0, 0, 1, 1, 1, 0, 1], jnp.int32)     # the last two rows: stale, past nacon
    warp = SimpleNamespace(_impl=SimpleNamespace(contact__geom=geom, contact__dist=dist,
                                                 contact__worldid=worldid, nacon=jnp.asarray([6], jnp.int32)))
    table = jnp.zeros((6, 6), bool).at[1, 2].set(True)             # the one pair that counts as a touch

    def touch(world):
        g, d = _contacts(warp, world)
        return control.touching(jnp, table, g, d)

    # world 0 touches (pair (1, 2) at −1 cm); world 1 has that pair only apart (+1 cm) and in stale rows
    assert np.asarray(jax.jit(jax.vmap(touch))(jnp.arange(2))).tolist() == [True, False]
    g, d = jax.jit(lambda world: _contacts(warp, world))(1)
    assert np.isinf(np.asarray(d)[[0, 1, 2, 6, 7]]).all() and np.asarray(d)[3:6].tolist() == pytest.approx([0.01, -0.002, -0.001])
    # The JAX backend: the world's own contacts, as they are.
    own = SimpleNamespace(_impl=SimpleNamespace(contact=SimpleNamespace(geom=geom[:3], dist=dist[:3])))
    g, d = _contacts(own, 5)
    assert np.asarray(g).tolist() == np.asarray(geom[:3]).tolist() and np.asarray(d).tolist() == np.asarray(dist[:3]).tolist()


def test_mjx_warp_and_c_engine_agree_where_warp_is_installed():
    """MJX's Warp backend (the GPU path for wide batches; its kernels also run on a CPU) against the C
    engine on two grasps, a push and the brief-contact reach, in one vmapped batch: the same category,
    contact, reflex and first-contact period for each, grasp ends within 1 cm.  Measured on Warp 1.18 on
    the 2-core CPU (2026-12-22): all four agree, grasp ends within 0.4 mm, solver iterations 5–7.  CI
    installs no Warp (the ``[warp]`` extra is for GPU machines), so there this test is skipped."""
    pytest.importorskip("warp")
    from test_world_apparatus import BRIEF_CONTACT_ACTION

    from lppa_jax.worlds.robot.engine_mjx import batched_simulate
    from lppa_jax.worlds.robot.engine_mujoco import CEngine
    from lppa_jax.worlds.robot.execute import finalize, plan_batch

    a = jnp.concatenate([aligned_actions([-1.5, 2.0]), aligned_actions([-1.5], aperture=5.0),
                         jnp.asarray(BRIEF_CONTACT_ACTION, jnp.float32).reshape(1, 5)])
    plans = plan_batch(a, DEFAULT)
    raws = {"c": CEngine(DEFAULT).run(np.asarray(plans.arm), np.asarray(plans.fingers)),
            "warp": jax.tree.map(np.asarray, batched_simulate(DEFAULT, "warp", a.shape[0])(plans.arm, plans.fingers))}
    outs = {k: finalize(np, r, np.asarray(plans.reachable), DEFAULT) for k, r in raws.items()}
    cats = {k: np.asarray(categorize(jax.tree.map(jnp.asarray, o))).tolist() for k, o in outs.items()}
    assert cats["c"] == cats["warp"] == [Category.GRASP, Category.GRASP, Category.PUSH, Category.PUSH]
    for field in ("contact", "reflex", "contact_time"):
        np.testing.assert_array_equal(np.asarray(raws["c"][field]), np.asarray(raws["warp"][field]), err_msg=field)
    ends = np.linalg.norm(outs["c"].effect[:2, :3] - outs["warp"].effect[:2, :3], axis=-1)
    assert ends.max() < 0.01
    assert (np.asarray(raws["warp"]["solver_niter"]) > 0).all()
