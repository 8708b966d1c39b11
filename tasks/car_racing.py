"""Teach Car Racing: drive laps of random tracks from a 64x64 grey view (gymnasium's CarRacing-v3).

    python -m tasks.car_racing --teacher sim|keyboard [--variant A|B|C|basic] [--out DIR] [options]

The task is dcoach/car/env.py, registered in dcoach/registry (`dcoach/CarRacing-v0`); its figure is
the episode return. `--help` lists the options, docs/car-racing.md tells about the task.
"""

from tasks.teach import main_for

main = main_for("car_racing")

if __name__ == "__main__":
    main()
