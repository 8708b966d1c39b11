"""The summary page's claims table, made from a published study: a study whose B dips after
minute 10 on the held-out curve while A holds is judged so, on the held-out curve."""

from collections import defaultdict

from benchmarks.claims_table import CLAIMS_DATA, claims_sessions, claims_table
from tests.published_study import Written, write_published

TEACHER, HOME = 0.01, 0.14


def held_out(variant: str, seed: int) -> dict[float, float]:
    """A learns and holds; B learns as well, then loses half its way back to home after minute 10."""
    curve = {float(minute): HOME - (HOME - 1.5 * TEACHER) * min(1.0, minute / 8) for minute in range(0, 21, 2)}
    if variant == "B":
        curve.update({minute: curve[minute] + 0.06 + 0.001 * seed for minute in (14.0, 16.0, 18.0, 20.0)})
    return curve


def write_study(folder, variants=("A", "B")) -> None:
    write_published(folder, (Written({
        "part": "reacher-s0", "point": "preset=paper", "variant": variant, "seed": seed, "commit": "c",
        "task": "reacher", "preset": "paper", "metric": "cost", "minutes": 20, "final": 0.015, "teacher": TEACHER,
        "home": HOME, "held_out": held_out(variant, seed)[20.0], "corrections": 100, "realtime_factor": 10},
        held_out(variant, seed), {second / 60: 0.015 for second in range(10, 1201, 10)})
        for variant in variants for seed in range(5)))


def test_a_published_dip_of_b_after_minute_10_is_found_on_the_held_out_curve(tmp_path):
    """The table reads every publication of the study: here A's sessions in the first, B's in the last."""
    variants_in = defaultdict(list)
    variants_in[CLAIMS_DATA[0]].append("A")
    variants_in[CLAIMS_DATA[-1]].append("B")
    for folder in CLAIMS_DATA:
        write_study(tmp_path / folder, variants_in[folder])
    sessions = claims_sessions(tmp_path)
    assert len(sessions) == 10 and sessions[5].held_out[14.0] > sessions[0].held_out[14.0]
    rows = {line.split(" | ")[0].lstrip("| "): line for line in claims_table(tmp_path).splitlines()
            if line.startswith("| 2:")}
    dips = rows["2: B dips after minute 10 and A does not (dips)"]
    assert "**reproduced**" in dips and "held out (policy alone)" in dips
    assert "A: 0 of 5 sessions dip" in dips and "B: 5 of 5 sessions dip" in dips
    assert "**reproduced**" in rows["2: B unlearns after minute 10 and A does not (B against A)"]
