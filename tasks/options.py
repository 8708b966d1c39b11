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


def default_cell(defaults: list[tuple[str, object]], tasks: int) -> str:
    """The default column: one value if every task has the option with the same default, else
    each task's that has it."""
    if len(defaults) == tasks and len({str(value) for _, value in defaults}) == 1:
        return f"`{defaults[0][1]}`"
    return ", ".join(f"{task}: `{value}`" for task, value in defaults)


def options_markdown() -> str:
    parsers = {task: parser_of(task) for task in TASKS}
    commands = ", ".join(f"`python -m tasks.{task}`" for task in TASKS)
    lines = ["# Options of the teaching commands", "",
             f"{commands} take these options (an option that only some tasks have names the tasks' defaults);",
             "`--help` shows the first sentence of each. Written by `python -m tasks.options > docs/options.md`.", ""]
    # Each group title in the order the parsers have them, its options over every task.
    groups: dict[str, dict[str, argparse.Action]] = {}
    for parser in parsers.values():
        for group in parser._action_groups:
            actions = [a for a in group._group_actions if a.help != argparse.SUPPRESS and a.dest != "help"]
            for action in actions:
                groups.setdefault(group.title, {}).setdefault(action.dest, action)
    for title, actions in groups.items():
        lines += [f"## {title}", "", "| option | default | what it sets |", "| --- | --- | --- |"]
        for dest, action in actions.items():
            flag = " / ".join(f"`{o}`" for o in action.option_strings)
            text = getattr(action, "full_help", "") or (action.help or "").replace("%(default)s", str(action.default))
            defaults = []
            for task, parser in parsers.items():
                if not any(a.dest == dest for a in parser._actions):
                    continue
                value = parser.get_default(dest)
                if isinstance(value, Path):  # a file of the package: named from the project's root
                    value = Path(*value.parts[-2:])
                defaults.append((task, value))
            text = text.split(" (default:")[0].replace("|", "\\|")
            lines.append(f"| {flag} | {default_cell(defaults, len(parsers))} | {text} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def main() -> None:
    print(options_markdown(), end="")


if __name__ == "__main__":
    main()
