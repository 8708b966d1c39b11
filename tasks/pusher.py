"""Teach the pusher: push the puck out of the workspace across the image's bottom edge.

    python -m tasks.pusher --teacher sim|keyboard [--variant A|B|C|basic|coach] [--out DIR] [options]

The task is dcoach/arm/suite/pushing.py, registered in dcoach/registry (`dcoach/Pusher-v0`) with its
own option defaults; `--help` lists the options, docs/teaching.md tells how to teach it.
"""

from tasks.teach import main_for

main = main_for("pusher")

if __name__ == "__main__":
    main()
