"""The ablation's claims measured on cost curves made to show them (no sessions)."""

import numpy as np
import pytest

from dcoach.evaluation.claims import claims, mean_cost_between, unlearning_ratio, variant_figures
from dcoach.session.summary import SessionSummary

SECONDS = np.arange(1, 20 * 60 + 1)


def summary(final: float, home: float = 0.2, frozen: float | None = None) -> SessionSummary:
    return SessionSummary(task="reacher", variant="A", seed=0, minutes=20, steps=12000, corrections=5000,
                          final_cost=final, teacher_cost=0.01, home_cost=home, wall_s=100, realtime_factor=12,
                          frozen_fraction=frozen, first_frozen_minutes=None if frozen is None else 3.0, unfreezes=2)


def learns_then(late: float) -> np.ndarray:
    """A curve that falls from 0.2 to 0.02 by minute 8, then goes linearly to `late` by minute 20."""
    minutes = SECONDS / 60
    early = 0.02 + 0.18 * np.exp(-minutes)
    return np.where(minutes < 8, early, np.interp(minutes, [8, 20], [early[8 * 60], late]))


def test_mean_cost_between_and_the_unlearning_ratio():
    curve = learns_then(0.04)
    assert mean_cost_between(SECONDS, curve, 19, 20) == pytest.approx(np.mean(curve[-60:]))
    assert unlearning_ratio(SECONDS, curve) > 1.4
    assert unlearning_ratio(SECONDS, learns_then(0.02)) == pytest.approx(1.0, abs=0.05)
    assert unlearning_ratio(SECONDS[:600], curve[:600]) is None  # a 10-minute session cannot show it


def test_the_claims_hold_where_the_curves_show_them_and_not_otherwise():
    steady, unlearning = learns_then(0.02), learns_then(0.04)
    a = variant_figures([summary(0.02, frozen=0.8)] * 3, [(SECONDS, steady)] * 3, [4.0, 5.0, 6.0])
    b = variant_figures([summary(0.04)] * 3, [(SECONDS, unlearning)] * 3, [4.0] * 3)
    slow_c = variant_figures([summary(0.15)] * 3, [(SECONDS, steady)] * 3, [9.0] * 3)
    level_c = variant_figures([summary(0.021)] * 3, [(SECONDS, steady)] * 3, [5.0] * 3)
    assert a.minutes_to_95 == 5.0 and a.frozen_fraction == 0.8 and a.values_at[20] == pytest.approx(0.02, abs=1e-3)
    found = claims({"A": a, "B": b, "C": slow_c})
    assert found.c_below_half_of_a and found.c_share_of_a == pytest.approx(0.05 / 0.18)
    assert found.b_unlearns and not found.a_unlearns and found.unlearning_reproduced
    level = claims({"A": a, "B": a, "C": level_c})
    assert level.c_below_half_of_a is False and level.unlearning_reproduced is False
    assert claims({"A": a}).c_below_half_of_a is None


def test_an_episodic_tasks_claim_one_is_judged_on_its_success_rate_too():
    from dcoach.session.summary import SuccessFigures
    from tasks.ablation import median_success

    def scored(rate):
        return summary(0.12).replace(success=SuccessFigures(success_rate=rate, teacher_success_rate=1.0,
                                                            episodes_scored=50, mean_success_seconds=8.0,
                                                            teacher_mean_success_seconds=3.0))
    assert median_success([scored(0.7), scored(0.8), scored(0.0)]) == 0.7
    assert median_success([summary(0.02)]) is None  # the reacher has no success rate


def test_a_task_scored_by_its_return_improves_upwards_and_unlearns_when_its_shortfall_grows():
    from dcoach.session.summary import ReturnFigures

    def returns(final):
        return summary(0.0).replace(metric="return", final_cost=None, teacher_cost=None, home_cost=None,
                                    returns=ReturnFigures(return_episodes=5, final_return=final, teacher_return=900.0,
                                                          home_return=-50.0))
    rising = 900.0 - 100 * learns_then(0.02) / 0.02  # up to 800 by minute 8, then held
    falling = 900.0 - 100 * learns_then(0.04) / 0.02  # ... then down to 700: the shortfall doubles
    a = variant_figures([returns(800.0)] * 3, [(SECONDS, rising)] * 3, [5.0] * 3)
    b = variant_figures([returns(700.0)] * 3, [(SECONDS, falling)] * 3, [5.0] * 3)
    c = variant_figures([returns(300.0)] * 3, [(SECONDS, rising)] * 3, [9.0] * 3)
    assert a.improvement == 850.0 and a.teacher == 900.0 and a.values_at[20] == pytest.approx(800, abs=5)
    assert a.unlearning == pytest.approx(1.0, abs=0.05) and b.unlearning > 1.4
    assert a.gain > 0.5 and b.gain < a.gain  # upwards is better: B's late fall costs it gain
    found = claims({"A": a, "B": b, "C": c})
    assert found.c_share_of_a == pytest.approx(350 / 850) and found.c_below_half_of_a
    assert found.b_unlearns and not found.a_unlearns


def test_claim_one_is_judged_on_the_held_out_figure_where_every_session_has_one():
    """A session's own return is flattered by the teacher steering through the learner; the policy
    alone can tell another story, and then claim 1 says so."""
    from dcoach.session.summary import ReturnFigures

    def returns(final, held_out):
        return summary(0.0).replace(metric="return", final_cost=None, teacher_cost=None, home_cost=None,
                                    held_out_episodes=10 if held_out is not None else 0, held_out_return=held_out,
                                    returns=ReturnFigures(return_episodes=5, final_return=final, teacher_return=900.0,
                                                          home_return=-100.0))
    curve = [(SECONDS, 900.0 - 100 * learns_then(0.02) / 0.02)]
    a = variant_figures([returns(850.0, 800.0), returns(850.0, 700.0), returns(850.0, 900.0)], curve * 3, [5.0] * 3)
    c = variant_figures([returns(800.0, 300.0)] * 3, curve * 3, [5.0] * 3)
    assert a.held_out == 800.0 and a.held_out_improvement == 900.0 and c.held_out_improvement == 400.0
    found = claims({"A": a, "C": c})
    assert found.c_below_half_of_a is False and found.c_share_of_a == pytest.approx(900 / 950)
    assert found.c_below_half_of_a_held_out and found.c_share_of_a_held_out == pytest.approx(400 / 900)
    partly = variant_figures([returns(800.0, 300.0), returns(800.0, None)], curve * 2, [5.0] * 2)
    assert partly.held_out is None and claims({"A": a, "C": partly}).c_below_half_of_a_held_out is None


def test_claim_four_ddpg_without_improvement_is_judged_on_its_gain_over_its_start_and_holding_still():
    """The gain is the share of the way from home to the teacher a session's last minute made over
    the better of its first minute and holding still: a flat curve has none, nor has one that
    flails at first and then holds still; a learning one has most of it."""
    from dcoach.evaluation.claims import gain_share
    minutes = SECONDS / 60
    flat = np.full(len(SECONDS), 0.35)  # worse than holding still, and staying so (the reacher's DDPG)
    flails_then_holds_still = np.where(minutes <= 1, 0.6, 0.2)
    learning = np.interp(minutes, [0, 20], [0.2, 0.02])  # from home to near the teacher's 0.01
    assert gain_share(SECONDS, flat, 0.2, 0.01, False) < 0
    assert gain_share(SECONDS, flails_then_holds_still, 0.2, 0.01, False) == pytest.approx(0.0)
    assert gain_share(SECONDS, learning, 0.2, 0.01, False) > 0.7
    assert gain_share(SECONDS[:90], learning[:90], 0.2, 0.01, False) is None  # 1.5 minutes cannot tell
    assert gain_share(SECONDS, learning, 0.2, 0.3, False) is None  # a teacher no better than home
    flat_ddpg = variant_figures([summary(0.35)] * 3, [(SECONDS, flat)] * 3, [None] * 3)
    learning_ddpg = variant_figures([summary(0.02)] * 3, [(SECONDS, learning)] * 3, [5.0] * 3)
    assert claims({"ddpg": flat_ddpg}).ddpg_without_improvement
    assert claims({"ddpg": learning_ddpg}).ddpg_without_improvement is False
    assert claims({"A": learning_ddpg}).ddpg_without_improvement is None
    rising_returns = np.interp(minutes, [0, 20], [-100.0, 800.0])  # a return: up is better
    assert gain_share(SECONDS, rising_returns, -100.0, 900.0, True) > 0.7
    assert gain_share(SECONDS, -rising_returns, -100.0, 900.0, True) < 0


def test_the_report_gives_the_claims_a_points_variants_can_speak_to():
    from tasks.ablation import claim_lines
    flat = variant_figures([summary(0.35)] * 3, [(SECONDS, np.full(len(SECONDS), 0.35))] * 3, [None] * 3)
    only_ddpg = claim_lines({"ddpg": flat}, {"ddpg": None}, 20)
    assert len(only_ddpg) == 1 and only_ddpg[0].startswith("- (4) DDPG without improvement in 20 min: reproduced")
    steady = variant_figures([summary(0.02)] * 3, [(SECONDS, learns_then(0.02))] * 3, [5.0] * 3)
    assert [line[:5] for line in claim_lines({"A": steady, "C": steady}, {}, 20)] == ["- (1)"]
    assert [line[:5] for line in claim_lines({"A": steady, "B": steady, "C": steady}, {}, 20)] == ["- (1)", "- (2)"]
    assert claim_lines({"A": steady}, {}, 20) == []  # an epsilon sweep of A alone tests no claim


def test_a_return_session_too_short_for_an_episode_to_end_gives_unknown_figures_not_a_crash():
    from dcoach.session.summary import ReturnFigures
    from tasks.ablation import claim_lines, ratio
    unscored = summary(0.0).replace(metric="return", final_cost=None, teacher_cost=None, home_cost=None,
                                    returns=ReturnFigures(return_episodes=0, final_return=None, teacher_return=None,
                                                          home_return=None))
    figures = variant_figures([unscored] * 2, [(SECONDS[:3], np.zeros(3))] * 2, [None] * 2)
    assert figures.final is None and figures.improvement is None and figures.teacher is None
    assert figures.unlearning is None and figures.gain is None and figures.minutes_to_95 is None
    assert ratio(figures.final, figures.teacher) is None
    assert claim_lines({"A": figures, "C": figures}, {}, 0.05) == [
        "- (1) C below half of A's improvement: - (C's share of A's: -)"]
