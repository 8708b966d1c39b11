"""The methods study's table, made from a published part: the policy alone against the teacher at
fixed minutes, and the minutes to claim 3's levels, a session that never reaches one counting as
never."""

from collections.abc import Iterator

from PIL import Image

from benchmarks.methods_figures import draw_task, relative_curve
from benchmarks.methods_table import (METHODS_DATA, default_candidates_table, methods_sessions, methods_table,
                                      teacher_targets_table)
from tests.published_study import Written, write_published

TEACHER, HOME = 0.01, 0.14


def held_out(variant: str) -> dict[float, float]:
    """A is at 2x the teacher's cost from minute 4 and at 1.2x from minute 8; C stays at 3x."""
    if variant == "C":
        return {float(minute): 3 * TEACHER for minute in range(0, 21, 2)}
    return {float(minute): (HOME if minute < 4 else 2 * TEACHER if minute < 8 else 1.2 * TEACHER)
            for minute in range(0, 21, 2)}


def test_a_part_s_rows_read_the_held_out_curve(tmp_path):
    key = {"part": "reacher-s0", "point": "preset=tuned", "commit": "c", "task": "reacher", "preset": "tuned",
           "metric": "cost", "minutes": 20, "final": 0.015, "teacher": TEACHER, "home": HOME, "corrections": 100,
           "realtime_factor": 10}
    shifted = key | {"part": "reacher-shift-s0", "point": "preset=tuned random-shift=4", "variant": "C"}
    write_published(tmp_path / METHODS_DATA[0], (
        Written(key | {"variant": variant, "seed": seed, "held_out": held_out(variant)[20.0]}, held_out(variant))
        for variant in ("A", "C") for seed in range(5)))
    # a later publication's part: the tables read every publication
    write_published(tmp_path / METHODS_DATA[-1], (
        Written(shifted | {"seed": seed, "held_out": 3 * TEACHER}, held_out("C")) for seed in range(5)))
    table = methods_table("reacher")(tmp_path)
    assert "| 0-4 | ideal | C, random-shift=4 | 5 | 3.00" in table  # the part's learner setting beside its variant
    a, c = ([line for line in table.splitlines() if line.startswith(f"| 0-4 | ideal | {variant} |")][0]
            for variant in ("A", "C"))
    assert a.split(" | ")[4:] == ["2.00 [2.00-2.00] / 2.00 [2.00-2.00]", "1.20 [1.20-1.20] / 1.20 [1.20-1.20]",
                                  "1.20 [1.20-1.20] / 1.20 [1.20-1.20]", "4 [4-4] (5 of 5)", "8 [8-8] (5 of 5) |"]
    assert c.endswith("| never [never-never] (0 of 5) | never [never-never] (0 of 5) |")
    assert "No part of the methods study on car_racing" in methods_table("car_racing")(tmp_path)

    candidates = default_candidates_table(tmp_path).splitlines()
    assert candidates[2].startswith("| A | 0-4 | 5 |") and candidates[2].endswith("| 0-4: 2.00 <= 2, 1.20 <= 1.5 (met) |")
    assert candidates[4].startswith("| C, random-shift=4 | 0-4 | 5 |") and candidates[4].endswith("(not met) |")

    sessions = methods_sessions(tmp_path)
    minutes, relative = relative_curve(sessions[0])
    assert minutes[[0, 2, 4]].tolist() == [0.0, 4.0, 8.0] and relative[[2, 4]].tolist() == [2.0, 1.2]
    draw_task("reacher", sessions, tmp_path / "methods-reacher.png")  # one panel: one seed set, one teacher
    assert Image.open(tmp_path / "methods-reacher.png").size == (572, 462)


def test_each_teacher_model_s_best_method_is_held_to_the_ideal_teacher_s_default(tmp_path):
    key = {"commit": "c", "task": "reacher", "preset": "tuned", "metric": "cost", "minutes": 20, "teacher": TEACHER,
           "home": HOME, "corrections": 100, "realtime_factor": 10}
    human = "preset=tuned teacher-preset=human"
    finals = {("reacher-default-s0", "preset=tuned random-shift=4 replay-interval=1", "A"): 0.010,  # ideal teacher
              ("reacher-human-s0", human, "A"): 0.030, ("reacher-human-s0", human, "C"): 0.0125,
              ("reacher-human-default-s0", f"{human} random-shift=4 replay-interval=1", "A"): 0.02,
              ("reacher-action-s0", "preset=tuned teacher-action-noise=0.5", "C"): 0.014,
              ("reacher-partial-s0", "preset=tuned teacher-partial=0|1", "A"): 0.02,
              # the default's settings on the same seeds in another part: not the reference
              ("reacher-updates-s0", "preset=tuned random-shift=4 replay-interval=1", "A"): 0.001}

    def written(part: str, point: str, variant: str) -> Iterator[Written]:
        final = finals[part, point, variant]
        for seed in range(3):
            yield Written(key | {"part": part, "point": point, "variant": variant, "seed": seed, "held_out": final},
                          {0.0: HOME, 20.0: final})
    for folder, parts in ((METHODS_DATA[0], list(finals)[:1]), (METHODS_DATA[-1], list(finals)[1:])):
        write_published(tmp_path / folder, (row for part in parts for row in written(*part)))
    rows = {line.split(" | ")[0][2:]: line.split(" | ") for line in teacher_targets_table(tmp_path).splitlines()[2:]}
    human, action = rows["teacher-preset=human"], rows["teacher-action-noise=0.5"]
    assert human[1:3] == ["9 (0-2)", "C"]  # C's 0.0125 is below A's and the default's under this teacher
    assert human[4].startswith("0.0200") and human[5].startswith("0.0100")
    assert human[6:] == ["1.25 [1.25-1.25] (3)", "yes |"]  # C over the ideal default, seed by seed
    assert action[2] == "C" and action[4] == "-" and action[6:] == ["1.40 [1.40-1.40] (3)", "no |"]
    assert rows["teacher-partial=0\\|1"][6:] == ["2.00 [2.00-2.00] (3)", "no |"]  # its | is not a column
