"""experiments.far_side: §9.4's chain, link by link, on known answers (plain arrays; L1 on four real reaches)."""
import numpy as np
import pytest

from experiments import far_side
from lppa_jax.names import STRATEGY_IDS

XY = (0.68, 0.0)


def _sweep(seeds=4, b=20, loop=200, rng=np.random.default_rng(0)):
    """runs.npz-like arrays of LPPA and random runs: near-side loop predictions always correct, far-side never;
    LPPA draws far-side reaches from region 1 and near ones from region 0 (the regions carry the side) and,
    late, only near ones; random keeps half and half in one region."""
    m = b + loop
    rows = []
    for strategy in ("lppa", "random"):
        for s in range(seeds):
            far = rng.random(m) < 0.5
            if strategy == "lppa":
                far[b + int(0.8 * loop):] = False
            rows.append((STRATEGY_IDS[strategy], s, far))
    far = np.stack([r[2] for r in rows])
    actions = np.zeros(far.shape + (5,), np.float32)
    actions[..., 0] = np.where(far, -0.1, 0.1)          # a·û < 0: the approach position lies beyond the object
    region = np.where(far, 1, 0).astype(np.int32)
    region[[i for i, r in enumerate(rows) if r[0] == STRATEGY_IDS["random"]]] = 0
    return {"run_strategy": np.asarray([r[0] for r in rows]), "run_seed": np.asarray([r[1] for r in rows]),
            "run_point": np.zeros(len(rows), int), "step_t": np.arange(b, m), "eval_t": np.asarray([b, m]),
            "memory_actions": actions, "memory_scored": np.ones(far.shape, bool), "memory_valid": np.ones(far.shape, bool),
            "memory_correct": ~far, "memory_region": region}


def test_eta_squared_known_answers():
    x = np.asarray([0, 0, 1, 1] * 50, float)
    assert far_side.eta_squared(x, np.asarray([0, 0, 1, 1] * 50)) == pytest.approx(1.0)
    assert far_side.eta_squared(x, np.asarray([0, 1, 0, 1] * 50)) == pytest.approx(0.0)
    assert far_side.eta_squared(np.zeros(10), np.arange(10) % 2) == 0.0


def test_each_link_reads_what_it_names():
    a = _sweep()
    l2 = far_side.predictability(a, XY, "random")
    assert l2["correct_near"] == 1.0 and l2["correct_far"] == 0.0 and l2["link"] == "holds" and l2["seeds"] == 4
    l3 = far_side.regions_carry_side(a, XY)
    assert l3["eta2_mean"] > 0.5 and l3["link"] == "holds"
    l4 = {s: far_side.avoidance(a, XY, s) for s in ("lppa", "random")}
    assert l4["lppa"]["far_share_late"] == 0.0 and l4["lppa"]["link"] == "holds"
    assert l4["random"]["link"] == "does not hold"
    # the regions no longer carry the side: L3 fails, and it is the first link that fails after L1
    a["memory_region"][:] = 0
    assert far_side.regions_carry_side(a, XY)["link"] == "does not hold"
    links = {"L1": {"link": "holds"}, "L2": {"random": l2}, "L3": far_side.regions_carry_side(a, XY),
             "L4": {"lppa": l4["lppa"]}}
    assert far_side.first_broken(links) == "L3 (does not hold)"
    # a seed without far-side scored predictions is left out of L2 and counted
    a["memory_scored"][4] = ~(a["memory_actions"][4, :, 0] < 0)
    assert far_side.predictability(a, XY, "random")["seeds_left_out"] == 1


def test_en_route_contacts_on_real_reaches():
    """L1 on a few reaches of the reference world: shares are shares, the two sides add up to the valid reaches."""
    from lppa_jax.worlds.robot.config import DEFAULT

    r = far_side.en_route_contacts(DEFAULT, 8, 11)
    assert r["sides"]["far"]["n"] + r["sides"]["near"]["n"] + r["invalid"] == 8
    for side in r["sides"].values():
        if side["n"]:
            assert 0.0 <= side["en_route_contact"] <= 1.0
            assert side["grasp"] + side["push"] + side["miss"] == pytest.approx(1.0)
    assert r["link"] in ("holds", "does not hold", "undecided", None)


def test_bad_input_is_one_line(tmp_path, capsys):
    sweep = tmp_path / "sweep"
    sweep.mkdir()
    np.savez(sweep / "runs.npz", **_sweep())
    out = ["--out", str(tmp_path / "links")]
    assert far_side.main([f"robot={tmp_path}", *out]) == 2
    assert far_side.main([f"nowhere={sweep}", *out]) == 2
    assert far_side.main([f"robot={sweep}", "--n", "1", *out]) == 2
    assert far_side.main([f"robot={sweep}", "--out", "/nonexistent/dir/x"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 4 and all(line.startswith("error: ") for line in err)


def test_the_figure_is_drawn_from_the_links(tmp_path):
    a = _sweep()
    side = {"n": 10, "en_route_contact": 0.1, "grasp": 0.3, "push": 0.7, "miss": 0.0}
    links = {"L1": {"sides": {"far": side, "near": dict(side, en_route_contact=0.0)}},
             "L2": {s: far_side.predictability(a, XY, s) for s in ("random", "lppa")}}
    far_side.figure({"robot": ("dir", links), "robot-literal": ("dir", links)}, str(tmp_path / "links.png"),
                    "python -m experiments.far_side robot=dir robot-literal=dir · a CPU · 2026-12-24 12:00 UTC")
    assert (tmp_path / "links.png").stat().st_size > 10_000
