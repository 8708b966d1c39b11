"""The presets of every task side by side, as Markdown: the tables docs/presets.md opens with.

    python -m tasks.presets            # the tables, on stdout
    python -m tasks.presets --write    # docs/presets.md: the tables, then its notes kept as they are

Each row is a setting a preset changes: the built-in (dataclass) default, what `tuned` and `paper` set it to
for each task, and where the paper's value comes from; then what a task's other scene (`--scene`)
changes, with each preset's reason. The notes after NOTES_MARKER (why each value, with the
measurements; the reasons link to them) are written by hand. The suite checks that the tables are current.
"""

from __future__ import annotations

import argparse
import dataclasses
import re
from pathlib import Path
from typing import Any

from dcoach.session.settings import UserLayer, layered_settings
from dcoach.registry import TASKS, TaskSpec
from dcoach.registry.preset_tables import PAPER_COMMON
from tasks.teaching_options import option_flag


def values_of(spec: TaskSpec, preset: str, scene: str | None = None) -> dict[str, Any]:
    """Every setting's value under `preset` (in `scene`, if given), by key."""
    values = {} if scene is None else {f"{spec.env_config.__name__}.scene": scene}
    return {key: setting.value for key, setting in layered_settings(spec, UserLayer(values, preset)).items()}


DOCS_PRESETS = Path(__file__).resolve().parents[1] / "docs" / "presets.md"
NOTES_MARKER = "<!-- The notes below are written by hand; `python -m tasks.presets --write` keeps them. -->"
"""The line in docs/presets.md after which its hand-written notes start."""


def source_text(source: str) -> str:
    """A paper value's source as the table says it: 'tuned' is this testbed's choice, not the tuned preset."""
    return re.sub(r"^tuned\b", "this testbed's choice", source)


def presets_markdown() -> str:
    lines = ["# Presets", "",
             "`--preset tuned` (the default) or `--preset paper` on every teaching command, `tasks.evaluate` and",
             "`tasks.sweep`; an option given on the command line wins over either. `paper` takes the paper's values",
             "where it gives them (Perez-Dattari et al., ICRA 2019), the authors' reference code's where it is silent",
             "([their Enhanced D-COACH](https://github.com/rperezdattari/Continuous-Control-for-High-Dimensional-"
             "State-Spaces-An-Interactive-Learning-Approach)),",
             "and marks what has to be chosen per task. Summaries (`preset`, `settings`) and session folders",
             "(`session.json`) record the preset and every resolved setting. What the paper preset leaves as",
             "this testbed has it, and the reference code's choices it does not follow: docs/hyperparameters.md.",
             "The tables are written by `python -m tasks.presets --write`; the values live in `dcoach/registry/preset_tables.py`",
             "(common to every task) and each task's entry in `dcoach/registry/task_specs.py` (`option_defaults`: tuned;",
             "`paper_choices`; `scene_choices`: what differs in another `--scene`), each with a one-line reason; why",
             "each value, with its measurements, is in [the notes](#why-these-values) after the tables.", "",
             "**What each preset serves.** `paper` serves fidelity: the paper's configuration, so that its claims",
             "(the ablation among them) are tested as it made them; there A's epsilon sits above the error B's",
             "autoencoder settles at, so that A freezes, as the method intends. `tuned` serves the people who",
             "teach with it: each value is chosen for learning, by measurement of the policy scored alone. On",
             "the reacher that makes the default A with DrQ's random shift of the batch images and a batch update",
             "every step, which learnt the fastest held out on two seed sets ([the reacher's tuned",
             "variant](#the-reachers-tuned-variant)), and puts A's epsilon at B's settled error with the",
             "reference's window of 50, so that A without them freezes late or not at all and learns at least as",
             "well as B (with them, A freezes from a median 2.5 minutes and learns the fastest; freezing from",
             "minute 2, at 0.007, cost plain A 2.0x the teacher's",
             "cost against B's 1.3x; docs/results.md, the tuned default); on the pusher and the car A at the",
             "tuned epsilon is level with B.",
             "",
             "The *built-in default* is the setting's value before any preset or task changes it (its dataclass's",
             "default); *paper's source* says where the paper preset's value comes from: `paper` (the paper),",
             "`reference` (the authors' code), or this testbed's choice where neither gives one.", ""]
    for name, spec in TASKS.items():
        tuned, paper_values = values_of(spec, "tuned"), values_of(spec, "paper")
        base = values_of(dataclasses.replace(spec, option_defaults={}, paper_choices={}, scene_choices={}), "tuned")
        paper = spec.preset_table("paper")
        dests = list(dict.fromkeys([*spec.option_defaults, *PAPER_COMMON, *spec.paper_choices]))
        lines += [f"## {name}", "", "| option | built-in default | tuned | paper | paper's source |",
                  "| --- | --- | --- | --- | --- |"]
        for dest in dests:
            source = source_text(paper[dest].source) if dest in paper else ""
            lines.append(f"| `{option_flag(spec, dest)}` | `{base[dest]}` | `{tuned[dest]}` | `{paper_values[dest]}` | "
                         f"{source} |")
        for scene, by_preset in spec.scene_choices.items():
            tuned_there, paper_there = values_of(spec, "tuned", scene), values_of(spec, "paper", scene)
            for dest in dict.fromkeys(dest for table in by_preset.values() for dest in table):
                sources = [f"{preset}: {source_text(table[dest].source)}" for preset, table in by_preset.items()
                           if dest in table]
                lines.append(f"| `{option_flag(spec, dest)}` with `--scene {scene}` | `{base[dest]}` | "
                             f"`{tuned_there[dest]}` | `{paper_there[dest]}` | {'; '.join(sources)} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def presets_notes(text: str) -> str:
    """The hand-written notes of a docs/presets.md text: from NOTES_MARKER on ('' if it has none)."""
    start = text.find(NOTES_MARKER)
    return text[start:] if start >= 0 else ""


def write_presets(path: Path = DOCS_PRESETS) -> None:
    """Rewrite the tables of `path` (docs/presets.md), keeping its notes."""
    notes = presets_notes(path.read_text()) if path.is_file() else ""
    path.write_text(presets_markdown() + "\n" + (notes or NOTES_MARKER + "\n"))


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(prog="python -m tasks.presets",
                                     description="Print the presets' tables as Markdown (docs/presets.md's).")
    parser.add_argument("--write", action="store_true", help="rewrite the tables of docs/presets.md, its notes kept")
    if parser.parse_args(argv).write:
        write_presets()
        print(f"wrote the tables of {DOCS_PRESETS}")
    else:
        print(presets_markdown(), end="")


if __name__ == "__main__":
    main()
