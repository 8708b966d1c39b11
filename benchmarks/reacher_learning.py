"""Learning benchmark of the reacher: variants x seeds, each a full teaching session.

    python -m benchmarks.reacher_learning [--variants A B C] [--seeds 0-6] [--minutes 10] [--workers 2]
                                          [-- extra options passed to every session]

Prints one row per session and, per variant, the median final cost against the teacher's and the
issue's targets: median final_cost <= 2 x teacher_cost, every final_cost <= home_cost / 4.
"""

from __future__ import annotations

import argparse
import multiprocessing
import os
import sys
import time

import numpy as np


def run_one(settings: dict) -> dict:
    """One reacher session of a record (`SessionSettings.to_dict`), taught by the simulated teacher."""
    os.environ.setdefault("MUJOCO_GL", "egl")
    from dcoach.session.settings import SessionSettings
    from dcoach.registry import task_spec
    from tasks.session_request import SessionRequest
    from tasks.teach import teach_request
    spec = task_spec("reacher")
    return teach_request(spec, SessionRequest(settings=SessionSettings.from_dict(spec, settings))).to_dict()


def session_records(jobs: list[tuple[str, int]], minutes: float, extra: list[str]) -> list[dict]:
    """Each (variant, seed)'s session record: one quiet PyTorch thread a session (the sessions
    share the cores), the options after '--' over the job's own; ConfigError for options a
    session refuses."""
    from dcoach.session.settings import UserLayer, resolve_settings
    from dcoach.registry import task_spec
    from tasks.session_request import request_from_options
    from tasks.teaching_command_line import read_options
    spec = task_spec("reacher")
    layer = request_from_options(spec, read_options(spec, extra)).user
    return [resolve_settings(spec, UserLayer({"AgentConfig.variant": variant, "SessionConfig.seed": seed,
                                              "SessionConfig.minutes": minutes, "SessionConfig.quiet": True,
                                              "SessionConfig.torch_threads": 1}).over(layer)).to_dict()
            for variant, seed in jobs]


def parse_seeds(text: str) -> list[int]:
    if "-" in text:
        first, last = text.split("-")
        return list(range(int(first), int(last) + 1))
    return [int(v) for v in text.split(",")]


def main() -> None:
    argv = sys.argv[1:]
    extra: list[str] = []
    if "--" in argv:
        extra = argv[argv.index("--") + 1:]
        argv = argv[:argv.index("--")]
    # in here: it loads torch
    from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, integer_in, number_above

    parser = argparse.ArgumentParser(prog="python -m benchmarks.reacher_learning", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--variants", nargs="+", default=["A", "B", "C"], metavar="VARIANT",
                        help="the variants to run (default: A B C)")
    parser.add_argument("--seeds", default="0-6", metavar="SEEDS",
                        help="the seeds, a range or a list: 0-6 or 0,3,5 (default: %(default)s)")
    parser.add_argument("--minutes", type=number_above(0), default=10.0, metavar="X",
                        help="simulated minutes per session (default: %(default)s)")
    parser.add_argument("--workers", type=integer_in(1), default=os.cpu_count() or 1, metavar="N",
                        help="sessions in parallel (default: one per core, %(default)s here)")
    args = parser.parse_args(argv)
    if "--variant" in extra:
        parser.error("choose variants with --variants, not --variant after --")

    jobs = [(variant, seed) for variant in args.variants for seed in parse_seeds(args.seeds)]
    from dcoach.errors import ConfigError
    try:
        records = session_records(jobs, args.minutes, extra)
    except ConfigError as error:
        parser.error(f"options after '--': {error}")
    start = time.perf_counter()
    with multiprocessing.get_context("spawn").Pool(args.workers) as pool:
        summaries = pool.map(run_one, records, chunksize=1)
    wall = time.perf_counter() - start

    print(f"\nreacher learning: {args.minutes:g} simulated minutes per session, {len(jobs)} sessions, "
          f"{args.workers} workers, {wall:.0f} s wall; extra options: {' '.join(extra) or 'none'}")
    print(f"{'variant':>7} {'seed':>4} {'final':>7} {'teacher':>7} {'home':>7} {'final/teacher':>13} "
          f"{'final/home':>10} {'corrections':>11} {'frozen':>6} {'rtf':>6}")
    for s in summaries:
        print(f"{s['variant']:>7} {s['seed']:>4} {s['final_cost']:7.4f} {s['teacher_cost']:7.4f} {s['home_cost']:7.4f} "
              f"{s['final_cost'] / s['teacher_cost']:13.2f} {s['final_cost'] / s['home_cost']:10.3f} "
              f"{s['corrections']:11d} {str(s['encoder_frozen']):>6} {s['realtime_factor']:6.1f}")
    print()
    for variant in args.variants:
        rows = [s for s in summaries if s["variant"] == variant]
        final = np.array([s["final_cost"] for s in rows])
        teacher = np.array([s["teacher_cost"] for s in rows])
        home = np.array([s["home_cost"] for s in rows])
        ratio = np.median(final) / np.median(teacher)
        worst_home = np.max(final / home)
        print(f"variant {variant}: median final {np.median(final):.4f}, median teacher {np.median(teacher):.4f}, "
              f"median final / median teacher {ratio:.2f} (target <= 2: {'met' if ratio <= 2 else 'NOT met'}), "
              f"worst final / home {worst_home:.3f} (target <= 0.25: {'met' if worst_home <= 0.25 else 'NOT met'}), "
              f"median realtime x{np.median([s['realtime_factor'] for s in rows]):.1f}")


if __name__ == "__main__":
    main()
