"""Contacts hold: no link of the arm, and not the puck, sinks more than 2 mm into what it touches.

The measurement is benchmarks/contacts.py's (every contact after every physics step); here on
fewer seeds. The contact parameters it checks are in assets/table.xml and assets/arm3dof.xml.
"""

import pytest

from benchmarks.contacts import LIMIT_MM, Penetration, pusher_random_actions, random_joint_targets


def worst_of(run, seeds: range, count: int) -> Penetration:
    total = Penetration()
    for seed in seeds:
        total.merge(run(seed, count))
    return total


def describe(measured: Penetration) -> str:
    pairs = ", ".join(f"{pair} {depth:.2f} mm" for pair, depth in sorted(measured.by_pair.items(), key=lambda i: -i[1]))
    return (f"worst penetration {measured.worst_mm:.2f} mm ({measured.worst_pair}) > {LIMIT_MM:g} mm; "
            f"{measured.over_limit} of {measured.contacts} contacts too deep; by pair: {pairs}")


@pytest.mark.parametrize("case, run, seeds, count", [
    ("random joint targets held 100 ms", random_joint_targets, range(8), 200),
    ("pusher under random actions", pusher_random_actions, range(5), 4),
])
def test_no_contact_penetrates_more_than_2_mm(case, run, seeds, count):
    measured = worst_of(run, seeds, count)
    assert measured.contacts > 0, f"{case}: no contact at all, so nothing was checked"
    assert measured.worst_mm <= LIMIT_MM, f"{case}: {describe(measured)}"
