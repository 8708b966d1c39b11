"""The paper's ablation claims, from the sweeps that ran A, B and C or DDPG (finished or not).

    python -m tasks.ablation DIR [DIR ...] [--out FILE.md] [--plot FILE.png]

Each DIR is a `tasks.sweep` folder (e.g. `--variants A B C --grid preset=tuned,paper --minutes 20`);
each point of each folder gets a table of its variants (sessions, final cost and its ratio to the
teacher's, or for a task scored by its return (Car Racing) the final return and its share of the
teacher's, the held-out figure (the policy alone after the session, `--held-out-episodes`),
minutes to 95% of the final improvement, mean cost at 5 / 10 / 15 / 20 minutes, the unlearning
ratio, time frozen, real-time factor; a task scored by episodes adds the success rate) and the
claims marked reproduced or not (dcoach/evaluation/claims.py says how each is measured; claim 1 is
also judged on the held-out figure where the sessions have one, and for an episodic task on the
success rate, which its per-step cost can hide; claim 4, DDPG without improvement, where DDPG
ran). Only finished sessions count; the table says how many there are. --plot draws each point's
curves (cost or return against teacher minutes, the median of each variant's sessions) in one
figure, a panel a point.
"""

from __future__ import annotations

import json
import statistics
from pathlib import Path

from dcoach.errors import ConfigError
from dcoach.evaluation.claims import (CHECKPOINT_MINUTES, GAIN_WINDOW, NO_GAIN, UNLEARN_EARLY, UNLEARN_LATE,
                                      UNLEARN_RISE, Levels, VariantFigures, claims, median_or_none, variant_figures)
from dcoach.evaluation.figure import CurvePanel, plot_panels
from dcoach.evaluation.metrics import minutes_to_95, session_curve
from dcoach.evaluation.sweep import MANIFEST_DEFAULTS, MANIFEST_FILE, SweepFolder
from dcoach.policy_teacher import TeacherSource
from dcoach.session.cli_config import CommandParser
from dcoach.session.summary import SessionSummary
from dcoach.tasks import task_spec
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


def folder_report(folder: Path) -> tuple[str, list[CurvePanel]]:
    """The Markdown report of a sweep folder, and a curve panel for each of its points."""
    manifest = json.loads((folder / MANIFEST_FILE).read_text())
    options = " ".join(manifest.get("session_options", []))
    heading = (f"{manifest['task']} {options}".rstrip() + f" (seeds {manifest['seed']}-"
               f"{manifest['seed'] + manifest['sessions'] - 1}, {manifest['minutes']:g} min{taught_by(manifest)})")
    lines, panels = [f"### {heading}", ""], []
    for label, variants in finished_sessions(folder).items():
        figures, success, point_curves, references = {}, {}, {}, []
        for variant, summaries in sorted(variants.items()):
            success[variant] = median_success(summaries)
            metric = summaries[0].metric
            curves = [session_curve(Path(s.session_dir), metric) for s in summaries]
            levels = [Levels.of(s) for s in summaries]
            point_curves[variant] = curves
            references += levels
            speeds = [minutes_to_95(*curve, level.home, level.final, metric == "return")
                      for curve, level in zip(curves, levels)]
            figures[variant] = variant_figures(summaries, curves, speeds)
        name, digits = ("return", ".1f") if metric == "return" else ("cost", ".4f")
        panels.append(CurvePanel(panel_title(manifest, label), metric, point_curves,
                                 median_or_none([level.teacher for level in references]),
                                 median_or_none([level.home for level in references])))
        lines += [f"{label}:", "",
                  f"| variant | sessions | final {name} (x teacher) | held-out | min to 95% | {name} at "
                  + " / ".join(str(m) for m in CHECKPOINT_MINUTES) + " min | success | unlearning | frozen | first frozen "
                  "| unfreezes | realtime |", "| --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- | --- |"]
        for variant, entry in figures.items():
            values = " / ".join(number(entry.values_at[m], digits) for m in CHECKPOINT_MINUTES)
            lines.append(
                f"| {variant} | {entry.sessions} | {number(entry.final, digits)} ({number(ratio(entry.final, entry.teacher), '.2f')}) "
                f"| {number(entry.held_out, digits)} | {number(entry.minutes_to_95, '.1f')} | {values} | {number(success[variant], '.2f')} "
                f"| {number(entry.unlearning, '.2f')} "
                f"| {number(entry.frozen_fraction, '.0%')} | {number(entry.first_frozen_minutes, '.1f')} "
                f"| {number(entry.unfreezes, '.0f')} | x{entry.realtime_factor:.1f} |")
        lines += ["", *claim_lines(figures, success, manifest["minutes"]), ""]
    return "\n".join(lines), panels


def claim_lines(figures: dict[str, VariantFigures], success: dict[str, float | None], minutes: float) -> list[str]:
    """The claims a point's variants can speak to, a Markdown bullet each: 1 where A and C ran (also
    by the success rate of an episodic task), 2 where A and B did, 4 where DDPG did."""
    found, lines = claims(figures), []
    if {"A", "C"} <= figures.keys():
        lines += [f"- (1) C below half of A's improvement: {mark(found.c_below_half_of_a)} "
                  f"(C's share of A's: {number(found.c_share_of_a, '.2f')})"]
        if found.c_share_of_a_held_out is not None:
            lines += [f"- (1) on the held-out figure: {mark(found.c_below_half_of_a_held_out)} (C's share of A's: "
                      f"{found.c_share_of_a_held_out:.2f})"]
        if success.get("A") and success.get("C") is not None:
            share = success["C"] / success["A"]
            lines += [f"- (1) by the success rate: {mark(share < 0.5)} (C's {success['C']:.2f} is "
                      f"{share:.2f} of A's {success['A']:.2f})"]
    if {"A", "B"} <= figures.keys():
        lines += [f"- (2) B unlearns and A does not: {mark(found.unlearning_reproduced)} (B unlearns: "
                  f"{found.b_unlearns}, A: {found.a_unlearns})"]
    if "ddpg" in figures:
        lines += [f"- (4) DDPG without improvement in {minutes:g} min: {mark(found.ddpg_without_improvement)} "
                  f"(the gain of its last {GAIN_WINDOW:g} min over the better of its first {GAIN_WINDOW:g} min and "
                  f"holding still: {number(found.ddpg_gain, '.2f')} of the way from home to the teacher; below "
                  f"{NO_GAIN:g} counts as none)"]
    return lines


def ratio(value: float | None, reference: float | None) -> float | None:
    return value / reference if value is not None and reference else None


def main(argv: list[str] | None = None) -> None:
    parser = CommandParser(prog="python -m tasks.ablation", description=__doc__.split("\n\n")[0],
                           short_usage="DIR [DIR ...] [--out FILE.md]",
                           epilog=f"Unlearning: mean cost over the last {UNLEARN_LATE:g} minutes / over minutes "
                                  f"{UNLEARN_EARLY[0]:g}-{UNLEARN_EARLY[1]:g}; above {1 + UNLEARN_RISE:g} counts. "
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
