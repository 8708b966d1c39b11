"""What recording with rerun costs: the same session with and without --rerun save:, in one run.

    python -m benchmarks.rerun_overhead [--minutes 10] [--frame-every 5]

Target: with recording, at least 80% of the real-time factor without it; a 10-minute
reacher recording under 200 MB.
"""

from __future__ import annotations

import argparse
import dataclasses
import os
import tempfile
from pathlib import Path

os.environ.setdefault("MUJOCO_GL", "egl")


def main() -> None:
    # in here: it loads torch
    from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, integer_in, number_above

    parser = argparse.ArgumentParser(prog="python -m benchmarks.rerun_overhead", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--minutes", type=number_above(0), default=10.0, metavar="X",
                        help="simulated minutes of each session (default: %(default)s)")
    parser.add_argument("--frame-every", type=integer_in(1), default=10, metavar="N",
                        help="the recording's --rerun-frame-every (default: %(default)s)")
    args = parser.parse_args()
    from dcoach.session.settings import UserLayer
    from tasks.session_request import RecordingSettings, SessionRequest
    from tasks.teach import teach_request

    # A, the full method: its reconstruction is one of the recorded tracks (docs/results/speed.md measured it).
    common = SessionRequest(UserLayer({"SessionConfig.quiet": True, "SessionConfig.minutes": args.minutes,
                                       "AgentConfig.variant": "A"}))
    with tempfile.TemporaryDirectory() as folder:
        path = Path(folder) / "session.rrd"
        plain = teach_request("reacher", common).to_dict()
        recorded = teach_request("reacher", dataclasses.replace(common, recording=RecordingSettings(
            f"save:{path}", rerun_frame_every=args.frame_every))).to_dict()
        size_mb = path.stat().st_size / 1e6
    ratio = recorded["realtime_factor"] / plain["realtime_factor"]
    print(f"\nrerun overhead, {args.minutes:g} simulated minutes, full frame every {args.frame_every} steps:")
    print(f"  realtime factor without recording x{plain['realtime_factor']:.1f}, "
          f"with x{recorded['realtime_factor']:.1f}: {100 * ratio:.0f}% kept (target >= 80%)")
    print(f"  recording size {size_mb:.1f} MB (target < 200 MB for 10 minutes)")
    assert plain["final_cost"] == recorded["final_cost"], "recording must not change the session"


if __name__ == "__main__":
    main()
