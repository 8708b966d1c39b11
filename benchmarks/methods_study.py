"""The methods study: what learns fastest from corrections on images, and how it stands a teacher's
mistakes. A, B, C, BD-COACH, CLIC-Explicit and HG-DAgger on the tuned preset, on the reacher, the
cluttered pusher, Car Racing and Duckie Racing, 7 sessions a variant over 20 minutes, taught by
the ideal simulated teacher on two seed sets; then on the reacher, one seed set, each of the CLIC
repository's teacher models at one level (docs/teaching.md) and the human-like teacher; and A and
C with DrQ's random shift on both reacher seed sets (candidates for the tuned default), A with
the shift at more batch updates a step, the default so chosen on unseen seeds and on both seed
sets, at higher learning-rate floors, under each teacher model, and with credit assignment and a
label margin under the human-like teacher. Every
session's policy is scored alone on 5 held-out episodes every 2 minutes of teacher time, so that
the minutes to 2x and 1.5x of the teacher's level are read off the policy alone.

    python -m benchmarks.methods_study --out DIR [--only NAME ...] [--workers W] [--plan | --report-only]

Each part is one `tasks.sweep` folder under DIR (`benchmarks.studies`: resumable, `--plan` prints
the cost); DIR/sessions.csv holds each finished session's figures and `tasks.ablation` writes the
report.
"""

from __future__ import annotations

from benchmarks.ablation_study import report
from benchmarks.car_study import CAR_PACE
from benchmarks.claims_study import PUSHER_PACE, REACHER_PACE
from benchmarks.duckie_study import DUCKIE_PACE
from benchmarks.studies import Part, run_study

METHODS = ("A", "B", "C", "bd-coach", "clic", "hg-dagger")
"""The variants compared: the paper's ablation, its successors, and the intervention baseline."""
HELD_OUT_CURVE = ("--held-out-episodes", "5", "--held-out-every", "2")
"""The policy alone at minutes 0, 2, ..., 20, on the same 5 held-out episodes of its seed each time."""
TASKS = (("reacher", (), REACHER_PACE), ("pusher-cluttered", ("--scene", "cluttered"), PUSHER_PACE),
         ("car_racing", (), CAR_PACE), ("duckie", (), DUCKIE_PACE))
"""(name, its options, pace): the pusher on its cluttered scene, where the image carries distractors."""
TEACHER_NOISES = (("direction", ("teacher-direction-noise=60",)),
                  ("biased-direction", ("teacher-direction-noise=30", "teacher-direction-bias=15")),
                  ("magnitude", ("teacher-magnitude-noise=1",)),
                  ("action", ("teacher-action-noise=0.5",)),
                  ("partial", ("teacher-partial=0|1",)),
                  ("threshold", ("teacher-threshold=0.2",)),
                  ("absolute", ("teacher-absolute=true",)),
                  ("human", ("teacher-preset=human",)))
"""Each of CLIC's teacher models at one level (CLIC's own where it has one: docs/teaching.md): 60
degrees turns a third of the signs of a 2-D correction, 30 with CLIC's bias of 15; then the
human-like teacher (`--teacher-preset human`: late, mistaken, one key at a time)."""
ENCODER_OPTIONS = (("shift", ("random-shift=4",), 1.3),)
"""(name, its settings, its update's cost over none): the encoder options the tuned default may take
on the reacher, A and C with each on both seed sets. DrQ's shift of 4 pixels: its 3-minute pointer
halved A's held-out cost on two seeds, at 1.3x an update (docs/teaching.md, encoder options)."""
UPDATE_GRID = ("random-shift=4", "replay-interval=1,2")
"""The tuned default (A with the shift) with a batch update every step and every 2nd against its
every 5th: DrQ's augmentation is what lets a learner take more updates of the same data without
learning it by heart, and without it every step cost 1.8x for a modest gain (docs/hyperparameters.md).
10 minutes a session, past the targets' minutes 4 and 8."""
UPDATE_MINUTES = 10.0
UPDATE_PACE = 2.0
"""A session's wall time with the shift and an update every step over a plain one's (REACHER_PACE):
reacher-default-s200 took 36 minutes for 7 sessions on 1 worker, 0.26 a minute against 0.11."""
CHOSEN_DEFAULT = ("random-shift=4", "replay-interval=1")
"""The reacher's tuned default chosen by the parts above (A with these), named so that its check
measures it whatever the default is by then."""
SCHEDULE_GRID = ("learning-rate-floor=0.0002,0.0005",)
"""The default's learning rate ends at its floor: it holds 2.5e-3 for 2 minutes, halves every 40 s
and reaches 5e-5 at about minute 6, after which the default's curve gains little (on seeds
200-206 the median held-out cost over the teacher's is 1.37x at minute 8 and 1.47x at 20).
Whether the floor is why: floors 4 and 10 times higher, against the default's parts of the same seeds."""
CHECK_SEED = 200
"""The seed set the chosen default is checked on, over the whole 20 minutes: neither of the sets it
was chosen on."""
NOISE_SEED = 0
"""The seed set the teacher models teach."""
IDEAL_DEFAULT_PART = f"reacher-default-s{NOISE_SEED}"
"""The tuned default taught by the ideal teacher over 20 minutes on the teacher models' seeds: the
level each teacher model's best method is held to (benchmarks.methods_table.teacher_targets_table)."""
HUMAN_CREDIT = ("credit-window=0.65", "credit-start=0.25")
"""Credit assignment over the human-like teacher's delays (0.25-0.65 s holds 90% of them:
docs/results/teacher-study.md): the default with it is taught by that teacher too, since a person
corrects late and the ideal teacher's choice of the default could not see it."""
HUMAN_MARGIN = ("label-margin=0.1",)
"""Labels kept 10% of the half-range inside the bounds: under the human-like teacher the default's
head saturated at a corner of the action space in some sessions (seed 0: a constant action, the
held-out cost 0.39 from minute 2 to 20, above the home level's 0.14), where a label at the bound
keeps pushing a tanh's pre-activation out and its gradient vanishes."""
HUMAN_REMEDIES = (("credit", HUMAN_CREDIT), ("margin", HUMAN_MARGIN), ("credit-margin", (*HUMAN_CREDIT, *HUMAN_MARGIN)))
"""The default's remedies for a person's mistakes, each taught by the human-like teacher."""
NOISE_METHODS = ("A", "C", "bd-coach", "clic", "hg-dagger")
"""The variants the noisy teachers teach (B is A without freezing; absolute corrections are not for
BD-COACH, CLIC and HG-DAgger, whose parts leave them out)."""


def plan() -> list[Part]:
    """The ideal teacher on every task (seed sets 0 and 100), the reacher's encoder options and
    update rates (both seed sets), the default chosen (three seed sets) and its learning-rate
    floors (two), then the reacher's noisy teachers, each beside the default under it, and the
    default's remedies under the human-like teacher (credit assignment, a label margin)."""
    parts = []
    for seed in (0, 100):
        for name, options, pace in TASKS:
            task = name.split("-")[0]
            parts.append(Part(f"{name}-s{seed}", task, METHODS, seed, grid=("preset=tuned",),
                              options=(*options, *HELD_OUT_CURVE), pace=pace))
    for seed in (0, 100):
        for name, settings, cost in ENCODER_OPTIONS:
            parts.append(Part(f"reacher-{name}-s{seed}", "reacher", ("A", "C"), seed, grid=("preset=tuned", *settings),
                              options=HELD_OUT_CURVE, pace=REACHER_PACE * cost))
    for seed in (0, 100):
        parts.append(Part(f"reacher-updates-s{seed}", "reacher", ("A",), seed, grid=("preset=tuned", *UPDATE_GRID),
                          options=HELD_OUT_CURVE, minutes=UPDATE_MINUTES, pace=REACHER_PACE * UPDATE_PACE))
    # The default chosen, taught by the ideal teacher and by each teacher model: on unseen seeds
    # first (the check), then on the seed sets of the ideal teacher's parts, which give it a
    # same-seed comparison with A, B and C there and with the teacher models' parts (NOISE_SEED).
    def default_part(name: str, seed: int, settings: tuple[str, ...] = ()) -> Part:
        """The default with `settings` (grid axes: a teacher model, or learner settings) beside its own."""
        return Part(name, "reacher", ("A",), seed, grid=("preset=tuned", *settings, *CHOSEN_DEFAULT),
                    options=HELD_OUT_CURVE, pace=REACHER_PACE * UPDATE_PACE)
    parts.append(default_part(f"reacher-default-s{CHECK_SEED}", CHECK_SEED))
    # The same seeds with the shift alone: whether an update every step costs the late minutes.
    parts.append(Part(f"reacher-shift-a-s{CHECK_SEED}", "reacher", ("A",), CHECK_SEED,
                      grid=("preset=tuned", *ENCODER_OPTIONS[0][1]), options=HELD_OUT_CURVE,
                      pace=REACHER_PACE * ENCODER_OPTIONS[0][2]))
    parts += [default_part(f"reacher-default-s{seed}", seed) for seed in (NOISE_SEED, 100)]
    parts += [default_part(f"reacher-floor-s{seed}", seed, SCHEDULE_GRID) for seed in (NOISE_SEED, 100)]
    # The parts of the teacher models run the methods as the ideal teacher's parts did (AS_PUBLISHED,
    # without the default's options); the default's own parts under each teacher beside them.
    for noise, grid in TEACHER_NOISES:
        variants = ("A", "C") if noise == "absolute" else NOISE_METHODS
        parts.append(Part(f"reacher-{noise}-s{NOISE_SEED}", "reacher", variants, NOISE_SEED,
                          grid=("preset=tuned", *grid), options=HELD_OUT_CURVE, pace=REACHER_PACE))
        parts.append(default_part(f"reacher-{noise}-default-s{NOISE_SEED}", NOISE_SEED, grid))
    parts += [default_part(f"reacher-human-{name}-default-s{NOISE_SEED}", NOISE_SEED,
                           (*dict(TEACHER_NOISES)["human"], *settings)) for name, settings in HUMAN_REMEDIES]
    return parts


def main(argv: list[str] | None = None) -> None:
    run_study(plan(), __doc__.split("\n\n")[0], "python -m benchmarks.methods_study", argv, report)


if __name__ == "__main__":
    main()
