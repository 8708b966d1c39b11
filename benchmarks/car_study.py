"""The Car Racing experiment (the paper's headline): A tuned epsilon sweep, then A, B and C under
both presets over 20 minutes, two seed sets of 7, taught by the state-based expert, every session
ending with 10 held-out episodes of its policy alone; basic D-COACH and DDPG once; then the claims
report. The paper's own set-up (the image teacher, the policy scored over time) is
`benchmarks.car_paper_study`.

    python -m benchmarks.car_study --out DIR [--only NAME ...] [--workers W] [--plan | --report-only]

Each part is one `tasks.sweep` folder under DIR (`benchmarks.studies`: resumable, `--plan` prints
the cost). At the end `tasks.ablation` writes DIR/report.md and DIR/curves.png over every folder
that has finished sessions, claim 1 judged on the held-out return as well as on the session's own.
"""

from __future__ import annotations

from benchmarks.ablation_study import report
from benchmarks.studies import Part, run_study

CAR_PACE = 0.4
"""Wall minutes a simulated minute of a Car Racing session takes on one core: x2.5 real time (20
minutes of A in 473 s beside a study, docs/car-racing.md#speed)."""
CAR_DDPG_PACE = 1.4
"""The same for DDPG on the car (x0.7 real time at 10 gradient steps a simulated second:
30 s of driving in 41 s beside two study sessions on 2 cores)."""
HELD_OUT = ("--held-out-episodes", "10")


def plan() -> list[Part]:
    """The tuned epsilon sweep (A, 2 seeds), both presets on the first seed set, then on the second,
    then basic D-COACH and DDPG."""
    def part(name: str, variants: tuple[str, ...], seed: int, grid: tuple[str, ...], options=HELD_OUT,
             sessions: int = 7, pace: float = CAR_PACE) -> Part:
        return Part(name, "car_racing", variants, seed, sessions=sessions, grid=grid, options=options, pace=pace)
    # The reference's epsilon (0.0011) lies below the 0.0022-0.0030 the tuned B's error settles at
    # on the car (car-tuned-s0, seeds 0-2), so A never froze: a sweep above it.
    parts = [part("car-epsilon-tuned", ("A",), 0, ("preset=tuned", "ae-threshold=0.003,0.004,0.006"), sessions=2)]
    for seed in (0, 100):
        parts += [part(f"car-{preset}-s{seed}", ("A", "B", "C"), seed, (f"preset={preset}",))
                  for preset in ("tuned", "paper")]
    # DDPG learns from the env's reward alone and takes no session options.
    return parts + [part("car-basic-s0", ("basic",), 0, ("preset=tuned",)),
                    part("car-ddpg", ("ddpg",), 0, (), (), pace=CAR_DDPG_PACE)]


def main(argv: list[str] | None = None) -> None:
    run_study(plan(), __doc__.split("\n\n")[0], "python -m benchmarks.car_study", argv, report)


if __name__ == "__main__":
    main()
