"""Every option of the teaching commands, in full, as Markdown: what docs/options.md holds.

    python -m tasks.options > docs/options.md

`--help` shows each option's first sentence; this shows the whole description and each task's
default. The suite checks that docs/options.md is current.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from dcoach.session.cli_config import CommandOption
from dcoach.registry import TASKS, task_spec
from tasks.teaching_command_line import shown_defaults
from tasks.teaching_options import teaching_options


def default_cell(defaults: list[tuple[str, object]], tasks: int) -> str:
    """The default column: one value if every task has the option with the same default, else
    each task's that has it."""
    if len(defaults) == tasks and len({str(value) for _, value in defaults}) == 1:
        return f"`{defaults[0][1]}`"
    return ", ".join(f"{task}: `{value}`" for task, value in defaults)


def options_markdown() -> str:
    options = {task: {option.dest: option for option in teaching_options(task_spec(task))} for task in TASKS}
    defaults = {task: shown_defaults(task_spec(task)) for task in TASKS}
    commands = ", ".join(f"`python -m tasks.{task}`" for task in TASKS)
    lines = ["# Options of the teaching commands", "",
             f"{commands} take these options (an option that only some tasks have names the tasks' defaults);",
             "`--help` shows the first sentence of each. Written by `python -m tasks.options > docs/options.md`.", ""]
    # Each group title in the order the tasks have them, its options over every task.
    groups: dict[str, dict[str, tuple[str, CommandOption]]] = {}
    for task, by_dest in options.items():
        for dest, option in by_dest.items():
            groups.setdefault(option.group, {}).setdefault(dest, (task, option))
    for title, entries in groups.items():
        lines += [f"## {title}", "", "| option | default | what it sets |", "| --- | --- | --- |"]
        for dest, (task, option) in entries.items():
            flag = " / ".join(f"`{o}`" for o in option.spellings)
            text = option.full_help or option.keywords.get("help", "").replace("%(default)s", str(defaults[task][dest]))
            cells = []
            for other in TASKS:
                if dest not in options[other]:
                    continue
                value = defaults[other][dest]
                if isinstance(value, Path):  # a file of the package: named from the project's root
                    value = Path(*value.parts[-2:])
                cells.append((other, value))
            text = text.split(" (default:")[0].replace("|", "\\|")
            lines.append(f"| {flag} | {default_cell(cells, len(TASKS))} | {text} |")
        lines.append("")
    return "\n".join(lines) + "\n"


def main(argv: list[str] | None = None) -> None:
    argparse.ArgumentParser(prog="python -m tasks.options", description=__doc__.split("\n\n")[0]).parse_args(argv)
    print(options_markdown(), end="")


if __name__ == "__main__":
    main()
