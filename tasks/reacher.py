"""Teach the reacher: an object moves over the table; the end effector must stay over it.

    python -m tasks.reacher --teacher sim|keyboard [--variant A|B|C|basic|coach] [--out DIR] [options]

The task is dcoach/arm/suite/reaching.py, registered in dcoach/registry (`dcoach/Reacher-v0`);
`--help` lists the options, docs/teaching.md tells how to teach it.
"""

from tasks.teach import main_for

main = main_for("reacher")

if __name__ == "__main__":
    main()
