"""Train a fresh policy offline from a teaching session's recorded corrections.

    python -m tasks.replay DIR [--variant A|B|C|basic|hg-dagger|coach|bd-coach|clic] [--seed S] [--out OUT]
                               [--episodes N]
    python -m tasks.replay DATASET_DIR [--task TASK] [--variant V] [--image-key KEY] [options]

The corrections of DIR's log (the images, and the labels the teacher's h made of the actions it
saw) are fed to a new agent in the order and at the steps they were given, with the batch updates
in between, as Algorithm 2 had them. So variants can be compared on the same human's data: with
the session's own variant and seed the replay rebuilds the session's policy exactly. A, B, C and
hg-dagger learn from the labels (hg-dagger's are the teacher's own actions), and so does basic
D-COACH, after pre-training its autoencoder on the demonstration the session folder keeps: a
session of any of these replays into A, B, C or hg-dagger, and a basic session into basic too.
COACH learns from h, so a COACH session replays into COACH; BD-COACH and CLIC learn from h and
the actions it corrected, so their sessions replay into either. The new policy is written to
OUT/policy.pt (default DIR/replay-VARIANT) and scored with the session's policy on held-out
episodes.

DATASET_DIR, a LeRobotDataset v3.0 (python -m tasks.export writes one), is trained from the same
way: one this testbed exported replays its session (its labels at their agent steps, its settings
and seed: the policy of the session's own replay). Another project's dataset needs --task, an
image of the task's size (or its state) and an action of the task's dimension; its labels are
the teacher's actions where it flags interventions, else every frame's action, and COACH needs
its h (complementary_info.h). What a dataset lacks is said, and it is refused.
"""

from __future__ import annotations

import os
import dataclasses
import json
import sys
from pathlib import Path
from typing import Any

import numpy as np
import torch

from dcoach.agent import AgentConfig
from dcoach.checkpoint import save_policy
from dcoach.coach import CoachConfig
from dcoach.config_io import config_from_dict
from dcoach.datasets import dataset_corrections, is_dataset, read_dataset
from dcoach.errors import DatasetError, DCoachError, SessionError
from dcoach.folders import check_writable, refuse_kind
from dcoach.learners import Agent, make_agent
from dcoach.session import POLICY_FILE, SessionStore, held_out_performance, held_out_returns, write_summary
from dcoach.session.cli_config import CommandParser, CompactRawDescriptionHelpFormatter, folder_path, integer_in
from dcoach.session.store import DEMONSTRATION_FILE
from dcoach.session.outputs import SUMMARY_FILE
from dcoach.registry import TASKS, task_spec
from dcoach.session.settings import UserLayer, resolve_settings
from dcoach.variants import is_variant, names, variant_spec


def replayable() -> tuple[str, ...]:
    """The variants a corrections log can be replayed into (and sessions of which it can be replayed
    from): those that learn from labels, the demonstrating ones among them last, then the others."""
    specs = [variant_spec(name) for name in names(lambda spec: spec.replay is not None)]
    specs.sort(key=lambda spec: (spec.replay.learns_from != "labels", spec.demonstrates))
    return tuple(spec.name for spec in specs)


def replays_into(source: str, demonstrates: bool | None = None) -> tuple[str, ...]:
    """The replayable variants that learn from `source` ('labels' or 'h'), in `replayable` order
    (`demonstrates` False: only those that open with no demonstration)."""
    return tuple(name for name in replayable() if variant_spec(name).replay.learns_from == source
                 and demonstrates in (None, variant_spec(name).demonstrates))


def replay_corrections(agent: Agent, corrections: dict[str, np.ndarray], agent_steps: int,
                       credited: bool = False) -> int:
    """Feed a session's corrections log to `agent`, step by step for `agent_steps` agent steps
    (the uncorrected steps between them take their periodic batch updates), as its variant's spec
    says (`Replay.feed`: from the labels, or, for COACH, from each row's h and action). `credited`:
    the session assigned credit, so each correction's rows (the steps it was given to, with their
    weights) are learnt together. Returns the number of corrections fed."""
    replay = agent.config.spec.replay
    if replay is None:
        raise SessionError(f"variant {agent.config.variant} cannot be rebuilt from a log: {agent.config.spec.no_replay}")
    return replay.feed(agent, corrections, agent_steps, credited)


def _demonstration(store: SessionStore, pretrained: bool, session_variant: str, target: str) -> np.ndarray | None:
    """The images (n, H, W, C) uint8 that a demonstrating replay (basic) pre-trains its autoencoder
    on: the session's demonstration, or None if the session (`pretrained`: its agent was) stopped
    before its pre-training. SessionError if the session did not open with a demonstration, or its
    folder does not keep it."""
    plain = ", ".join(replays_into("labels", demonstrates=False))
    if not variant_spec(session_variant).demonstrates:
        recorders = " or ".join(names(lambda spec: spec.demonstrates))
        raise SessionError(f"{store.directory}: the session's variant is {session_variant}: {target} pre-trains its "
                           f"autoencoder on a demonstration, which only a {recorders} session records; replay this one "
                           f"into {plain}")
    demonstration = store.demonstration()
    if pretrained and demonstration is None:
        raise SessionError(f"{store.directory}: this {session_variant} session was saved before session folders kept the "
                           f"demonstration its autoencoder was pre-trained on (no {DEMONSTRATION_FILE}), so its policy "
                           f"cannot be rebuilt; replay it into {plain}")
    return demonstration if pretrained else None


def refuse_replay(directory: Path, session_variant: str, target: str) -> None:
    """SessionError unless a session of `session_variant` can be replayed into `target`."""
    allowed = replayable()
    for which, name in (("the session's variant", session_variant), ("--variant", target)):
        if name not in allowed:
            reason = f" ({variant_spec(name).no_replay})" if is_variant(name) and variant_spec(name).no_replay else ""
            raise SessionError(f"{directory}: {which} is {name}{reason}; replay trains variants {', '.join(allowed)} "
                               "from a session of one of them")
    session_spec, target_spec = variant_spec(session_variant), variant_spec(target)
    if session_spec.replay.learns_from != target_spec.replay.learns_from:
        other = session_spec if session_spec.replay.learns_from != "labels" else target_spec
        raise SessionError(f"{directory}: the session's variant is {session_variant}, --variant {target}: "
                           f"{other.replay.why}, the others from labels; replay a {other.title} session into "
                           f"{', '.join(replays_into(other.replay.learns_from))}, and a session of "
                           f"{', '.join(replays_into('labels'))} into one of them")


def _refuse_earlier_replay(out: Path, force: bool) -> None:
    earlier = [name for name in (POLICY_FILE, SUMMARY_FILE) if (out / name).exists()]
    if earlier and not force:
        raise SessionError(f"{out} holds an earlier replay ({', '.join(earlier)}): give --out a new folder, or "
                           "add --force to overwrite it")


def _train(env: Any, config: AgentConfig, coach: CoachConfig, seed: int, corrections: dict[str, np.ndarray],
           agent_steps: int, demonstration: np.ndarray | None, credited: bool) -> tuple[Agent, int]:
    """A fresh agent fed `corrections` over `agent_steps` steps (after pre-training its autoencoder
    on `demonstration`, where given): (agent, corrections fed)."""
    agent = make_agent(env.observation_space, env.action_space, config, coach, seed=seed)
    if demonstration is not None:
        # as the session did right after its demonstration (which took no agent steps): the
        # pre-training draws its batches from the agent's generator before any correction is learnt
        agent.pretrain_autoencoder(demonstration)
    return agent, replay_corrections(agent, corrections, agent_steps, credited=credited)


def _score(result: dict[str, Any], env: Any, metric: str, episodes: int, agent: Agent, prefix: str = "") -> None:
    """Put `agent`'s held-out figures into `result` (mean_cost and success_rate, or mean_return,
    each name after `prefix`)."""
    if metric == "return":
        result[f"{prefix}mean_return"] = held_out_returns(env, agent.act, episodes)
        return
    cost, success = held_out_performance(env, agent.act, episodes)
    result[f"{prefix}mean_cost"] = cost
    if success is not None:
        result[f"{prefix}success_rate"] = success


def replay_session(directory: Path, variant: str | None = None, seed: int | None = None, out: Path | None = None,
                   episodes: int = 5, force: bool = False) -> dict[str, Any]:
    """Replay the session in `directory` into a fresh agent; write and score its policy (`force`:
    over an earlier replay's files in the output folder, which is refused otherwise)."""
    store, state = SessionStore.open(directory)
    try:
        saved_config = config_from_dict(AgentConfig, store.manifest["settings"]["agent"])
        coach = config_from_dict(CoachConfig, store.manifest["settings"].get("coach", {}))
        spec = task_spec(store.task)
        env_settings = store.manifest["settings"]
    except (KeyError, DCoachError) as error:
        raise SessionError(f"{directory}: the session's settings cannot be read: {error}") from error
    target = variant or saved_config.variant
    refuse_replay(directory, saved_config.variant, target)
    config = dataclasses.replace(saved_config, variant=target)
    demonstration = (_demonstration(store, state["agent"].get("pretrained") is not None, saved_config.variant, target)
                     if config.demonstrates else None)
    out = Path(out) if out is not None else store.directory / f"replay-{config.variant}"
    _refuse_earlier_replay(out, force)
    env = spec.make_env(config=config_from_dict(spec.env_config, env_settings["env"]),
                        task=config_from_dict(spec.task_config, env_settings["task"]))
    agent_steps = int(state["agent"]["step"])
    agent, fed = _train(env, config, coach, store.manifest["agent_seed"] if seed is None else seed,
                        store.corrections(), agent_steps, demonstration, bool(saved_config.credit_window))
    out.mkdir(parents=True, exist_ok=True)
    save_policy(out / POLICY_FILE, agent.policy, store.task,
                metadata={"variant": config.variant, "replayed_from": str(store.directory)})
    session_agent = make_agent(env.observation_space, env.action_space, saved_config, coach)
    session_agent.load_state_dict(state["agent"])
    result = {"task": store.task, "session": str(store.directory), "variant": config.variant,
              "session_variant": saved_config.variant, "corrections": fed, "agent_steps": agent_steps,
              "episodes": episodes}
    _score(result, env, spec.metric, episodes, agent)
    _score(result, env, spec.metric, episodes, session_agent, prefix="session_")
    env.close()
    result["encoder_frozen"] = agent.encoder_frozen
    write_summary(out, result)
    return result


def replay_dataset(directory: Path, task: str | None = None, variant: str | None = None, seed: int | None = None,
                   out: Path | None = None, episodes: int = 5, force: bool = False,
                   image_key: str | None = None) -> dict[str, Any]:
    """Train a fresh agent offline from the LeRobot dataset in `directory`; write and score its
    policy. A dataset this testbed exported brings its session's task, settings and seed (`task`
    and `variant` may be given to override them); another project's needs `task`, and is
    trained with the task's tuned settings (`variant`: its tuned default)."""
    frames = read_dataset(directory)
    own = frames.metadata
    task = task or (own or {}).get("task")
    if task is None:
        raise DatasetError(f"{directory} was not exported by this testbed (no meta/dcoach.json): say which task it "
                           f"teaches with --task (one of {', '.join(TASKS)})")
    spec = task_spec(task)
    if own is not None and own.get("task") == task:
        saved_config = config_from_dict(AgentConfig, own["settings"]["agent"])
        coach = config_from_dict(CoachConfig, own["settings"].get("coach", {}))
        env_config = config_from_dict(spec.env_config, own["settings"]["env"])
        task_config = config_from_dict(spec.task_config, own["settings"]["task"])
        agent_seed, session_variant, credited = own["agent_seed"], saved_config.variant, bool(saved_config.credit_window)
    else:
        settings = resolve_settings(spec, UserLayer())
        saved_config, coach, env_config, task_config = settings.agent, settings.coach, settings.env, settings.task
        agent_seed, session_variant, credited = settings.agent_seed, None, False
    target = variant or saved_config.variant
    if target not in replayable():
        raise DatasetError(f"--variant {target} cannot be trained offline; one of {', '.join(replayable())}")
    config = dataclasses.replace(saved_config, variant=target)
    out = Path(out) if out is not None else Path(directory) / f"replay-{config.variant}"
    _refuse_earlier_replay(out, force)
    env = spec.make_env(config=env_config, task=task_config)
    try:
        fed = dataset_corrections(frames, env.observation_space.shape, env.action_space.shape[0],
                                  config.spec.replay.learns_from, image_key)
        if config.demonstrates and fed.demonstration is None:
            raise DatasetError(f"{directory}: {target} pre-trains its autoencoder on a demonstration, and the dataset "
                               "marks none (complementary_info.demonstration); train "
                               f"{', '.join(replays_into('labels', demonstrates=False))} on it")
        agent, count = _train(env, config, coach, agent_seed if seed is None else seed, fed.corrections,
                              fed.agent_steps, fed.demonstration if config.demonstrates else None, credited)
        out.mkdir(parents=True, exist_ok=True)
        save_policy(out / POLICY_FILE, agent.policy, task,
                    metadata={"variant": config.variant, "replayed_from": str(directory)})
        result = {"task": task, "dataset": str(directory), "variant": config.variant, "session_variant": session_variant,
                  "labels_from": fed.source, "corrections": count, "agent_steps": fed.agent_steps, "episodes": episodes}
        _score(result, env, spec.metric, episodes, agent)
    finally:
        env.close()
    result["encoder_frozen"] = agent.encoder_frozen
    write_summary(out, result)
    return result


def main(argv: list[str] | None = None) -> None:
    summary, details = __doc__.split("\n\n", 1)  # the summary once, above the options; the rest below
    parser = CommandParser(prog="python -m tasks.replay", description=summary, epilog=details,
                           short_usage=f"DIR [--variant {'|'.join(replayable())}] [options]",
                           formatter_class=CompactRawDescriptionHelpFormatter)
    parser.add_argument("directory", type=Path, metavar="DIR",
                        help="a session folder (made with --session), or a LeRobot dataset")
    parser.add_argument("--task", choices=tuple(TASKS), default=None, metavar="TASK",
                        help=f"a dataset's task: {', '.join(TASKS)} (default: its export's)")
    parser.add_argument("--image-key", default=None, metavar="KEY",
                        help="a dataset's image feature the policy sees (default: its only one)")
    parser.add_argument("--variant", choices=replayable(), default=None, metavar="VARIANT",
                        help=f"{', '.join(replayable())} (default: the session's)")
    parser.add_argument("--seed", type=integer_in(0), default=None, metavar="N",
                        help="seed of the new network and its buffer sampling (default: the session's)")
    parser.add_argument("--out", type=folder_path, default=None, metavar="OUT",
                        help="folder for policy.pt and summary.json (default: DIR/replay-VARIANT)")
    parser.add_argument("--force", action="store_true", help="overwrite an earlier replay's files in the output folder")
    parser.add_argument("--episodes", type=int, default=5, metavar="N",
                        help="held-out episodes to score the policies on (default: 5)")
    parser.add_argument("--torch-threads", type=int, default=1, metavar="N",
                        help="PyTorch threads, 0: one per core (default: 1)")
    args = parser.parse_args(argv)
    if args.episodes < 1:
        parser.error(f"--episodes must be >= 1, got {args.episodes}")
    if args.torch_threads < 0:
        parser.error(f"--torch-threads must be >= 0 (0: one per core), got {args.torch_threads}")
    torch.set_num_threads(args.torch_threads or os.cpu_count() or 1)
    try:
        if args.out is not None:  # a session's own folder would lose its policy.pt and summary.json
            refuse_kind(args.out, "a folder for a replay's policy.pt and summary.json", "--out")
        check_writable(args.out or args.directory, "--out" if args.out else "the session folder",
                       "give --out a folder you can write in")
        if is_dataset(args.directory):
            result = replay_dataset(args.directory, args.task, args.variant, args.seed, args.out, args.episodes,
                                    args.force, args.image_key)
        else:
            if args.task is not None or args.image_key is not None:
                parser.error("--task and --image-key are for a dataset; a session folder names its own task")
            result = replay_session(args.directory, args.variant, args.seed, args.out, args.episodes, args.force)
    except DCoachError as error:
        parser.error(str(error))
    print(json.dumps(result, indent=2))
    name, digits = ("return", 1) if "mean_return" in result else ("cost", 4)
    if "dataset" in result:
        print(f"trained variant {result['variant']} on {result['corrections']} labels ({result['labels_from']}) over "
              f"{result['agent_steps']} steps: held-out mean {name} {result[f'mean_{name}']:.{digits}f}", file=sys.stderr)
        return
    print(f"replayed {result['corrections']} corrections over {result['agent_steps']} steps into variant "
          f"{result['variant']}: held-out mean {name} {result[f'mean_{name}']:.{digits}f} (the session's policy, "
          f"variant {result['session_variant']}: {result[f'session_mean_{name}']:.{digits}f})", file=sys.stderr)


if __name__ == "__main__":
    main()
