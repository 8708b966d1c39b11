"""The ablation's claims measured on curves made to show them, in hand-built records (no sessions)."""

import numpy as np
import pytest

from dcoach.evaluation.claims import (HELD_OUT, NOT_REPRODUCED, NOT_SEPARATED, REPRODUCED, TAUGHT, UNKNOWN, claims,
                                      compared_curve)
from dcoach.evaluation.curve import Curve, held_out_curve
from dcoach.evaluation.variant_figures import (SessionFigures, gain_share, reach_levels, unlearning_ratio,
                                              variant_record)
from dcoach.scoring import COST, RETURN
from dcoach.session.summary import ReturnFigures, SessionSummary, SuccessFigures

SECONDS = np.arange(1, 20 * 60 + 1)
MINUTES = SECONDS / 60


def summary(final: float, home: float = 0.2, frozen: float | None = None, seed: int = 0, teacher: float = 0.01,
            task: str = "reacher", curve: list[dict] | None = None) -> SessionSummary:
    return SessionSummary(task=task, variant="A", seed=seed, minutes=20, steps=12000, corrections=5000,
                          final_cost=final, teacher_cost=teacher, home_cost=home, wall_s=100, realtime_factor=12,
                          frozen_fraction=frozen, first_frozen_minutes=None if frozen is None else 3.0, unfreezes=2,
                          held_out_curve=None if curve is None else tuple(curve))


def returns(final: float, held_out: float | None = None, teacher: float = 900.0, home: float = -50.0) -> SessionSummary:
    return summary(0.0).replace(metric="return", final_cost=None, teacher_cost=None, home_cost=None,
                                held_out_episodes=10 if held_out is not None else 0, held_out_return=held_out,
                                returns=ReturnFigures(return_episodes=5, final_return=final, teacher_return=teacher,
                                                      home_return=home))


def learns_then(late: float) -> np.ndarray:
    """A curve that falls from 0.2 to 0.02 by minute 8, then goes linearly to `late` by minute 20."""
    early = 0.02 + 0.18 * np.exp(-MINUTES)
    return np.where(MINUTES < 8, early, np.interp(MINUTES, [8, 20], [early[8 * 60], late]))


def record(variant, summaries, curves):
    """A variant's record from summaries and their per-second curves (in the metric's own values)."""
    return variant_record(variant, [SessionFigures.of(s.replace(variant=variant), SECONDS[:len(c)], c)
                                    for s, c in zip(summaries, curves)])


def points(values: list[float], every: float = 2.0, name: str = "cost") -> list[dict]:
    """A held-out curve's points at minutes 0, every, 2 every, ..."""
    return [{"minute": every * i, "episodes": 10, name: v, "success_rate": None} for i, v in enumerate(values)]


def by_claim(verdicts, number, words=""):
    found = [v for v in verdicts if v.claim == number and words in v.title]
    assert len(found) == 1, [v.title for v in verdicts]
    return found[0]


def test_a_return_is_negated_once_where_a_curve_is_read():
    s = SessionFigures.of(returns(800.0), SECONDS[:3], np.array([10.0, 20.0, 30.0]))
    assert s.final == -800.0 and s.home == 50.0 and s.teacher == -900.0 and s.span == 950.0
    np.testing.assert_array_equal(s.taught.losses, [-10.0, -20.0, -30.0])
    assert RETURN.shown(s.final) == 800.0 and COST.loss(0.3) == 0.3


def test_the_unlearning_ratio_and_the_gain_on_taught_curves():
    curve = Curve(TAUGHT, MINUTES, learns_then(0.04))
    assert curve.level_between(19, 20) == pytest.approx(np.mean(learns_then(0.04)[-60:]))
    assert unlearning_ratio(curve, None) > 1.4
    assert unlearning_ratio(Curve(TAUGHT, MINUTES, learns_then(0.02)), None) == pytest.approx(1.0, abs=0.05)
    assert unlearning_ratio(Curve(TAUGHT, MINUTES[:600], learns_then(0.04)[:600]), None) is None  # 10 min cannot
    flat = Curve(TAUGHT, MINUTES, np.full(len(SECONDS), 0.35))  # worse than holding still, and staying so
    flails = Curve(TAUGHT, MINUTES, np.where(MINUTES <= 1, 0.6, 0.2))  # flails, then holds still: no gain
    learning = Curve(TAUGHT, MINUTES, np.interp(MINUTES, [0, 20], [0.2, 0.02]))
    assert gain_share(flat, 0.2, 0.01) < 0 and gain_share(flails, 0.2, 0.01) == pytest.approx(0.0)
    assert gain_share(learning, 0.2, 0.01) > 0.7 and gain_share(learning, 0.2, 0.3) is None


def test_the_claims_hold_where_the_curves_show_them_and_not_otherwise():
    steady, unlearning = learns_then(0.02), learns_then(0.04)
    a = record("A", [summary(0.02, frozen=0.8, seed=i) for i in range(3)], [steady] * 3)
    b = record("B", [summary(0.04, seed=i) for i in range(3)], [unlearning + 0.001 * i for i in range(3)])
    slow_c = record("C", [summary(0.15, seed=i) for i in range(3)], [steady] * 3)
    level_c = record("C", [summary(0.021, seed=i) for i in range(3)], [steady] * 3)
    assert a.taught.values_at[20].median == pytest.approx(0.02, abs=1e-3)
    found = claims({"A": a, "B": b, "C": slow_c})
    one = by_claim(found, 1)
    assert one.outcome == REPRODUCED and one.curve == TAUGHT and "mean" in one.statistic
    assert any("on Car Racing only: reacher extends it" in line for line in one.details)
    assert by_claim(found, 2, "B against A").outcome == REPRODUCED
    assert by_claim(found, 2, "absolute rule").outcome == REPRODUCED
    level = claims({"A": a, "B": a, "C": level_c})
    assert by_claim(level, 1).outcome == NOT_REPRODUCED
    assert by_claim(level, 2, "B against A").outcome == NOT_SEPARATED  # equal curves: the interval holds 0
    assert by_claim(level, 2, "absolute rule").outcome == NOT_REPRODUCED
    assert [v.claim for v in claims({"A": a})] == []  # A alone tests no claim
    # C at half of A's gain, give or take each session's noise: the interval of C - A/2 holds 0
    spread_a = record("A", [summary(0.1 + 0.04 * (i - 1), seed=i) for i in range(3)], [steady] * 3)
    half_c = record("C", [summary(0.15 + 0.04 * (1 - i), seed=i) for i in range(3)], [steady] * 3)
    assert by_claim(claims({"A": spread_a, "C": half_c}), 1).outcome == NOT_SEPARATED


def test_the_claims_read_the_held_out_curve_where_every_session_has_one():
    taught = [learns_then(0.02)] * 2
    held = [summary(0.02, seed=i, curve=points([0.2, 0.05, 0.03, 0.03, 0.03, 0.03, 0.03, 0.03, 0.03, 0.03, 0.03]))
            for i in range(2)]
    a, b = record("A", held, taught), record("B", held, taught)
    assert compared_curve(a, b) == HELD_OUT and a.held_out.final == (0.03, 0.03)
    assert all(v.curve == HELD_OUT for v in claims({"A": a, "B": b}))
    partly = record("B", [held[0], summary(0.02, seed=1)], taught)
    assert partly.held_out is None and compared_curve(a, partly) == TAUGHT
    assert all(v.curve == TAUGHT for v in claims({"A": a, "B": partly}))


def test_a_dip_after_minute_ten_that_recovers_is_detected_and_a_steady_curve_is_not():
    """The paper's 'stage': B gets worse after minute 10 and recovers by the end, which neither the
    late level nor the ratio sees."""
    steady = points([0.2, 0.05, 0.03, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02])
    dipping = points([0.2, 0.05, 0.03, 0.02, 0.02, 0.02, 0.02, 0.08, 0.06, 0.03, 0.02])  # worst at minute 14
    a = record("A", [summary(0.02, seed=i, curve=steady) for i in range(3)], [learns_then(0.02)] * 3)
    b = record("B", [summary(0.02, seed=i, curve=dipping) for i in range(3)], [learns_then(0.02)] * 3)
    assert b.held_out.dip == pytest.approx((0.06, 0.06, 0.06)) and a.held_out.dip == (0.0, 0.0, 0.0)
    found = claims({"A": a, "B": b})
    assert by_claim(found, 2, "dips").outcome == REPRODUCED
    assert by_claim(found, 2, "absolute rule").outcome == NOT_REPRODUCED  # it ends where it was
    assert by_claim(claims({"A": a, "B": a}), 2, "dips").outcome == NOT_REPRODUCED


def test_a_variant_that_never_reaches_a_level_shows_as_never():
    reaching = points([0.2, 0.05, 0.015, 0.012, 0.012, 0.012, 0.012, 0.012, 0.012, 0.012, 0.012])  # 1.5x by min 4
    stuck = points([0.2] + [0.1] * 10)
    a = record("A", [summary(0.012, seed=i, curve=reaching) for i in range(3)], [learns_then(0.02)] * 3)
    c = record("C", [summary(0.1, seed=i, curve=stuck) for i in range(3)], [learns_then(0.02)] * 3)
    twice, one_and_a_half = reach_levels(COST)
    assert a.held_out.reach[twice] == (4.0, 4.0, 4.0) and c.held_out.reach[one_and_a_half] == (None, None, None)
    three = by_claim(claims({"A": a, "C": c}), 3)
    assert any(line.startswith("2x the teacher's cost, A: median 4.0 min") for line in three.details)
    assert any(line.startswith("1.5x the teacher's cost, C: never") and "0 of 3 reached" in line
               for line in three.details)
    assert any("95% of its own final gain" in line and "not comparable" in line for line in three.details)


def test_a_cost_whose_home_is_within_the_teachers_multiples_is_read_as_shares_of_the_way():
    """The pusher's home (0.145) is within 2x and 1.5x its teacher's cost (0.125): standing still
    would reach them at minute 0, so claim 3 reads 50% and 80% of the way from home to the teacher."""
    curve = points([0.145, 0.14, 0.134, 0.128, 0.126, 0.125, 0.125, 0.125, 0.125, 0.125, 0.125])
    pusher = [summary(0.125, home=0.145, teacher=0.125, seed=i, task="pusher", curve=curve) for i in range(3)]
    a = record("A", pusher, [np.full(len(SECONDS), 0.125)] * 3)
    c = record("C", pusher, [np.full(len(SECONDS), 0.125)] * 3)
    three = by_claim(claims({"A": a, "C": c}), 3)
    assert "already within 2x the teacher's cost" in three.details[0] and "median home 0.1450" in three.details[0]
    # 50% of the way is 0.135 (minute 4), 80% is 0.129 (minute 6).
    assert any(line.startswith("50% of the way from home to the teacher, A: median 4.0 min") for line in three.details)
    assert any(line.startswith("80% of the way from home to the teacher, C: median 6.0 min") for line in three.details)
    assert not any(line.startswith("2x the teacher's cost") for line in three.details)
    reacher = record("A", [summary(0.012, seed=i, curve=curve) for i in range(3)], [learns_then(0.02)] * 3)
    assert any(line.startswith("2x the teacher's cost, A:") for line in by_claim(claims({"A": reacher, "C": reacher}),
                                                                                   3).details)


def test_a_return_level_is_a_share_of_the_way_from_home_to_the_teacher():
    curve = points([-50.0, 400.0, 500.0, 700.0, 750.0, 800.0, 800.0, 800.0, 800.0, 800.0, 800.0], name="return")
    a = record("A", [returns(800.0).replace(held_out_curve=tuple(curve))], [learns_then(0.02)])
    # 50% of the way from -50 to 900 is 425 (minute 4), 80% is 710 (minute 8).
    half, most = reach_levels(RETURN)
    assert a.held_out.reach[half] == (4.0,) and a.held_out.reach[most] == (8.0,)


def test_a_zero_span_is_reported_not_divided():
    flat = np.full(len(SECONDS), 0.125)
    pusher = [summary(0.125, home=0.121 + 0.0001 * i, teacher=0.121, seed=i, task="pusher") for i in range(3)]
    ddpg = record("ddpg", pusher, [flat] * 3)
    four = by_claim(claims({"ddpg": ddpg}), 4)
    assert four.outcome == UNKNOWN and "not apart" in four.details[0]
    assert "1 of 3 sessions with a span (home - teacher) not positive, 2 under 10%" in four.details[1]
    learning = np.interp(MINUTES, [0, 20], [0.2, 0.02])
    wide = record("ddpg", [summary(0.02, seed=i) for i in range(3)] + [summary(0.02, home=0.0, seed=3)],
                  [learning] * 4)
    found = by_claim(claims({"ddpg": wide}), 4)
    assert found.outcome == NOT_REPRODUCED and "1 of 4 sessions with a span (home - teacher) not positive" \
        in found.details[1]
    still = record("ddpg", [summary(0.35, seed=i) for i in range(3)], [np.full(len(SECONDS), 0.35)] * 3)
    assert by_claim(claims({"ddpg": still}), 4).outcome == REPRODUCED


def test_a_held_out_curve_point_without_its_figure_is_refused_and_a_null_one_left_out():
    from dcoach.errors import SessionError
    curve = held_out_curve([{"minute": 0, "cost": 0.2}, {"minute": 2, "cost": None}, {"minute": 4, "cost": 0.1}], COST)
    assert curve.minutes.tolist() == [0.0, 4.0] and curve.kind == HELD_OUT
    with pytest.raises(SessionError, match="needs a 'minute' and a 'return'"):
        held_out_curve([{"minute": 0, "cost": 0.2}], RETURN)


def test_an_episodic_tasks_claim_one_is_judged_on_its_success_rate_too():
    from tasks.ablation import median_success

    def scored(rate):
        return summary(0.12).replace(success=SuccessFigures(success_rate=rate, teacher_success_rate=1.0,
                                                            episodes_scored=50, mean_success_seconds=8.0,
                                                            teacher_mean_success_seconds=3.0))
    assert median_success([scored(0.7), scored(0.8), scored(0.0)]) == 0.7
    assert median_success([summary(0.02)]) is None  # the reacher has no success rate


def test_a_task_scored_by_its_return_improves_upwards_and_unlearns_when_its_shortfall_grows():
    rising = 900.0 - 100 * learns_then(0.02) / 0.02  # up to 800 by minute 8, then held
    falling = 900.0 - 100 * learns_then(0.04) / 0.02  # ... then down to 700: the shortfall doubles
    a = record("A", [returns(800.0).replace(seed=i, task="car_racing") for i in range(3)], [rising] * 3)
    b = record("B", [returns(700.0).replace(seed=i, task="car_racing") for i in range(3)],
               [falling + i for i in range(3)])
    c = record("C", [returns(300.0).replace(seed=i, task="car_racing") for i in range(3)], [rising] * 3)
    assert a.taught.spread("improvement").median == 850.0
    assert RETURN.shown(a.taught.values_at[20].median) == pytest.approx(800, abs=5)
    assert a.taught.spread("unlearning").median == pytest.approx(1.0, abs=0.05) and b.taught.spread("unlearning").median > 1.4
    assert a.taught.spread("gain").median > 0.5 and b.taught.spread("gain").median < a.taught.spread("gain").median
    found = claims({"A": a, "B": b, "C": c})
    one = by_claim(found, 1)
    assert one.outcome == REPRODUCED and "the paper's own comparison (Car Racing)" in one.details[0]
    assert any("by means 0.41" in line for line in one.details)  # 350 / 850
    assert by_claim(found, 2, "B against A").outcome == REPRODUCED


def test_the_report_gives_the_claims_a_points_variants_can_speak_to():
    from tasks.ablation import claim_lines
    flat = record("ddpg", [summary(0.35, seed=i) for i in range(3)], [np.full(len(SECONDS), 0.35)] * 3)
    only_ddpg = claim_lines({"ddpg": flat}, {"ddpg": None}, 20)
    assert only_ddpg[0].startswith("- (4) DDPG without improvement in 20 min: reproduced (read on the taught curve")
    steady = record("A", [summary(0.02, seed=i) for i in range(3)], [learns_then(0.02)] * 3)
    heads = [line[:5] for line in claim_lines({"A": steady, "C": steady}, {}, 20) if line.startswith("- (")]
    assert heads == ["- (1)", "- (3)"]
    heads = [line[:5] for line in claim_lines({"A": steady, "B": steady, "C": steady}, {}, 20) if line.startswith("- (")]
    assert heads == ["- (1)", "- (2)", "- (2)", "- (2)", "- (3)"]
    assert claim_lines({"A": steady}, {}, 20) == []  # an epsilon sweep of A alone tests no claim


def test_a_return_session_too_short_for_an_episode_to_end_gives_unknown_figures_not_a_crash():
    from tasks.ablation import claim_lines, variant_table
    unscored = summary(0.0).replace(metric="return", final_cost=None, teacher_cost=None, home_cost=None,
                                    returns=ReturnFigures(return_episodes=0, final_return=None, teacher_return=None,
                                                          home_return=None))
    figures = record("A", [unscored] * 2, [np.zeros(3)] * 2)
    assert figures.taught.spread("final") is None and figures.taught.spread("improvement") is None
    assert figures.taught.spread("unlearning") is None and figures.minutes_to_95 == ()
    lines = claim_lines({"A": figures, "C": record("C", [unscored] * 2, [np.zeros(3)] * 2)}, {}, 0.05)
    assert lines[0].startswith("- (1) C below half of A's improvement: - (read on the taught curve")
    assert "| A | 2 | - (-) |" in variant_table({"A": figures}, {"A": None})[2]


def test_a_sparse_held_out_curve_is_read_between_its_points():
    """Points every 3 minutes have none in minutes 9-11: the line between 9 and 12 is read at 10."""
    curve = held_out_curve(points([0.2, 0.1, 0.05, 0.03, 0.06, 0.06, 0.06], every=3.0), COST)
    assert curve.level_between(9, 11) == pytest.approx(0.03 + (0.06 - 0.03) / 3)
    assert Curve(TAUGHT, MINUTES[:600], np.ones(600)).level_between(20, 21) is None


def test_claim_one_by_the_success_rate_reads_the_final_policies_where_the_held_out_curve_has_them():
    from tasks.ablation import HELD_OUT_SUCCESS, claim_lines

    def alone(rate):
        curve = [{**point, "success_rate": rate} for point in points([0.2] + [0.05] * 10)]
        return summary(0.05, curve=curve)
    a, c = record("A", [alone(0.9)] * 3, [learns_then(0.02)] * 3), record("C", [alone(0.2)] * 3, [learns_then(0.02)] * 3)
    assert a.held_out_success.median == 0.9 and record("A", [summary(0.05)], [learns_then(0.02)]).held_out_success is None
    lines = claim_lines({"A": a, "C": c}, {"A": 0.9, "C": 0.2}, 20, HELD_OUT_SUCCESS)
    assert f"- (1) by the success rate: reproduced (C's 0.20 is 0.22 of A's 0.90; {HELD_OUT_SUCCESS})" in lines


def test_the_report_of_a_sweep_folder_reads_the_held_out_curves_its_sessions_have(tmp_path):
    """A sweep folder made by hand (no sessions run): summaries with held-out curves, costs.csv files."""
    import json
    from dcoach.evaluation.grid import Point
    from dcoach.evaluation.sweep import MANIFEST_FILE, SweepFolder
    from tasks.ablation import folder_report
    folder, point = SweepFolder(tmp_path), Point((("preset", "paper"),))
    (tmp_path / MANIFEST_FILE).write_text(json.dumps({"task": "reacher", "variants": ["A", "B"], "seed": 0,
                                                      "sessions": 2, "minutes": 20.0, "grid": {}}))
    curves = {"A": [0.2, 0.05, 0.03, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02, 0.02],
              "B": [0.2, 0.05, 0.03, 0.02, 0.02, 0.02, 0.02, 0.04, 0.05, 0.05, 0.06]}
    for variant, values in curves.items():
        for index in range(2):
            session_dir = folder.session_dir(point, variant, index)
            session_dir.mkdir(parents=True)
            rows = [f"{t:.3f},{0.02 + 0.001 * index:.6f},0,0" for t in range(1, 20 * 60 + 1)]
            (session_dir / "costs.csv").write_text("time_s,cost,corrected,demonstration\n" + "\n".join(rows) + "\n")
            kept = summary(0.02, seed=index, curve=points([v + 0.001 * index for v in values])).replace(
                variant=variant, session_dir=str(session_dir))
            folder.save_result(point, variant, index, kept, "test")
    report = folder_report(tmp_path)[0]
    lines = [line for line in report.splitlines() if line.startswith("- (2)")]
    assert len(lines) == 3 and all("read on the held-out curve" in line for line in lines)
    assert lines[0].startswith("- (2) B unlearns after minute 10 and A does not (B against A): reproduced")
    assert "| A | 2 | 0.0200 (2.00) | 0.0205 |" in report  # the held-out column: the curves' last points
