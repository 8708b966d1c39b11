"""The Car Racing set-up's tables, made from a published car_paper_study: the claims grouped by
teacher (the rate points in none of them), and each rate point beside the paper's sessions of the
same seeds."""

from benchmarks.car_paper_tables import BASE_LABEL, CAR_PAPER_DATA, correction_rate_table, rate_claims_table
from benchmarks.claims_table import claims_by_teacher_table
from tests.published_study import Written, write_published

TEACHER, HOME = 900.0, -50.0


def held_out(variant: str, seed: int, fall: float) -> dict[float, float]:
    """Returns that climb to 800 by minute 8; B's fall by `fall` after minute 10."""
    curve = {float(minute): HOME + (800 - HOME) * min(1.0, minute / 8) + seed for minute in range(0, 21, 2)}
    if variant == "B":
        curve.update({minute: curve[minute] - fall for minute in (12.0, 14.0, 16.0, 18.0, 20.0)})
    return curve


SESSIONS = [("car-paper-policy-s0", "preset=paper", seed, 300.0) for seed in range(8)] + [
    ("car-rate-alpha", "preset=paper alpha=0.3", seed, 0.0) for seed in range(7)]
"""(part, point, seed, how far B falls): the paper's set-up, 8 seeds; a rate point, 7."""


def write_study(folder) -> None:
    write_published(folder, (Written({
        "part": part, "point": point, "variant": variant, "seed": seed, "commit": "c", "task": "car_racing",
        "preset": "paper", "metric": "return", "minutes": 20, "final": 850.0, "teacher": TEACHER, "home": HOME,
        "held_out": held_out(variant, seed, fall)[20.0], "corrections": 1000 + seed, "realtime_factor": 3},
        held_out(variant, seed, fall), {second / 60: 850.0 for second in range(10, 1201, 10)})
        for part, point, seed, fall in SESSIONS for variant in ("A", "B")))


def test_the_claims_are_judged_per_teacher_on_the_papers_sessions_only(tmp_path):
    write_study(tmp_path / "car")
    table = claims_by_teacher_table(tmp_path, "car")
    rows = [line for line in table.splitlines() if line.startswith("| 2:")]
    assert rows and all(" | car_racing | the shipped image policy | paper | A 8, B 8 | " in row for row in rows)
    dips = next(row for row in rows if "(dips)" in row)
    assert "**reproduced**" in dips and "B: 8 of 8 sessions dip" in dips  # the rate point's B, which holds, is not in it


def test_each_rate_point_stands_beside_the_papers_sessions_of_its_seeds(tmp_path):
    write_study(tmp_path / "car")
    rows = [line.split(" | ") for line in correction_rate_table(tmp_path, "car").splitlines()[2:] if line.startswith("| ")]
    assert [(row[0].lstrip("| "), row[1], row[2]) for row in rows] == [
        (BASE_LABEL, "A", "7"), (BASE_LABEL, "B", "7"), ("alpha 0.3", "A", "7"), ("alpha 0.3", "B", "7")]
    base_b, alpha_b = rows[1], rows[3]
    assert base_b[3] == "1003" and base_b[4].startswith("803 [") and base_b[5].startswith("503 [")  # seeds 0-6
    assert base_b[6].startswith("-300 [-300, -300]") and alpha_b[6].startswith("0 [0, 0]")
    dips = {row.split(" | ")[1]: row for row in rate_claims_table(tmp_path, "car").splitlines() if "(dips)" in row}
    assert "**reproduced**" in dips[BASE_LABEL] and "A 7, B 7" in dips[BASE_LABEL]  # B falls by 300 on seeds 0-6
    assert "**not reproduced**" in dips["alpha 0.3"]  # where it does not fall


def test_the_figure_draws_the_papers_sessions_mean_over_the_minutes_all_of_them_have(tmp_path):
    from benchmarks.car_paper_figures import draw, mean_curve, paper_sessions
    write_study(tmp_path / "data" / CAR_PAPER_DATA)
    sessions = paper_sessions(tmp_path / "data")
    assert {session.part for session in sessions} == {"car-paper-policy-s0"} and len(sessions) == 16
    b = [session.held_out for session in sessions if session.variant == "B"]
    minutes, mean, interval = mean_curve(b[:-1] + [{minute: b[-1][minute] for minute in (0.0, 12.0, 20.0)}])
    assert minutes.tolist() == [0.0, 12.0, 20.0]
    assert mean[2] == (HOME + 850 - 300) + 3.5 and interval[0][2] <= mean[2] <= interval[1][2]  # seeds 0-7
    draw(sessions, tmp_path / "figure.png")
    assert (tmp_path / "figure.png").stat().st_size > 10_000
