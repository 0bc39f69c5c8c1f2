"""Decision rules of lppa_jax.results.verdicts on synthetic arrays (no world, no learner)."""
import numpy as np
import pytest

from lppa_jax.results import verdicts as V

B, L, S = 500, 2500, 10
STRATS = ("lppa", "random", "variance")


def synth(grasp_first=True, grasp_early=0.7, push_late=0.7, lp_sign=1.0, lppa_better=0.05, falls=0.5,
          far_late=0.1, seeds=S, two_families=True, rng=0, L=L):
    rng = np.random.default_rng(rng)
    R = seeds * len(STRATS)
    step_t = np.arange(B, B + L)
    run_seed = np.repeat(np.arange(seeds), len(STRATS))
    run_strategy = np.tile(np.arange(len(STRATS)), seeds)
    early = step_t < B + 0.4 * L
    late = step_t >= B + 0.8 * L
    p_grasp = np.where(early, grasp_early, np.where(late, 1 - push_late, 0.5))
    step_family = (rng.random((R, L)) < p_grasp).astype(np.int32)
    lp = np.zeros((R, L, 2), np.float32)
    lp[..., 0] = np.where(early, -0.02, np.where(late, 0.02, 0.0)) * lp_sign + rng.normal(0, 0.005, (R, L))
    lp[..., 1] = -lp[..., 0]
    eval_t = np.arange(B, B + L + 1, 100)
    base = 4.0 - falls * (eval_t - B) / L
    err = np.tile(base, (R, 1)) + rng.normal(0, 0.01, (R, eval_t.size))
    err[run_strategy == 2] += lppa_better * (eval_t >= 1500)
    M = B + L
    az = rng.uniform(-np.pi, np.pi, (R, M))
    far_p = np.where(np.arange(M) >= B + 0.8 * L, far_late, 0.5)
    far = rng.random((R, M)) < far_p
    # action a = object − P; far side ⇔ a_x < 0 (object on +x from the base)
    ax = np.where(far, -np.abs(np.cos(az)), np.abs(np.cos(az))) * 0.3
    actions = np.zeros((R, M, 5), np.float32)
    actions[..., 0], actions[..., 1] = ax, np.sin(az) * 0.3
    fam = np.zeros((R, 64), np.int32)
    fam[:, 1] = 1 if two_families else 0
    used = np.zeros((R, 64), bool)
    used[:, :2] = True
    split_t = np.full((R, 32), -1, np.int32)
    split_family = np.full((R, 32), -1, np.int32)
    split_t[:, :2] = [900, 1900] if grasp_first else [1900, 900]
    split_family[:, :2] = [1, 0]
    arrays = dict(step_t=step_t, run_seed=run_seed, run_strategy=run_strategy, step_family=step_family,
                  step_lp=lp, eval_t=eval_t, test_error=err, memory_actions=actions, region_family=fam,
                  region_used=used, split_t=split_t, split_family=split_family, split_n=np.full(R, 2))
    g = rng.integers(150, 170, seeds)
    summary = {"bootstrap": {"cluster_sizes": {"grasp": g.tolist(), "push": (2 * g + rng.integers(-5, 5, seeds)).tolist()}},
               "strategies": {"lppa": {"hand_error": {}}}}
    return summary, arrays


def hand(summary, grasp_fast=True, meet=True, seeds=S):
    t = np.arange(500, 3001, 250)
    x = (t - 500) / 2500
    fast, slow = 5 * np.exp(-6 * x) + 1, 5 * (1 - x) ** 3 + 1
    g, p = (fast, slow) if grasp_fast else (slow, fast)
    if not meet:
        p = p + 3
    rng = np.random.default_rng(1)
    summary["strategies"]["lppa"]["hand_error"] = {
        "t": t.tolist(), "per_seed_grasp": (g + rng.normal(0, .05, (seeds, t.size))).tolist(),
        "per_seed_push": (p + rng.normal(0, .05, (seeds, t.size))).tolist()}
    # random region choice: both families fall alike (the ordering is then LPPA's: claim 9.1-lppa)
    summary["strategies"]["random"] = {"hand_error": {
        "t": t.tolist(), "per_seed_grasp": (slow + rng.normal(0, .05, (seeds, t.size))).tolist(),
        "per_seed_push": (slow + rng.normal(0, .05, (seeds, t.size))).tolist()}}
    return summary


def test_all_reproduced_on_thesis_like_data():
    s, a = synth()
    hand(s)
    got = {cid: v.verdict for cid, _, v in V.all_verdicts(s, a)}
    assert got == {cid: V.REPRODUCED for cid, _, _ in V.CLAIMS}, got


@pytest.mark.parametrize("kw,claim", [
    (dict(grasp_first=False), "8.2"),
    (dict(grasp_early=0.3), "8.7a"),
    (dict(push_late=0.3), "8.7a"),
    (dict(lp_sign=-1.0), "8.7b"),
    (dict(lppa_better=-0.05), "8.8"),
    (dict(falls=-0.5), "8.8-falls"),
    (dict(far_late=0.45), "9.4"),
])
def test_each_rule_rejects_its_opposite(kw, claim):
    s, a = synth(**kw)
    got = {cid: v.verdict for cid, _, v in V.all_verdicts(s, a)}
    assert got[claim] == V.NOT_REPRODUCED, (claim, got[claim])


def test_cluster_ratio_rules():
    s, a = synth()
    assert V.clusters_ratio(s, a).verdict == V.REPRODUCED
    s["bootstrap"]["cluster_sizes"]["push"] = [5 * g for g in s["bootstrap"]["cluster_sizes"]["grasp"]]
    assert V.clusters_ratio(s, a).verdict == V.NOT_REPRODUCED
    s["bootstrap"]["cluster_sizes"]["grasp"][0] = 0          # precondition: a seed without grasp cluster
    v = V.clusters_ratio(s, a)
    assert v.verdict == V.NOT_REPRODUCED and "9 of 10" in v.explanation


def test_hand_rules():
    s, a = synth()
    assert V.hand_error_order(s, a).verdict == V.INCONCLUSIVE      # not recorded
    assert V.hand_error_order(hand(s), a).verdict == V.REPRODUCED
    assert V.hand_error_order(hand(s, grasp_fast=False), a).verdict == V.NOT_REPRODUCED
    assert V.hand_error_order(hand(s, meet=False), a).verdict == V.NOT_REPRODUCED
    he = hand(s)["strategies"]["lppa"]["hand_error"]
    he["per_seed_grasp"] = [[None] * len(row) for row in he["per_seed_grasp"]]   # no seed has a grasp family
    v = V.hand_error_order(s, a)
    assert v.verdict == V.INCONCLUSIVE and "no seed has a grasp-family" in v.explanation


def test_hand_order_is_lppas_compares_with_random_paired_by_seed():
    s, a = synth()
    assert V.hand_order_is_lppas(s, a).verdict == V.INCONCLUSIVE           # not recorded
    hand(s)
    v = V.hand_order_is_lppas(s, a)
    assert v.verdict == V.REPRODUCED and v.numbers["random_gap"] == pytest.approx(0.0, abs=0.02)
    s["strategies"]["random"]["hand_error"] = dict(s["strategies"]["lppa"]["hand_error"])   # random the same
    assert V.hand_order_is_lppas(s, a).verdict != V.REPRODUCED
    del s["strategies"]["random"]
    assert "strategies.random.hand_error" in V.hand_order_is_lppas(s, a).explanation


def test_point_arrays_is_one_grid_points_runs():
    s, a = synth()
    R = a["run_seed"].size
    a["run_point"] = np.tile([0, 1], R // 2 + 1)[:R]
    a["bootstrap_categories"] = np.zeros((S, B), np.int32)
    one = V.point_arrays(a, 1)
    rows = np.flatnonzero(a["run_point"] == 1)
    np.testing.assert_array_equal(one["step_family"], a["step_family"][rows])
    np.testing.assert_array_equal(one["run_point"], 0)
    np.testing.assert_array_equal(one["step_t"], a["step_t"])                  # not per run
    np.testing.assert_array_equal(one["bootstrap_categories"], a["bootstrap_categories"])   # per seed
    assert V.strategy_rows(one, "lppa").size == (a["run_strategy"][rows] == 0).sum()


def test_missing_family_or_data_is_inconclusive():
    s, a = synth(two_families=False)
    for fn in (V.grasp_splits_first, V.exploration_order, V.lp_crossover):
        v = fn(s, a)
        assert v.verdict == V.INCONCLUSIVE and "grasp and a push" in v.explanation
    del a["test_error"]
    assert V.lppa_below_variance(s, a).verdict == V.INCONCLUSIVE


def test_few_seeds_and_noise_are_inconclusive():
    s, a = synth(seeds=1)
    assert V.exploration_order(s, a).verdict == V.INCONCLUSIVE
    s, a = synth(lppa_better=0.0)
    assert V.lppa_below_variance(s, a).verdict in (V.INCONCLUSIVE, V.NOT_REPRODUCED)


def test_decide_and_intervals():
    assert V.decide((0.6, 0.8), 0.5) == V.REPRODUCED
    assert V.decide((0.2, 0.5), 0.5) == V.NOT_REPRODUCED
    assert V.decide((0.4, 0.6), 0.5) == V.INCONCLUSIVE
    assert V.decide((0.1, 0.2), 0.5, above=False) == V.REPRODUCED
    m, ci, n = V.t_interval([1.0, 2.0, 3.0])
    assert m == 2.0 and n == 3 and ci[0] == pytest.approx(2 - 4.303 / np.sqrt(3), rel=1e-3)
    lo, hi = V.clopper_pearson(9, 10)
    assert lo == pytest.approx(0.555, abs=1e-3) and hi == pytest.approx(0.9975, abs=1e-3)
    assert V.combine([V.REPRODUCED, V.INCONCLUSIVE]) == V.INCONCLUSIVE
    assert V.combine([V.REPRODUCED, V.NOT_REPRODUCED, V.INCONCLUSIVE]) == V.NOT_REPRODUCED


def test_a_short_run_with_few_seeds_is_marked_not_judged():
    """3 seeds × 1000 interactions (the README's quick toy run): every claim that names a thesis time is too
    short, the others have too few seeds; the rule's own verdict is kept beside the mark."""
    s, a = synth(seeds=3, L=500, falls=-0.5)
    hand(s, seeds=3)
    got = {cid: v for cid, _, v in V.all_verdicts(s, a)}
    for cid in V.THESIS_TIMES:
        v = got[cid]
        assert v.verdict.startswith(V.TOO_SHORT) and "needs t ≥ 3000" in v.verdict and "ends at t = 1000" in v.verdict
        assert "needs ≥ 6 seeds, and this run has 3" in v.verdict and not V.judged(v)
        assert v.verdict.count("(") == 1 and v.verdict.endswith(")")          # no nested parentheses
        assert [label for label, _ in v.unjudged] == [V.TOO_SHORT, V.TOO_FEW_SEEDS]
        assert v.numbers["rule_verdict"] in (V.REPRODUCED, V.NOT_REPRODUCED, V.INCONCLUSIVE)
    for cid in ("7.2", "8.8-falls"):   # no thesis time named: only the seeds count
        assert got[cid].verdict.startswith(V.TOO_FEW_SEEDS), got[cid].verdict
    assert got["8.8-falls"].numbers["rule_verdict"] == V.NOT_REPRODUCED   # what the rule alone said


def test_full_length_runs_are_judged_and_seeds_alone_can_mark():
    s, a = synth()
    hand(s)
    assert all(V.judged(v) for _, _, v in V.all_verdicts(s, a))
    s, a = synth(seeds=5)
    hand(s, seeds=5)
    assert all(v.verdict.startswith(V.TOO_FEW_SEEDS) for _, _, v in V.all_verdicts(s, a))
    s, a = synth(L=2400)   # ends at 2900: the late window starts at 2420, before the thesis's 2500
    got = {cid: v.verdict for cid, _, v in V.all_verdicts(s, a)}
    assert all(got[c].startswith(V.TOO_SHORT) for c in V.THESIS_TIMES)
    assert not got["7.2"].startswith((V.TOO_SHORT, V.TOO_FEW_SEEDS))   # decided on the bootstrap alone


def test_needed_end_is_the_thesis_timeline_at_its_bootstrap():
    assert {c: V.needed_end(c, 500) for c in V.THESIS_TIMES} == {c: 3000 for c in V.THESIS_TIMES}
    assert V.needed_end("7.2", 500) is None and V.needed_end("8.8-falls", 500) is None
    assert V.needed_end("8.8", 120) == 3570 and V.needed_end("8.7b", 2600) == 2601   # window already after 2500


def test_report_says_which_claims_this_run_cannot_judge_and_reads_the_lp_sign():
    from lppa_jax.results import report

    s, a = synth(seeds=3, L=500)
    text = report.render(s, a, [], {"world": "toy", "seeds": 3, "interactions": 1000, "bootstrap": 500})
    assert f"**{len(V.CLAIMS)} of {len(V.CLAIMS)} claims cannot be judged on this run**" in text
    rows = [line for line in text.splitlines() if line.startswith("| Fig. 8.7b")]
    key = rows[0].split("**inconclusive**: too short to judge (")[1].split(")")[0]
    assert len(rows) == 1 and f"- **{key}**: needs t ≥ 3000: its window t ≥ b + 0.8 L must reach" in text
    assert "LP < 0 means its predictions are becoming *less* accurate" in text
    assert "(R" in rows[0] and "needs t ≥" not in rows[0]          # the reason by its key; the legend says it
    full = report.render(*synth(), [], {"world": "toy"})
    assert "cannot be judged" not in full and "too short" not in full


def test_a_short_runs_report_says_each_thing_once_keeps_shares_in_range_and_says_never():
    """The quick run's report: the "too short" reason once per row (in the verdict, not again in the
    numbers); share intervals inside [0, 1]; a family that never split reads "never"; the 8.2 count names
    its denominator; every claim is shown beside its own figure (§9.4 beside Fig. 9.4)."""
    import re

    from lppa_jax.results import report

    s, a = synth(seeds=3, L=500, grasp_early=0.5, push_late=0.5)
    a["split_n"][a["run_strategy"] == 0] = 0            # LPPA seed 0 never splits, seed 1 splits grasp only
    lppa = np.flatnonzero(a["run_strategy"] == 0)
    a["split_n"][lppa[0]] = 0
    a["split_family"][lppa[1], :2] = 1
    a["split_n"][lppa[1:]] = 2
    text = report.render(s, a, [], {"world": "toy", "seeds": 3, "interactions": 1000, "bootstrap": 500})
    for line in text.splitlines():
        if line.startswith("| Fig") or line.startswith("**Verdict:**"):
            assert line.lower().count("too short to judge") <= 1, line
            assert line.count("needs ≥ 6 seeds") <= 1, line
    got = {cid: v for cid, _, v in V.all_verdicts(s, a)}
    for key in ("grasp_share_early_ci", "push_share_late_ci"):
        lo, hi = got["8.7a"].numbers[key]
        assert 0.0 <= lo <= hi <= 1.0, (key, lo, hi)
    assert 0.0 <= got["9.4"].interval[0]
    first = got["8.2"].numbers["first_split_t_grasp_push"]
    assert ("never" in {tg for tg, _ in first} | {tp for _, tp in first}) and "1001" not in text
    assert re.search(r"grasp split first in \d of the 2 LPPA runs that split \(of 3 LPPA runs with both", text)
    assert report.CLAIM_FIGURES["9.4"] == ("9.4",)
    assert all(set(ids) & {"9.4"} == ({"9.4"} if cid == "9.4" else set())
               for cid, ids in report.CLAIM_FIGURES.items())


def test_report_gives_each_reason_once_in_a_legend_and_names_each_interval():
    """The quick run's report: each reason a claim cannot be judged is written once, as a keyed legend line,
    and the verdicts cite its key; no nested parentheses in a verdict; each interval names its number; the
    interval method is said once; one minus sign (U+2212) in the prose; "1 seed", never "1 seeds"."""
    import re

    from lppa_jax.results import report

    s, a = synth(seeds=3, L=500, falls=-0.5)
    hand(s, seeds=3)
    text = report.render(s, a, [], {"world": "toy", "seeds": 3, "interactions": 1000, "bootstrap": 500})
    legend = [line for line in text.splitlines() if re.match(r"- \*\*R\d\*\*: ", line)]
    reasons = [line.split(": ", 1)[1] for line in legend]
    assert len(reasons) == len(set(reasons)) >= 2
    for reason in reasons:
        assert text.count(reason) == 1, reason
    assert "needs ≥ 6 seeds, and this run has 3." in reasons
    rows = {line.split(" | ")[0][2:]: line for line in text.splitlines() if line.startswith("| Fig") or
            line.startswith("| §")}
    for cid, claim, v in V.all_verdicts(s, a, "toy"):
        row = rows[claim]
        assert re.search(r"\((R\d)\)", row), row
        if v.interval is not None:
            assert f"`{v.interval_of}` [" in row and v.interval_of in v.numbers, (cid, row)
        assert not re.search(r"\([^()]*\(", v.verdict), v.verdict                 # no nested parentheses
    assert text.count("**Intervals.**") == 1 and "is cut at that range" in text
    prose = "\n".join(line for line in text.splitlines() if not line.startswith("Rule:"))
    assert not re.search(r"(?<![\w`])-\d", prose), re.findall(r".{30}(?<![\w`])-\d.{10}", prose)
    assert "−" in text
    one = report.render(*synth(seeds=1), [], {"world": "robot", "seeds": 1, "interactions": 3000, "bootstrap": 500})
    assert "1 seeds" not in one and "World `robot`, 1 seed," in one


def test_words_say_rise_or_fall_and_runs_that_disagree_are_given_per_run():
    """A negative error drop reads as a rise; the relative gap's interval stays ≥ 0 (a gap cannot be
    negative); where runs split grasp first in one and push first in another, their leads are stated run by
    run, not averaged (the issue's [919, never], [never, 929] gave a "mean lead" of 5)."""
    s, a = synth(falls=-0.5)
    v = V.error_falls(s, a)
    assert v.numbers["lppa_drop"] < 0 and "LPPA rose by " in v.explanation and "−" not in v.explanation
    s, a = synth(falls=0.5)
    assert "LPPA fell by " in V.error_falls(s, a).explanation
    hand(s, seeds=S)
    rng = np.random.default_rng(3)
    he = s["strategies"]["lppa"]["hand_error"]
    he["per_seed_push"] = (np.asarray(he["per_seed_grasp"]) * (1 + rng.normal(0, 0.02, np.shape(he["per_seed_grasp"])))).tolist()
    v = V.hand_error_order(s, a)
    assert v.numbers["late_rel_gap_ci"][0] >= 0.0 and v.interval_of == "rel_fall_grasp_minus_push"
    s, a = synth(L=500)                  # the run ends at t = 1000: "never" is t = 1001
    lppa = np.flatnonzero(a["run_strategy"] == 0)
    a["split_n"][lppa] = 1
    a["split_t"][lppa[0], 0], a["split_family"][lppa[0], 0] = 919, 1      # grasp at 919, push never
    a["split_t"][lppa[1:], 0], a["split_family"][lppa[1:], 0] = 929, 0    # push at 929, grasp never
    v = V.grasp_splits_first(s, a)
    assert "mean_lead_interactions" not in v.numbers
    assert v.numbers["grasp_lead_per_run"] == ["> 81"] + ["< −71"] * (S - 1)
    a["split_t"][lppa[1:], 0], a["split_family"][lppa[1:], 0] = 900, 1    # all grasp first: a mean means something
    assert "grasp_lead_per_run" not in V.grasp_splits_first(s, a).numbers
