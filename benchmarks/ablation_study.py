"""The ablation study: A, B and C under both presets over 20 minutes, two seed sets of 7, on the
reacher, the pusher and the cluttered reacher, DDPG once per task, and the epsilon sweeps (the
cluttered pusher's among them); then the claims report.

    python -m benchmarks.ablation_study --out DIR [--only NAME ...] [--workers W] [--plan]

Each part is one `tasks.sweep` folder under DIR (`benchmarks.studies`: resumable, `--plan` prints
the cost). At the end `tasks.ablation` writes DIR/report.md and DIR/curves.png over every folder that
has finished sessions.
"""

from __future__ import annotations

from pathlib import Path

from benchmarks.studies import ARM_DDPG_PACE, Part, run_study
from dcoach.registry import task_spec

CLUTTERED_EPSILON = {preset: str(table["AgentConfig.ae_threshold"].value)
                     for preset, table in task_spec("reacher").scene_choices["cluttered"].items()}
"""epsilon on the cluttered reacher, by preset, as the registry has it (its `scene_choices`; why:
docs/presets.md, the cluttered reacher's epsilon)."""
CLUTTERED_S0_EPSILON_TUNED = "0.012"
"""The tuned epsilon reacher-cluttered-tuned-s0 (the first seed set) ran at, the first choice: A froze at least half of
only 3 of its 7 sessions (B and C do not use it)."""
CLUTTERED_EPSILON_SWEEP_TUNED = "0.016,0.020,0.025"
"""The tuned preset's epsilon sweep on the cluttered reacher (A, the first seed set)."""


def plan() -> list[Part]:
    """The study, most telling first: the first seed set of each part before the second."""
    window_epsilons = f"{CLUTTERED_S0_EPSILON_TUNED},{CLUTTERED_EPSILON['tuned']}"
    epsilon_parts = [
        Part("reacher-epsilon-tuned", "reacher", ("A",), 0, sessions=4,
             grid=("preset=tuned", "ae-threshold=0.005,0.008,0.010")),
        # The chosen tuned epsilon over the whole first seed set: reacher-s0's tuned A ran at
        # 0.006, the default then, which froze one of its 7 sessions for 9% of the time.
        Part("reacher-epsilon-tuned-7", "reacher", ("A",), 0, grid=("preset=tuned", "ae-threshold=0.007")),
        Part("reacher-epsilon-paper", "reacher", ("A",), 0, sessions=4,
             grid=("preset=paper", "ae-threshold=0.0035,0.005,0.007")),
        Part("reacher-cluttered-epsilon-tuned", "reacher", ("A",), 0,
             grid=("preset=tuned", f"ae-threshold={CLUTTERED_EPSILON_SWEEP_TUNED}"), options=("--scene", "cluttered")),
        # The reference's window of 50 batch updates (paper) in place of the tuned 10: the mean
        # over several scenes, where 10 follow each new scene's rise in the error.
        Part("reacher-cluttered-window-tuned", "reacher", ("A",), 0, grid=("preset=tuned", f"ae-threshold={window_epsilons}"),
             options=("--scene", "cluttered", "--ae-window", "50")),
        # Around the pusher's chosen 0.008 / 0.004 (pusher-s0 has them over 7 seeds).
        Part("pusher-epsilon-tuned", "pusher", ("A",), 0, sessions=4, grid=("preset=tuned", "ae-threshold=0.007,0.010")),
        Part("pusher-epsilon-paper", "pusher", ("A",), 0, sessions=4, grid=("preset=paper", "ae-threshold=0.003,0.006")),
        # The cluttered pusher's epsilon: B's error there (benchmarks.scene_errors on its policies),
        # then A at the plain table's epsilon and one above it a preset.
        Part("pusher-cluttered-b", "pusher", ("B",), 0, options=("--scene", "cluttered")),
        Part("pusher-cluttered-epsilon-tuned", "pusher", ("A",), 0, grid=("preset=tuned", "ae-threshold=0.008,0.012"),
             options=("--scene", "cluttered")),
        # 0.012 froze 5 of 7 for at least half: one step up, as on the cluttered reacher.
        Part("pusher-cluttered-epsilon-tuned-16", "pusher", ("A",), 0, grid=("preset=tuned", "ae-threshold=0.016"),
             options=("--scene", "cluttered")),
        Part("pusher-cluttered-epsilon-paper", "pusher", ("A",), 0, grid=("preset=paper", "ae-threshold=0.004,0.006"),
             options=("--scene", "cluttered")),
        # 0.006 froze 6 of 7 for at least half (seed 0: 44%): one step up, to see whether all 7
        # freeze and what that costs.
        Part("pusher-cluttered-epsilon-paper-8", "pusher", ("A",), 0, grid=("preset=paper", "ae-threshold=0.008"),
             options=("--scene", "cluttered"))]
    parts = []
    for seed in (0, 100):
        parts += [Part(f"reacher-s{seed}", "reacher", ("A", "B", "C"), seed),
                  Part(f"pusher-s{seed}", "pusher", ("A", "B", "C"), seed)]
        if seed == 0:
            parts += epsilon_parts
        epsilons = {**CLUTTERED_EPSILON, "tuned": CLUTTERED_S0_EPSILON_TUNED} if seed == 0 else CLUTTERED_EPSILON
        parts += [Part(f"reacher-cluttered-{preset}-s{seed}", "reacher", ("A", "B", "C"), seed,
                       grid=(f"preset={preset}",), options=("--scene", "cluttered", "--ae-threshold", epsilon))
                  for preset, epsilon in epsilons.items()]
    # DDPG learns from the env's reward alone: the plain scenes only (the baselines take no session options).
    parts += [Part(f"{task}-ddpg", task, ("ddpg",), 0, grid=(), pace=ARM_DDPG_PACE) for task in ("reacher", "pusher")]
    return parts


def report(out: Path, folders: list[Path]) -> None:
    """DIR/report.md: the claims over every part that has finished sessions; DIR/curves.png their curves."""
    from tasks.ablation import write_report
    write_report(folders, out / "report.md", out / "curves.png")


def main(argv: list[str] | None = None) -> None:
    run_study(plan(), __doc__.split("\n\n")[0], "python -m benchmarks.ablation_study", argv, report)


if __name__ == "__main__":
    main()
