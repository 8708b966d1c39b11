"""The Duckie Racing experiment (the paper's second benchmark): A, B and C under both presets over
20 minutes, 7 sessions a variant, taught by the state-based expert, each session's policy scored
alone on 10 held-out episodes every 4 minutes of teacher time; then basic D-COACH and DDPG (its
actor scored alone the same way); then the paper's own set-up, A, B and C taught by the shipped
image teacher (`--teacher policy`) under each preset; then the claims report.

    python -m benchmarks.duckie_study --out DIR [--only NAME ...] [--workers W] [--plan | --report-only]

Each part is one `tasks.sweep` folder under DIR (`benchmarks.studies`: resumable, `--plan` prints
the cost). At the end `tasks.ablation` writes DIR/report.md and DIR/curves.png over every folder
that has finished sessions. The target (issue 34): A's held-out return, median of 7, at least 0.6
of the expert's (aim 0.8).
"""

from __future__ import annotations

from benchmarks.ablation_study import report
from benchmarks.studies import Part, run_study

DUCKIE_PACE = 0.2
"""Wall minutes a simulated minute of a Duckie Racing session with its held-out curve takes on one
core (duckie-s0 on 2026-12-25: 42 sessions of 20 minutes in 5 094 s on 2 workers)."""
DUCKIE_DDPG_PACE = 0.75
"""The same for DDPG (2026-12-25: about 14.5 wall minutes a 20-minute session, two at a time)."""
HELD_OUT_CURVE = ("--held-out-episodes", "10", "--held-out-every", "4")
"""The policy alone at minutes 0, 4, ..., 20, on the same 10 held-out episodes of its seed each time."""


def plan() -> list[Part]:
    """Both presets taught by the expert, basic D-COACH and DDPG, then the image teacher's parts."""
    def part(name: str, variants: tuple[str, ...], grid: tuple[str, ...], pace: float = DUCKIE_PACE,
             teacher: str = "sim") -> Part:
        return Part(name, "duckie", variants, 0, grid=grid, options=HELD_OUT_CURVE, pace=pace, teacher=teacher)
    return [part("duckie-s0", ("A", "B", "C"), ("preset=tuned,paper",)),
            part("duckie-basic-s0", ("basic",), ("preset=tuned",)),
            part("duckie-ddpg", ("ddpg",), (), pace=DUCKIE_DDPG_PACE),
            # The paper's own set-up: every session taught by an image policy (the shipped checkpoint,
            # itself taught with D-COACH by the expert), the teacher baseline that policy driving.
            *(part(f"duckie-policy-{preset}-s0", ("A", "B", "C"), (f"preset={preset}",), teacher="policy")
              for preset in ("paper", "tuned"))]


def main(argv: list[str] | None = None) -> None:
    run_study(plan(), __doc__.split("\n\n")[0], "python -m benchmarks.duckie_study", argv, report)


if __name__ == "__main__":
    main()
