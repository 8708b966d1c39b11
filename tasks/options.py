"""Every option of the teaching commands, in full, as Markdown: what docs/options.md holds.

    python -m tasks.options > docs/options.md

`--help` shows each option's first sentence; this shows the whole description and each task's
default. The suite checks that docs/options.md is current.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dcoach.tasks import TASKS, task_spec
from tasks.settings import build_parser


def parser_of(task: str) -> argparse.ArgumentParser:
    return build_parser(task_spec(task))


def options_markdown() -> str:
    parsers = {task: parser_of(task) for task in TASKS}
    lines = ["# Options of the teaching commands", "",
             "`python -m tasks.reacher` and `python -m tasks.pusher` take these options; `--help` shows the first",
             "sentence of each. Written by `python -m tasks.options > docs/options.md`.", ""]
    first = parsers[next(iter(TASKS))]
    for group in first._action_groups:
        actions = [a for a in group._group_actions if a.help != argparse.SUPPRESS and a.dest != "help"]
        if not actions:
            continue
        title = "task" if group.title.startswith("task") else group.title
        lines += [f"## {title}", "", "| option | default | what it sets |", "| --- | --- | --- |"]
        for action in actions:
            flag = " / ".join(f"`{o}`" for o in action.option_strings)
            text = getattr(action, "full_help", "") or (action.help or "").replace("%(default)s", str(action.default))
            defaults = []
            for task, parser in parsers.items():
                value = parser.get_default(action.dest)
                if isinstance(value, Path):  # a file of the package: named from the project's root
                    value = Path(*value.parts[-2:])
                defaults.append((task, value))
            if len({str(v) for _, v in defaults}) == 1:
                default = f"`{defaults[0][1]}`"
            else:
                default = ", ".join(f"{task}: `{value}`" for task, value in defaults)
            text = text.split(" (default:")[0].replace("|", "\\|")
            lines.append(f"| {flag} | {default} | {text} |")
        lines.append("")
    pusher_task = [g for g in parsers["pusher"]._action_groups if g.title.startswith("task")][0]
    lines += ["## task (pusher)", "", "| option | default | what it sets |", "| --- | --- | --- |"]
    for action in pusher_task._group_actions:
        flag = " / ".join(f"`{o}`" for o in action.option_strings)
        lines.append(f"| {flag} | `{action.default}` | {getattr(action, 'full_help', '')} |")
    return "\n".join(lines) + "\n"


def main() -> None:
    print(options_markdown(), end="")


if __name__ == "__main__":
    main()
