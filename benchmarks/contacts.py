"""How deep contacts penetrate: the arm against the table, the arm and the puck against each other.

    python -m benchmarks.contacts [--seeds 5] [--trials 200] [--episodes 3]

Two cases, every contact read after every physics step (MuJoCo's `contact.dist`, negative when
the geoms overlap):
  random joint targets   the reacher scene, joint targets drawn uniformly within the actuators'
                         ctrlrange, each held for 100 ms of simulated time, one after the other;
  pusher, random actions the pusher environment stepped as a session steps it (IK, targets,
                         physics), actions uniform in [-1, 1]^2.
Target: no contact deeper than 2 mm.
"""

from __future__ import annotations

import argparse
import os
import time
from dataclasses import dataclass, field

os.environ.setdefault("MUJOCO_GL", "egl")

import mujoco  # noqa: E402
import numpy as np  # noqa: E402

LIMIT_MM = 2.0
"""The deepest penetration a contact may reach [mm]."""
HOLD_SECONDS = 0.1
"""How long each random joint target is held [s]."""


@dataclass
class Penetration:
    """The deepest penetration seen, overall and per geom pair."""

    worst_mm: float = 0.0
    """Deepest penetration [mm] (0 when no contact overlapped)."""
    worst_pair: str = ""
    by_pair: dict[str, float] = field(default_factory=dict)
    """Deepest penetration [mm] of each pair of geoms that touched."""
    over_limit: int = 0
    """Contacts (one per pair and physics step) deeper than LIMIT_MM."""
    contacts: int = 0
    """Contacts read (one per pair and physics step)."""
    steps: int = 0
    """Physics steps taken."""

    def read(self, model: mujoco.MjModel, data: mujoco.MjData) -> None:
        """Record the active contacts of `data` (after a physics step)."""
        self.steps += 1
        if data.ncon == 0:
            return
        depths = -1e3 * data.contact.dist[:data.ncon]
        geoms = data.contact.geom[:data.ncon]
        self.contacts += data.ncon
        self.over_limit += int(np.count_nonzero(depths > LIMIT_MM))
        for depth, (first, second) in zip(depths, geoms):
            pair = f"{model.geom(first).name} / {model.geom(second).name}"
            if depth > self.by_pair.get(pair, -np.inf):
                self.by_pair[pair] = float(depth)
            if depth > self.worst_mm:
                self.worst_mm, self.worst_pair = float(depth), pair

    def merge(self, other: "Penetration") -> None:
        """Fold another measurement into this one."""
        for pair, depth in other.by_pair.items():
            self.by_pair[pair] = max(depth, self.by_pair.get(pair, -np.inf))
        if other.worst_mm > self.worst_mm:
            self.worst_mm, self.worst_pair = other.worst_mm, other.worst_pair
        self.over_limit += other.over_limit
        self.contacts += other.contacts
        self.steps += other.steps


def random_joint_targets(seed: int, trials: int) -> Penetration:
    """The reacher scene's arm sent to `trials` random joint targets in a row, each held HOLD_SECONDS."""
    from dcoach.arm.model import load_scene
    from dcoach.arm.sim import SimBackend

    backend = SimBackend(load_scene("reacher.xml"))
    model, data = backend.model, backend.data
    backend.reset(backend.scene.home_q)
    ranges = model.actuator_ctrlrange[backend.actuator_index]
    rng = np.random.default_rng(seed)
    steps = max(1, round(HOLD_SECONDS / model.opt.timestep))
    measured = Penetration()
    for _ in range(trials):
        backend.command(rng.uniform(ranges[:, 0], ranges[:, 1]))
        for _ in range(steps):
            mujoco.mj_step(model, data)
            measured.read(model, data)
    return measured


def pusher_random_actions(seed: int, episodes: int) -> Penetration:
    """The pusher environment under `episodes` episodes of uniform random actions.

    The backend's `advance` is replaced by the same number of single physics steps with a contact
    read after each, so the env steps exactly as a session steps it. The state observation spares
    the renders; the physics is the same.
    """
    from dcoach.arm.env import EnvConfig
    from dcoach.arm.suite.pushing import make_env

    env = make_env(EnvConfig(obs="state"))
    backend = env.backend
    model, data = backend.model, backend.data
    measured = Penetration()

    def advance(duration: float) -> None:
        for _ in range(max(1, round(duration / model.opt.timestep))):
            mujoco.mj_step(model, data)
            measured.read(model, data)

    backend.advance = advance
    rng = np.random.default_rng(seed)
    for episode in range(episodes):
        env.reset(seed=1000 * seed + episode)
        while True:
            _, _, terminated, truncated, _ = env.step(rng.uniform(-1.0, 1.0, 2))
            if terminated or truncated:
                break
    env.close()
    return measured


def expert_pusher_success(episodes: int) -> tuple[int, float]:
    """Episodes (seeds 0..episodes-1) the pusher's scripted expert ends in success, and its mean
    episode length [control steps]."""
    from dcoach.arm.env import EnvConfig
    from dcoach.arm.suite.pushing import make_env

    env = make_env(EnvConfig(obs="state"))
    successes, lengths = 0, []
    for seed in range(episodes):
        _, info = env.reset(seed=seed)
        for step in range(1, env.config.episode_steps + 1):
            _, _, terminated, truncated, info = env.step(info["teacher_action"])
            if terminated or truncated:
                break
        successes += bool(info["success"])
        lengths.append(step)
    env.close()
    return successes, float(np.mean(lengths))


def print_case(name: str, measured: Penetration, seconds: float) -> None:
    print(f"{name}: worst {measured.worst_mm:.2f} mm ({measured.worst_pair or 'no overlap'}); "
          f"{measured.over_limit} of {measured.contacts} contacts over {LIMIT_MM:g} mm; "
          f"{measured.steps} physics steps in {seconds:.1f} s")
    for pair, depth in sorted(measured.by_pair.items(), key=lambda item: -item[1]):
        print(f"  {pair:<40} {depth:6.2f} mm")


def main() -> None:
    from dcoach.session.cli_config import CompactRawDescriptionHelpFormatter, integer_in  # in here: it loads torch

    parser = argparse.ArgumentParser(prog="python -m benchmarks.contacts", description=__doc__,
                                     formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("--seeds", type=integer_in(1), default=5, metavar="N",
                        help="seeds 0 to N-1 (default: %(default)s)")
    parser.add_argument("--trials", type=integer_in(1), default=200, metavar="N",
                        help="random joint targets per seed (default: %(default)s)")
    parser.add_argument("--episodes", type=integer_in(1), default=3, metavar="N",
                        help="pusher episodes of random actions per seed (default: %(default)s)")
    parser.add_argument("--expert", type=integer_in(0), default=20, metavar="N",
                        help="pusher episodes of the scripted expert, 0: none (default: %(default)s)")
    args = parser.parse_args()
    import mujoco as mj

    from dcoach.arm.model import load_scene
    options = load_scene("pusher.xml").model.opt
    print(f"MuJoCo {mj.__version__}, timestep {1e3 * options.timestep:g} ms; "
          f"{args.seeds} seeds x {args.trials} joint targets of {1e3 * HOLD_SECONDS:g} ms, "
          f"{args.seeds} seeds x {args.episodes} pusher episodes")
    for name, run, count in (("random joint targets", random_joint_targets, args.trials),
                             ("pusher, random actions", pusher_random_actions, args.episodes)):
        start = time.perf_counter()
        total = Penetration()
        for seed in range(args.seeds):
            total.merge(run(seed, count))
        print_case(name, total, time.perf_counter() - start)
    if args.expert:
        successes, length = expert_pusher_success(args.expert)
        print(f"pusher's scripted expert: {successes} of {args.expert} episodes pushed out across the bottom, "
              f"mean length {length:.1f} steps")


if __name__ == "__main__":
    main()
