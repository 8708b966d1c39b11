"""The paper's own set-up on Car Racing, and its correction rate put to the test.

The paper's Fig. 5: A, B and C under the paper's settings, each session taught for 20 minutes by an
image policy (here the shipped one, `--teacher policy`, itself taught with D-COACH), the mean of 30
sessions a variant. Here every session's policy is scored alone on 5 held-out episodes every 2
minutes of teacher time, so that the claims read the policy and not the curve the teacher steers.
Beside it: the tuned preset and the state-based expert, 7 sessions a variant, and DDPG (claim 4).
The paper preset counts teacher time at the paper's loop rate (`--steps-per-second 20.5`: 1230
steps a minute). Then the correction rate: the same set-up, 7 sessions a variant a point, over
alpha (0.3, 0.1 against the paper's 0.6), tau (the reference code's 1e-5 against the paper's
1.5e-5) and the steps a minute holds (50 a second, the car's own frame rate and this testbed's
simulated time, against the paper's 20.5); each point's sessions have the seeds of the first 7 of
the paper's set-up, which is the point they are compared with.

    python -m benchmarks.car_paper_study --out DIR [--only NAME ...] [--workers W] [--plan | --report-only]

Each part is one `tasks.sweep` folder under DIR (`benchmarks.studies`: resumable, `--plan` prints
the cost); DIR/sessions.csv holds each finished session's figures.
"""

from __future__ import annotations

from benchmarks.car_study import CAR_DDPG_PACE
from benchmarks.claims_study import HELD_OUT_CURVE
from benchmarks.studies import Part, run_study

CAR_CURVE_PACE = 0.55
"""Wall minutes a minute of a Car Racing session at 50 steps a second, with its held-out curve,
takes on one core: the session at x2.5 real time (benchmarks.car_study.CAR_PACE, 0.4) and 55
held-out episodes of at most 1000 frames (20 s) of the policy alone."""
CAR_PAPER_CLOCK_PACE = 0.3
"""The same at the paper's 20.5 steps a second: 0.41 of the steps, the same held-out episodes."""
PAPER_SEED_SETS = (0, 100, 200)
"""The paper's set-up in three seed sets of 10 sessions a variant (30 in all), so that a first set
of all three variants finishes before the next starts."""
RATE_POINTS = (("alpha", "alpha=0.3,0.1", CAR_PAPER_CLOCK_PACE), ("tau", "tau=1e-05", CAR_PAPER_CLOCK_PACE),
               ("clock", "steps-per-second=50", CAR_CURVE_PACE))
"""The correction-rate parts: each moves one of the paper's settings away from it."""


def plan() -> list[Part]:
    """The paper's set-up's first seed set (the rate study's base), the rate points, the other two
    seed sets, then the expert-taught sessions and DDPG."""
    def car(name: str, variants: tuple[str, ...], seed: int, grid: tuple[str, ...], sessions: int = 7,
            teacher: str = "policy", options: tuple[str, ...] = HELD_OUT_CURVE, pace: float = CAR_PAPER_CLOCK_PACE) -> Part:
        return Part(name, "car_racing", variants, seed, sessions=sessions, grid=grid, options=options, pace=pace,
                    teacher=teacher)
    abc = ("A", "B", "C")
    paper = [car(f"car-paper-policy-s{seed}", abc, seed, ("preset=paper",), sessions=10) for seed in PAPER_SEED_SETS]
    rates = [car(f"car-rate-{name}", abc, 0, ("preset=paper", axis), pace=pace) for name, axis, pace in RATE_POINTS]
    expert = [car("car-paper-expert-s0", abc, 0, ("preset=paper",), teacher="sim"),
              car("car-tuned-expert-s0", abc, 0, ("preset=tuned",), teacher="sim", pace=CAR_CURVE_PACE)]
    # DDPG learns from the env's reward alone and takes no preset.
    ddpg = car("car-ddpg-curve", ("ddpg",), 0, (), teacher="sim", pace=CAR_DDPG_PACE)
    return [paper[0], *rates, *paper[1:], *expert, ddpg]


def main(argv: list[str] | None = None) -> None:
    run_study(plan(), __doc__.split("\n\n")[0], "python -m benchmarks.car_paper_study", argv)


if __name__ == "__main__":
    main()
