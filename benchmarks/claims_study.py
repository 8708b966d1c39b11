"""The paper's claims on the arm, judged on the policy alone over time: A, B and C under both
presets on the plain reacher and pusher, 7 sessions a variant over 20 minutes, each session's
policy scored alone on 5 held-out episodes every 2 minutes of teacher time (`--held-out-every`),
beside the curve the teacher steered; then DDPG, 7 sessions a task, its actor scored alone the same
way (claim 4).

    python -m benchmarks.claims_study --out DIR [--only NAME ...] [--workers W] [--plan | --report-only]

Each part is one `tasks.sweep` folder under DIR (`benchmarks.studies`: resumable, `--plan` prints
the cost); DIR/sessions.csv holds each finished session's figures.
"""

from __future__ import annotations

from benchmarks.studies import ARM_DDPG_PACE, Part, run_study

HELD_OUT_CURVE = ("--held-out-episodes", "5", "--held-out-every", "2")
"""The policy alone at minutes 0, 2, ..., 20, on the same 5 held-out episodes of its seed each time."""
REACHER_PACE = 0.11
"""Wall minutes per simulated minute of a reacher session with its held-out curve, on one core:
the methods study's reacher-s0 (A, B, C, BD-COACH, CLIC, HG-DAgger) took 2684 s for 42 sessions on
2 workers (2026-12-24, commit e5919cb, nothing else running), 0.107."""
PUSHER_PACE = 0.12
"""The same for the pusher: its 42 sessions took 2972 s on 2 workers (2026-12-24, commit 1f1ca92,
nothing else running), 0.118; its episodes end early when the puck leaves."""


def plan() -> list[Part]:
    """The reacher first (the default task), then the pusher, then DDPG on each (it takes no
    preset: one point)."""
    return [Part("reacher-s0", "reacher", ("A", "B", "C"), 0, options=HELD_OUT_CURVE, pace=REACHER_PACE),
            Part("pusher-s0", "pusher", ("A", "B", "C"), 0, options=HELD_OUT_CURVE, pace=PUSHER_PACE),
            *(Part(f"{task}-ddpg", task, ("ddpg",), 0, grid=(), options=HELD_OUT_CURVE, pace=ARM_DDPG_PACE)
              for task in ("reacher", "pusher"))]


def main(argv: list[str] | None = None) -> None:
    run_study(plan(), __doc__.split("\n\n")[0], "python -m benchmarks.claims_study", argv)


if __name__ == "__main__":
    main()
