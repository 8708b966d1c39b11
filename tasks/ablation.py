"""The paper's ablation claims, from the sweeps that ran A, B and C or DDPG (finished or not).

    python -m tasks.ablation DIR [DIR ...] [--out FILE.md] [--plot FILE.png]

Each DIR is a `tasks.sweep` folder (e.g. `--variants A B C --grid preset=tuned,paper --minutes 20`);
each point of each folder gets a table of its variants (sessions, final cost and its ratio to the
teacher's, or for a task scored by its return (Car Racing) the final return and its share of the
teacher's, the held-out figure (the policy alone after the session, `--held-out-episodes`, or the
held-out curve's last point), minutes to 95% of the final improvement, mean cost at 5 / 10 / 15 /
20 minutes, the unlearning ratio, time frozen, real-time factor; a task scored by episodes adds
the success rate, the final policies' on the held-out curve where every session has one) and the
claims, each marked reproduced, not reproduced, not separated (an interval holds 0) or "-" (the
sessions cannot tell), with the curve it read (the held-out curve where every session has one,
the taught curve otherwise), its statistic (means and medians, 95% bootstrap intervals) and its
figures (dcoach/evaluation/claims.py says how each is measured; claim 1 for an episodic task also
on the success rate, which its per-step cost can hide; claim 4, DDPG without improvement, where
DDPG ran). Only finished sessions count; the table says how many there are. --plot draws each
point's curves (cost or return against teacher minutes, the median of each variant's sessions) in
one figure, a panel a point.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

import numpy as np

from dcoach.errors import ConfigError
from dcoach.evaluation.claims import (CHECKPOINT_MINUTES, GAIN_WINDOW, NO_GAIN, UNLEARN_EARLY, UNLEARN_LATE,
                                      UNLEARN_RISE, claims, curve_words)
from dcoach.evaluation.figure import CurvePanel, plot_panels
from dcoach.evaluation.metrics import session_curve
from dcoach.evaluation.spread import Spread
from dcoach.evaluation.variant_figures import SessionFigures, VariantRecord, variant_record
from dcoach.scoring import Metric
from dcoach.evaluation.sweep import MANIFEST_DEFAULTS, MANIFEST_FILE, SweepFolder
from dcoach.policy_teacher import TeacherSource
from dcoach.session.cli_config import CommandParser
from dcoach.session.summary import SessionSummary
from dcoach.registry import task_spec
from tasks.jobs import BATCH_TEACHERS


def finished_sessions(folder: Path) -> dict[str, dict[str, list[SessionSummary]]]:
    """point label -> variant -> the finished sessions' summaries (their session_dir set)."""
    found: dict[str, dict[str, list[SessionSummary]]] = {}
    for session in SweepFolder(folder).finished():
        found.setdefault(session.point.label, {}).setdefault(session.variant, []).append(session.summary)
    return found


def taught_by(manifest: dict) -> str:
    """', taught by ...' for a sweep an image policy taught ('' for the task's expert)."""
    teacher = manifest.get("teacher", MANIFEST_DEFAULTS["teacher"])
    if teacher == "sim":
        return ""
    source = TeacherSource.parse(teacher, BATCH_TEACHERS)
    shipped = task_spec(manifest["task"]).shipped_teacher
    if shipped is not None and source.path == shipped.resolve():
        return ", taught by the shipped image teacher"
    return f", taught by the image policy {source.path}"


def panel_title(manifest: dict, label: str) -> str:
    """A plot panel's title in words: 'cluttered reacher, seeds 100-106, paper preset' over
    '20 min, 7 sessions a variant' (a sweep point's other options as given, '--epsilon 0.008')."""
    options = list(manifest.get("session_options", []))

    def take(option: str) -> str | None:
        if option in options and options.index(option) + 1 < len(options):
            at = options.index(option)
            value = options[at + 1]
            del options[at:at + 2]
            return value
        return None
    scene, preset = take("--scene"), take("--preset")
    words = []
    for pair in ([] if label == "defaults" else label.split(" ")):
        option, _, value = pair.partition("=")
        if option == "preset":
            preset = value
        else:
            words.append(f"--{option} {value}")
    words.insert(0, f"{preset or 'tuned'} preset")  # the default preset unless the sweep set one
    first = ", ".join([f"{scene + ' ' if scene else ''}{manifest['task']}", f"seeds {manifest['seed']}-{manifest['seed'] + manifest['sessions'] - 1}",
                       *words])
    rest = " ".join(options)
    return (f"{first}\n{manifest['minutes']:g} min, {manifest['sessions']} sessions a variant{taught_by(manifest)}"
            + (f", {rest}" if rest else ""))


def mark(value: bool | None) -> str:
    return "-" if value is None else ("reproduced" if value else "not reproduced")


def number(value: float | None, spec: str) -> str:
    return "-" if value is None else format(value, spec)


def median_success(summaries: list[SessionSummary]) -> float | None:
    """The median success rate of sessions of an episodic task (None for the others)."""
    rates = [s.success.success_rate for s in summaries if s.success is not None and s.success.success_rate is not None]
    return statistics.median(rates) if rates else None


def variant_records(summaries: list[SessionSummary]) -> VariantRecord:
    """The record of one variant's finished sessions (their curves read from their folders)."""
    sessions = [SessionFigures.of(s, *session_curve(Path(s.session_dir), s.metric)) for s in summaries]
    return variant_record(summaries[0].variant, sessions)


def folder_report(folder: Path) -> tuple[str, list[CurvePanel]]:
    """The Markdown report of a sweep folder, and a curve panel for each of its points."""
    manifest = json.loads((folder / MANIFEST_FILE).read_text())
    options = " ".join(manifest.get("session_options", []))
    heading = (f"{manifest['task']} {options}".rstrip() + f" (seeds {manifest['seed']}-"
               f"{manifest['seed'] + manifest['sessions'] - 1}, {manifest['minutes']:g} min{taught_by(manifest)})")
    lines, panels = [f"### {heading}", ""], []
    for label, variants in finished_sessions(folder).items():
        records = {variant: variant_records(summaries) for variant, summaries in sorted(variants.items())}
        held_out = all(record.held_out_success is not None for record in records.values())
        success = {variant: record.held_out_success.median if held_out else median_success(variants[variant])
                   for variant, record in records.items()}
        metric = next(iter(records.values())).metric
        sessions = [s for record in records.values() for s in record.sessions]
        panels.append(CurvePanel(panel_title(manifest, label), metric.name,
                                 {variant: [(np.rint(s.taught.minutes * 60), metric.shown_curve(s.taught.losses))
                                            for s in record.sessions] for variant, record in records.items()},
                                 *(shown_median([getattr(s, level) for s in sessions], metric)
                                   for level in ("teacher", "home"))))
        lines += [f"{label}:", "", *variant_table(records, success), "",
                  *claim_lines(records, success, manifest["minutes"],
                               HELD_OUT_SUCCESS if held_out else TAUGHT_SUCCESS), ""]
    return "\n".join(lines), panels


def shown_median(losses: list[float | None], metric: Metric) -> float | None:
    """The median of known losses, in the metric's own values."""
    spread = Spread.of(losses)
    return None if spread is None else metric.shown(spread.median)


def variant_table(records: dict[str, VariantRecord], success: dict[str, float | None]) -> list[str]:
    """A point's table, a row a variant: medians over its sessions, in the metric's own values."""
    metric = next(iter(records.values())).metric
    name, digits = metric.name, f".{metric.digits}f"
    lines = [f"| variant | sessions | final {name} (x teacher) | held-out | min to 95% | {name} at "
             + " / ".join(str(m) for m in CHECKPOINT_MINUTES) + " min | success | unlearning | frozen | first frozen "
             "| unfreezes | realtime |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]

    for variant, record in records.items():
        taught = record.taught
        final, teacher = record.shown_median(taught.spread("final")), record.shown_median(record.level_spread("teacher"))
        values = " / ".join(number(record.shown_median(taught.values_at[m]), digits) for m in CHECKPOINT_MINUTES)
        speeds, unlearning = Spread.of(record.minutes_to_95), taught.spread("unlearning")
        lines.append(
            f"| {variant} | {record.count} | {number(final, digits)} ({number(ratio(final, teacher), '.2f')}) "
            f"| {number(record.held_out_median(), digits)} | {number(speeds and speeds.median, '.1f')} | {values} "
            f"| {number(success[variant], '.2f')} | {number(unlearning and unlearning.median, '.2f')} "
            f"| {number(record.summary_median('frozen_fraction'), '.0%')} "
            f"| {number(record.summary_median('first_frozen_minutes'), '.1f')} "
            f"| {number(record.summary_median('unfreezes'), '.0f')} | x{record.summary_median('realtime_factor'):.1f} |")
    return lines


TAUGHT_SUCCESS = "medians of the taught sessions' last episodes"
HELD_OUT_SUCCESS = "medians of the final policies alone, on the held-out curve"
"""Where a point's success rates come from: the held-out curve's last point where every session has
one, the episodes that ended in the last minutes of teaching otherwise."""


def claim_lines(records: dict[str, VariantRecord], success: dict[str, float | None], minutes: float,
                success_source: str = TAUGHT_SUCCESS) -> list[str]:
    """The claims a point's variants can speak to (`claims.claims`), a Markdown bullet each with its
    figures indented under it; claim 1 also by the success rate of an episodic task (`success`, a
    median a variant, from `success_source`)."""
    lines = []
    for verdict in claims(records, minutes):
        lines.append(f"- ({verdict.claim}) {verdict.title}: {verdict.outcome} (read on the {curve_words(verdict.curve)}; "
                     f"{verdict.statistic})")
        lines += [f"  - {detail}" for detail in verdict.details]
        if verdict.claim == 1 and success.get("A") and success.get("C") is not None:
            share = success["C"] / success["A"]
            lines += [f"- (1) by the success rate: {mark(share < 0.5)} (C's {success['C']:.2f} is "
                      f"{share:.2f} of A's {success['A']:.2f}; {success_source})"]
    return lines


def ratio(value: float | None, reference: float | None) -> float | None:
    return value / reference if value is not None and reference else None


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="python -m tasks.ablation", description=__doc__.split("\n\n")[0],
                           short_usage="DIR [DIR ...] [--out FILE.md]",
                           epilog=f"Unlearning: B's rise from minutes {UNLEARN_EARLY[0]:g}-{UNLEARN_EARLY[1]:g} to the "
                                  f"last {UNLEARN_LATE:g} minutes against A's; beside it the absolute rule (the ratio "
                                  f"of the two above {1 + UNLEARN_RISE:g}) and dips after minute 10. "
                                  f"DDPG without improvement: its last {GAIN_WINDOW:g} min better than the better of "
                                  f"its first {GAIN_WINDOW:g} min and holding still by less than {NO_GAIN:g} of the way "
                                  "from home to the teacher.")
    parser.add_argument("folders", nargs="+", type=Path, metavar="DIR", help="tasks.sweep folders")
    parser.add_argument("--out", type=Path, metavar="FILE.md", help="also write the report to this Markdown file")
    parser.add_argument("--plot", type=Path, metavar="FILE.png", help="draw every point's curves, a panel each")
    args = parser.parse_args(argv)
    try:
        write_report(args.folders, args.out, args.plot)
    except ConfigError as error:
        parser.error(str(error))


def write_report(folders: list[Path], out: Path | None = None, plot: Path | None = None) -> None:
    """Print the report of the sweep folders `folders`, write it to `out` and their curves to
    `plot` (if given); ConfigError for a folder that is not a sweep's, or nothing to plot."""
    for folder in folders:
        if not (folder / MANIFEST_FILE).is_file():
            raise ConfigError(f"{folder} is not a sweep folder (no {MANIFEST_FILE}); make one with python -m tasks.sweep")
    reports = [folder_report(folder) for folder in folders]
    report = "\n".join(text for text, _ in reports)
    print(report)
    if out is not None:
        out.write_text(report)
    if plot is not None:
        panels = [panel for _, folder_panels in reports for panel in folder_panels]
        if not panels:
            raise ConfigError("no finished sessions to plot")
        plot_panels(plot, panels)
        print(f"wrote {plot} ({len(panels)} panels)")


if __name__ == "__main__":
    main()
