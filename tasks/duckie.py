"""Teach Duckie Racing: follow the right lane of a loop road from the Duckiebot's 64x64 grey view.

    python -m tasks.duckie --teacher sim|keyboard [--variant A|B|C|basic] [--out DIR] [options]

The task is dcoach/duckie/env.py, registered in dcoach/registry (`dcoach/DuckieRacing-v0`); its figure
is the episode return. `--help` lists the options, docs/duckie.md tells about the task.
"""

from tasks.teach import main_for

main = main_for("duckie")

if __name__ == "__main__":
    main()
