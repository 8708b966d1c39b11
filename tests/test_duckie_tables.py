"""Duckie Racing's study table, made from a published part: each preset's variants against the
expert over time, how many reach issue 34's target, and the claims grouped by who taught."""

from benchmarks.claims_table import claims_by_teacher_table
from benchmarks.duckie_tables import DUCKIE_DATA, duckie_table
from tests.published_study import Written, write_published

EXPERT, HOME = 40000.0, 0.0


def held_out(variant: str, seed: int) -> dict[float, float]:
    """A climbs to 0.8 of the expert's return by minute 8 and holds; B and C reach 0.5 and stay."""
    top = 0.8 if variant == "A" else 0.5
    return {float(minute): EXPERT * (top * min(1.0, minute / 8) + 0.01 * seed) for minute in range(0, 21, 4)}


def test_each_preset_s_variants_are_read_off_the_held_out_curve(tmp_path):
    write_published(tmp_path / DUCKIE_DATA, (Written({
        "part": "duckie-s0", "point": f"preset={preset}", "variant": variant, "seed": seed, "commit": "c",
        "task": "duckie", "preset": preset, "metric": "return", "minutes": 20, "final": 30000.0, "teacher": EXPERT,
        "home": HOME, "held_out": held_out(variant, seed)[20.0], "corrections": 900, "frozen_fraction": 0.5,
        "realtime_factor": 4.0}, held_out(variant, seed), {second / 60: 30000.0 for second in range(10, 1201, 10)})
        for preset in ("tuned", "paper") for variant in ("A", "B", "C") for seed in range(3)))
    rows = [line.split(" | ") for line in duckie_table(tmp_path).splitlines()[2:] if line.startswith("| ")]
    assert [row[:4] for row in rows] == [["| the state-based expert", preset, variant, "3"]
                                         for preset in ("tuned", "paper") for variant in ("A", "B", "C")]
    a, b = rows[0], rows[1]
    assert a[5].startswith("0.81 [0.80-0.82] / 0.81") and a[6].startswith("0.81")  # minutes 8 and 20
    assert (a[9], b[9]) == ("3 of 3", "0 of 3")  # at least 0.6 of the expert's at minute 20
    assert b[8] == "never [never-never] (0 of 3)"  # 80% of the way from home to the expert: never

    claims = claims_by_teacher_table(tmp_path, DUCKIE_DATA)
    one = [line for line in claims.splitlines() if line.startswith("| 1:")]
    assert [line.split(" | ")[1:4] for line in one] == [["duckie", "the state-based expert", "paper"],
                                                       ["duckie", "the state-based expert", "tuned"]]
