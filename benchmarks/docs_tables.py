"""Which table of the docs is made of which published sessions: `TABLES`, the generated blocks of
docs/results.md, docs/results/*.md and docs/car-racing.md that `benchmarks.report` fills from docs/data.

Costs are the arm's (lower is better), returns Car Racing's (higher is better); "final" is the
session's own figure while the teacher corrected, "held out" its policy alone on episodes it was
not taught on, each against the teacher's on the same episodes.
"""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path

from benchmarks.published import PublishedSession
from benchmarks.published_tables import (ABLATION, EPSILON_COLUMNS, FINAL_OVER_TEACHER, FIRST_FROZEN, FROZEN,
                                         FROZEN_HALF, REALTIME, SESSIONS, TEACHERS, UNFREEZES, Column, Row, Sessions,
                                         by_seed, by_session, figure, markdown, median, over_same_seed, over_teacher,
                                         part_table, read_published, select, setting, spread)

COST = "{:.4f}"
RETURN = "{:.1f}"


def _ablation(data: Path) -> Sessions:
    return read_published(data / ABLATION)


def _teachers(data: Path) -> Sessions:
    return [session for session in read_published(data / TEACHERS) if session.figures["study"] == "teachers"]


# The ablation (docs/results/ablation.md).

def _reacher_cluttered_epsilon(data: Path) -> str:
    sessions = _ablation(data)
    rows: list[Row] = [(("0.012", "10"), select(sessions, "reacher-cluttered-tuned-s0", variant="A"))]
    for window, part, epsilons in (("10", "reacher-cluttered-epsilon-tuned", ("0.016", "0.020", "0.025")),
                                   ("50", "reacher-cluttered-window-tuned", ("0.012", "0.016"))):
        rows += [((epsilon, window), select(sessions, part, f"preset=tuned ae-threshold={epsilon}"))
                 for epsilon in epsilons]
    return markdown(("epsilon", "window"), rows, EPSILON_COLUMNS)


CLUTTERED_PUSHER = {"tuned": (("0.008", "pusher-cluttered-epsilon-tuned"), ("0.012", "pusher-cluttered-epsilon-tuned"),
                              ("0.016", "pusher-cluttered-epsilon-tuned-16")),
                    "paper": (("0.004", "pusher-cluttered-epsilon-paper"), ("0.006", "pusher-cluttered-epsilon-paper"),
                              ("0.008", "pusher-cluttered-epsilon-paper-8"))}
"""The cluttered pusher's epsilons a preset, and the part that ran each."""


def _pusher_cluttered_epsilon(data: Path) -> str:
    sessions = _ablation(data)
    rows: list[Row] = []
    for preset, epsilons in CLUTTERED_PUSHER.items():
        rows += [((preset, "A", epsilon), select(sessions, part, f"preset={preset} ae-threshold={epsilon}"))
                 for epsilon, part in epsilons]
        rows.append(((preset, "B", "-"), select(sessions, "pusher-cluttered-b", f"preset={preset}")))
    by_session_frozen = Column("frozen, by session", by_session(figure("frozen_fraction"), "{:.0%}"))
    return markdown(("preset", "variant", "epsilon"), rows,
                    (SESSIONS, by_session_frozen, FROZEN_HALF, FIRST_FROZEN, UNFREEZES, FINAL_OVER_TEACHER, REALTIME))


FREEZING_TARGETS = (("reacher", "reacher-s100", "preset=paper"), ("reacher", "reacher-s100", "preset=tuned"),
                    ("pusher", "pusher-s100", "preset=paper"), ("pusher", "pusher-s100", "preset=tuned"),
                    ("cluttered reacher", "reacher-cluttered-paper-s0", "preset=paper"),
                    ("cluttered reacher", "reacher-cluttered-paper-s100", "preset=paper"),
                    ("cluttered reacher", "reacher-cluttered-epsilon-tuned", "preset=tuned ae-threshold=0.016"),
                    ("cluttered reacher", "reacher-cluttered-tuned-s100", "preset=tuned"),
                    ("cluttered pusher", "pusher-cluttered-epsilon-paper", "preset=paper ae-threshold=0.006"),
                    ("cluttered pusher", "pusher-cluttered-epsilon-tuned-16", "preset=tuned ae-threshold=0.016"))
"""A at each task's and preset's chosen epsilon, in every published part that ran it: task, part, point."""


def _freezing_targets(data: Path) -> str:
    sessions = _ablation(data)
    rows = [((task, setting(point, "preset"), f"`{part}`"), select(sessions, part, point, "A"))
            for task, part, point in FREEZING_TARGETS]
    return markdown(("task", "preset", "part"), rows, (SESSIONS, FROZEN_HALF, FROZEN, FIRST_FROZEN))


def _ddpg(data: Path) -> str:
    sessions = _ablation(data)
    rows = [((task,), select(sessions, f"{task}-ddpg")) for task in ("reacher", "pusher")]
    finals = Column("final cost, by session", by_session(figure("final")))
    return markdown(("task",), rows, (SESSIONS, FINAL_OVER_TEACHER, finals, REALTIME))


# The teacher study (docs/results/teacher-study.md).

TEACHER_COLUMNS = (SESSIONS, Column("final cost: median / mean", spread(figure("final"), COST)),
                   Column("held-out cost: median / mean", spread(figure("held_out"), COST)),
                   Column("frozen, median", median(figure("frozen_fraction"), "{:.0%}")),
                   Column("corrections, median", median(figure("corrections"), "{:.0f}")))
HELD_OUT_COST = Column("held-out cost: median / mean", spread(figure("held_out"), COST))
CREDITED = "credit 0.25-0.65 s"
"""`--credit-window 0.65` from its default start, 0.25 s: the human preset's delays, 5-95%."""
DELAYS = ("0", "0.2", "0.4", "0.8")


def _a(sessions: Sessions, delay: str | None, credited: bool = False) -> list[PublishedSession]:
    """A's sessions taught `delay` seconds late (None: by the human preset), with credit assignment or not."""
    window = "0.65" if credited else "0"
    if delay is None:
        return select(sessions, "human-A", f"teacher-preset=human credit-window={window}")
    return select(sessions, "delay-A", f"teacher-delay={delay} credit-window={window}")


def _hg(sessions: Sessions, delay: str | None, present: bool = False) -> list[PublishedSession]:
    """HG-DAgger's sessions taught `delay` seconds late (None: the human preset), driving late or on the present."""
    suffix = "-present" if present else ""
    if delay is None:
        return select(sessions, f"human-hg-dagger{suffix}")
    return select(sessions, f"delay-hg-dagger{suffix}", f"teacher-delay={delay}")


def _delays(data: Path) -> str:
    sessions = _teachers(data)
    rows: list[Row] = [((delay, CREDITED if credited else "none"), _a(sessions, delay, credited))
                       for delay in DELAYS for credited in (False, True)]
    rows += [(("0.4", f"credit {window} s"), select(sessions, f"delay-credit-{window}-A"))
             for window in ("0.3-0.5", "0.35-0.45")]
    return markdown(("delay [s]", "credit assignment"), rows, TEACHER_COLUMNS)


def _credit_windows(data: Path) -> str:
    sessions = _teachers(data)
    ideal = _a(sessions, "0")
    rows = [(("none",), _a(sessions, "0.4")),
            (("0.25-0.65 s (the human preset's delays, 5-95%)",), _a(sessions, "0.4", True)),
            (("0.3-0.5 s",), select(sessions, "delay-credit-0.3-0.5-A")),
            (("0.35-0.45 s (the one step 0.4 s back)",), select(sessions, "delay-credit-0.35-0.45-A"))]
    return markdown(("credit window",), rows,
                    (SESSIONS, *(Column(f"{name} / the same seed's without delay: median / mean",
                                        spread(over_same_seed(figure_name, ideal)))
                                 for name, figure_name in (("held out", "held_out"), ("final", "final")))))


def _human(data: Path) -> str:
    sessions = _teachers(data)
    rows = [((teacher, CREDITED if credited else "none"), _a(sessions, delay, credited))
            for teacher, delay in (("ideal", "0"), ("human preset", None)) for credited in (False, True)]
    return markdown(("teacher", "credit assignment"), rows, TEACHER_COLUMNS)


def _flips(data: Path) -> str:
    sessions = _teachers(data)
    rows = [(("ideal",), _a(sessions, "0"))]
    rows += [((f"{probability:.0%} of signs flipped",), select(sessions, "flips-A", f"flip-probability={probability}"))
             for probability in (0.1, 0.2, 0.3)]
    rows.append((("one dimension at a time",), select(sessions, "one-dimension-A")))
    return markdown(("teacher",), rows, TEACHER_COLUMNS)


TEACHERS_COMPARED = (("ideal", "0"), ("delay 0.2 s", "0.2"), ("delay 0.4 s", "0.4"), ("delay 0.8 s", "0.8"),
                     ("human preset", None))
"""The teachers HG-DAgger was taught by: a name, and the delay (None: the human preset)."""


def _hg_dagger(data: Path) -> str:
    sessions = _teachers(data)
    rows: list[Row] = []
    for teacher, delay in TEACHERS_COMPARED:
        rows += [((teacher, "A"), _a(sessions, delay)), ((teacher, f"A, {CREDITED}"), _a(sessions, delay, True)),
                 ((teacher, "HG-DAgger, driving late"), _hg(sessions, delay)),
                 ((teacher, "HG-DAgger, driving on the present"), _hg(sessions, delay, present=True))]
    effort = Column("corrections (A) or steps driven of 9000 (HG-DAgger), median",
                    median(figure("corrections"), "{:.0f}"))
    return markdown(("teacher", "method"), rows, (SESSIONS, HELD_OUT_COST, effort))


# Car Racing (docs/car-racing.md).

HELD_OUT_RETURN = Column("held-out return: median / mean", spread(figure("held_out"), RETURN))
HELD_OUT_OVER_EXPERT = Column("held out / the expert's: median / mean", spread(over_teacher("held_out")))
FINAL_RETURN = Column("session's final return: median / mean", spread(figure("final"), RETURN))
CAR_COLUMNS = (SESSIONS, HELD_OUT_RETURN, HELD_OUT_OVER_EXPERT, FINAL_RETURN, FROZEN, UNFREEZES, REALTIME)


def _car_epsilon(data: Path) -> str:
    reference = select(read_published(data / TEACHERS), "car-tuned-s0", variant="A", seeds=(0, 1))
    rows: list[Row] = [(("0.0011 (the reference's; the first `car-tuned-s0` A, commit cb25c60)",), reference)]
    rows += [((epsilon + (" (chosen)" if epsilon == "0.004" else ""),),
              select(_ablation(data), "car-epsilon-tuned", f"preset=tuned ae-threshold={epsilon}"))
             for epsilon in ("0.003", "0.004", "0.006")]
    return markdown(("epsilon",), rows,
                    (Column("held-out return, seeds 0 / 1", by_seed(figure("held_out"), RETURN)),
                     Column("held out / the expert's, seeds 0 / 1", by_seed(over_teacher("held_out"), "{:.2f}")),
                     Column("session's final return, seeds 0 / 1", by_seed(figure("final"), RETURN)),
                     FROZEN, FIRST_FROZEN, UNFREEZES, REALTIME))


def _car_basic_ddpg(data: Path) -> str:
    sessions = _ablation(data)
    rows = [(("basic",), select(sessions, "car-basic-s0")), (("DDPG",), select(sessions, "car-ddpg"))]
    finals = Column("final return, by session", by_session(figure("final"), RETURN))
    return markdown(("method",), rows,
                    (SESSIONS, HELD_OUT_RETURN, HELD_OUT_OVER_EXPERT, FINAL_RETURN, finals, REALTIME))


# The summary (docs/results.md).

SUMMARY_PARTS = (("reacher", "reacher-s100", "100-106", "paper"), ("reacher", "reacher-s100", "100-106", "tuned"),
                 ("pusher", "pusher-s100", "100-106", "paper"), ("pusher", "pusher-s100", "100-106", "tuned"),
                 ("cluttered reacher", "reacher-cluttered-paper-s0", "0-6", "paper"),
                 ("cluttered reacher", "reacher-cluttered-paper-s100", "100-106", "paper"),
                 ("cluttered reacher", "reacher-cluttered-tuned-s0", "0-6", "tuned"),
                 ("cluttered reacher", "reacher-cluttered-tuned-s100", "100-106", "tuned"),
                 ("Car Racing", "car-tuned-s0", "0-6", "tuned"), ("Car Racing", "car-paper-s0", "0-6", "paper"))
"""The published A/B/C parts: task, part, seeds, preset."""


def _against_teacher(session: PublishedSession) -> float | None:
    """Held out against the expert's on Car Racing (its own returns flatter the policy); the final
    cost against the teacher's on the arm (the only figure its parts published)."""
    return over_teacher("held_out" if session.metric == "return" else "final")(session)


def _variant(variant: str) -> Column:
    def cell(sessions: Sessions) -> str:
        return spread(_against_teacher)([session for session in sessions if session.variant == variant])
    return Column(f"{variant}: median / mean", cell)


def _summary_ablation(data: Path) -> str:
    sessions = _ablation(data)
    rows = [((task, seeds, preset, "held-out return / expert's" if task == "Car Racing" else "final cost / teacher's"),
             select(sessions, part, f"preset={preset}")) for task, part, seeds, preset in SUMMARY_PARTS]
    return markdown(("task", "seeds", "preset", "figure"), rows, [_variant(variant) for variant in ("A", "B", "C")])


def _summary_teachers(data: Path) -> str:
    sessions = _teachers(data)
    teachers = (("ideal", "0"), ("late by 0.4 s", "0.4"), ("human preset", None))
    rows = [((teacher, method), members) for teacher, delay in teachers
            for method, members in (("A", _a(sessions, delay)), (f"A, {CREDITED}", _a(sessions, delay, True)),
                                    ("HG-DAgger", _hg(sessions, delay)))]
    return markdown(("teacher", "method"), rows,
                    (SESSIONS, Column("held-out cost / teacher's: median / mean", spread(over_teacher("held_out")))))


TABLES: dict[str, Callable[[Path], str]] = {
    "summary-ablation": _summary_ablation,
    "summary-teachers": _summary_teachers,
    "ablation-reacher-s100": part_table(("reacher-s100",)),
    "ablation-reacher-epsilon-paper": part_table(("reacher-epsilon-paper",), ("epsilon",), EPSILON_COLUMNS),
    "ablation-pusher-s100": part_table(("pusher-s100",)),
    "ablation-pusher-epsilon": part_table(("pusher-epsilon-tuned", "pusher-epsilon-paper"), ("preset", "epsilon"),
                                          EPSILON_COLUMNS),
    "ablation-reacher-cluttered-tuned-s0": part_table(("reacher-cluttered-tuned-s0",), ("variant",)),
    "ablation-reacher-cluttered-epsilon": _reacher_cluttered_epsilon,
    "ablation-reacher-cluttered-paper-s0": part_table(("reacher-cluttered-paper-s0",), ("variant",)),
    "ablation-reacher-cluttered-paper-s100": part_table(("reacher-cluttered-paper-s100",), ("variant",)),
    "ablation-reacher-cluttered-tuned-s100": part_table(("reacher-cluttered-tuned-s100",), ("variant",)),
    "ablation-pusher-cluttered-epsilon": _pusher_cluttered_epsilon,
    "ablation-freezing": _freezing_targets,
    "ablation-ddpg": _ddpg,
    "teachers-delay": _delays,
    "teachers-credit-window": _credit_windows,
    "teachers-human": _human,
    "teachers-flips": _flips,
    "teachers-hg-dagger": _hg_dagger,
    "car-epsilon": _car_epsilon,
    "car-tuned": part_table(("car-tuned-s0",), ("variant",), CAR_COLUMNS),
    "car-paper": part_table(("car-paper-s0",), ("variant",), CAR_COLUMNS),
    "car-basic-ddpg": _car_basic_ddpg,
}
"""Each generated block's name and the function that makes its markdown from docs/data."""
