"""The keyboard teacher: key maps, held keys, the terminal through a real pty, the window."""

import json
import os
import pty
import select
import shutil
import subprocess
import sys
import time
from pathlib import Path

import numpy as np
import pytest

from dcoach.errors import ConfigError
from dcoach.session import Command, SessionStore
from dcoach.session.keys import HeldKeys, KeyboardTeacher, KeyEvent, KeyMap
from dcoach.session.terminal import KeyDecoder, TerminalFrontEnd

ROOT = Path(__file__).resolve().parents[1]


def test_arrows_correct_in_image_axes_and_opposite_keys_cancel():
    keys = KeyMap.arrows()
    assert keys.correction({"left"}).tolist() == [-1, 0]
    assert keys.correction({"right", "up"}).tolist() == [1, 1]
    assert keys.correction({"down"}).tolist() == [0, -1]
    assert keys.correction({"left", "right"}).tolist() == [0, 0]
    assert keys.correction({"x", "space"}).tolist() == [0, 0]


def test_a_coupled_key_map_from_a_file_corrects_several_dimensions(tmp_path):
    keys = KeyMap.from_file("diagonals")
    assert keys.correction({"7"}).tolist() == [-1, 1]
    assert keys.correction({"3"}).tolist() == [1, -1]
    assert keys.correction({"7", "right"}).tolist() == [0, 1]
    bad = tmp_path / "bad.toml"
    bad.write_text("[keys]\nq = [1, 0]\n")
    with pytest.raises(ConfigError, match="'q' is the quit command"):
        KeyMap.from_file(bad)
    bad.write_text("[keys]\nleft = [2, 0]\n")
    with pytest.raises(ConfigError, match=r"must give h in \{-1, 0, 1\}"):
        KeyMap.from_file(bad)
    bad.write_text("keys = 3")
    with pytest.raises(ConfigError, match=r"needs a \[keys\] table"):
        KeyMap.from_file(bad)
    with pytest.raises(ConfigError, match="does not exist"):
        KeyMap.from_file(tmp_path / "missing.toml")


def test_the_legend_names_the_action_dimensions_where_the_task_names_them(monkeypatch):
    import dcoach.session.terminal
    from dcoach.car.env import CarRacingEnv
    from dcoach.viz import open_front_end
    car = KeyMap.from_file("car_racing")
    assert car.named(CarRacingEnv.action_names).describe() == \
        "up +gas -brake   down -gas +brake   left -steer -gas   right +steer -gas"
    assert KeyMap.from_file("diagonals").describe().startswith("left -x   right +x   up +y   down -y   7 -x +y")
    with pytest.raises(ConfigError, match="corrects 3 action dimensions, but 2 are named"):
        car.named(("x", "y"))
    shown = []
    monkeypatch.setattr(dcoach.session.terminal, "TerminalFrontEnd", lambda key_map: shown.append(key_map.describe()))
    monkeypatch.setattr(sys.stdin, "isatty", lambda: True, raising=False)
    open_front_end("terminal", CarRacingEnv.__new__(CarRacingEnv), car)
    assert shown == [car.named(CarRacingEnv.action_names).describe()]
    from dcoach.arm.env import ArmEnv
    from dcoach.session.contract import action_names
    assert action_names(CarRacingEnv.__new__(CarRacingEnv)) == ("steer", "gas", "brake")
    assert action_names(ArmEnv.__new__(ArmEnv)) is None  # the arm's are the image axes, x and y


def test_escape_sequences_decode_even_when_split_across_reads():
    decoder = KeyDecoder()
    assert decoder.feed(b"\x1b[A\x1b[B\x1bOC\x1b[D") == ["up", "down", "right", "left"]
    assert decoder.feed(b"\x1b") == [] and decoder.waiting
    assert decoder.feed(b"[") == []
    assert decoder.feed(b"Cr Q") == ["right", "r", "space", "q"]
    assert decoder.feed(b"\x1b[15~s") == ["s"]  # F5 is skipped whole
    assert decoder.feed(b"\x1b") == [] and decoder.flush() == ["escape"]


def test_terminal_keys_are_held_while_they_repeat_and_a_tap_counts_once():
    held = HeldKeys(hold_seconds=0.15)
    held.handle(KeyEvent("right", True, 0.0))
    assert held.held(0.01) == {"right"}
    for t in np.arange(0.5, 1.0, 0.033):  # auto-repeat
        held.handle(KeyEvent("right", True, t))
        assert held.held(t + 0.02) == {"right"}
    assert held.held(1.2) == set()
    held.handle(KeyEvent("up", True, 2.0))  # a tap between two steps
    assert held.held(2.5) == {"up"} and held.held(2.6) == set()


def test_window_keys_are_held_from_down_to_up():
    held = HeldKeys(hold_seconds=None)
    held.handle(KeyEvent("left", True, 0.0))
    assert held.held(10.0) == {"left"} and held.held(20.0) == {"left"}
    held.handle(KeyEvent("left", False, 20.5))
    assert held.held(21.0) == set()


class ScriptedFrontEnd:
    hold_seconds = None

    def __init__(self, events):
        self.events = list(events)
        self.statuses, self.steps = [], []

    def read_events(self):
        events, self.events = self.events, []
        return events

    def show(self, status):
        self.statuses.append(status)

    def on_step(self, event):
        self.steps.append(event)

    def close(self):
        pass


def test_the_keyboard_teacher_turns_keys_into_h_and_commands():
    front = ScriptedFrontEnd([KeyEvent("right", True), KeyEvent("up", True), KeyEvent("space", True),
                              KeyEvent("space", False), KeyEvent("s", True), KeyEvent("q", True)])
    teacher = KeyboardTeacher(KeyMap.arrows(), front)
    assert teacher.poll() == [Command.PAUSE, Command.SAVE, Command.QUIT]
    assert teacher.feedback(np.zeros(2), np.zeros(2), 0).tolist() == [1, 1]
    front.events = [KeyEvent("up", False)]
    teacher.poll()
    assert teacher.feedback(np.zeros(2), np.zeros(2), 1).tolist() == [1, 0]


def read_until(master: int, needle: bytes, timeout: float) -> bytes:
    seen = b""
    deadline = time.monotonic() + timeout
    while needle not in seen and time.monotonic() < deadline:
        if select.select([master], [], [], 0.1)[0]:
            try:
                seen += os.read(master, 65536)
            except OSError:
                break
    return seen


def test_the_terminal_teacher_through_a_pty(tmp_path):
    """Arrow-key escape sequences into a real pty; the session's corrections log holds the h."""
    directory = tmp_path / "human"
    master, slave = pty.openpty()
    env = dict(os.environ, MUJOCO_GL="egl", PYTHONPATH=str(ROOT))
    process = subprocess.Popen([sys.executable, "-m", "tasks.reacher", "--teacher", "keyboard", "--keyboard",
                                "terminal", "--minutes", "5", "--torch-threads", "1", "--session", str(directory)],
                               cwd=ROOT, env=env, stdin=slave, stdout=slave, stderr=slave, close_fds=True)
    os.close(slave)
    try:
        output = read_until(master, b"episode 0", timeout=120)  # the status line: the loop runs
        assert b"keyboard teacher: left -x   right +x   up +y   down -y" in output
        written = []
        for _ in range(40):  # "right" held for about 2 s: the terminal repeats it
            os.write(master, b"\x1b[C")
            written.append(time.monotonic())
            time.sleep(0.05)
        time.sleep(0.5)
        os.write(master, b"\x1b[A")  # one tap of "up"
        time.sleep(0.5)
        os.write(master, b"q")
        output += read_until(master, b"wrote", timeout=120)
        assert process.wait(timeout=120) == 0, output.decode(errors="replace")
    finally:
        if process.poll() is None:
            process.kill()
        os.close(master)
    assert b"corrections" in output
    summary = json.loads((directory / "summary.json").read_text())
    assert summary["stopped_by"] == "teacher"
    store, _ = SessionStore.open(directory, task="reacher")
    h = store.corrections()["h"].tolist()
    steps = store.corrections()["step"]
    rights = [i for i, row in enumerate(h) if row == [1, 0]]
    assert len(rights) >= 8  # about 20 steps of a 2 s hold at 10 Hz; 8 even at x0.4 real time
    # On consecutive steps: the held key kept correcting, except where this test itself, descheduled
    # on a busy machine, paused its repeats for longer than the terminal's hold.
    pauses = int(np.sum(np.diff(written) > TerminalFrontEnd.hold_seconds))
    assert 1 + int(np.sum(np.diff(steps[rights]) != 1)) <= 1 + pauses, (steps[rights], pauses)
    assert h[-1] == [0, 1] and h.count([0, 1]) <= 2  # the tap: one step (two if it straddled a tick)
    assert len(h) == len(rights) + h.count([0, 1])
    assert 0.5 < summary["realtime_factor"] < 1.2  # paced at the control rate


@pytest.fixture
def window_env(monkeypatch):
    monkeypatch.setenv("SDL_VIDEODRIVER", "dummy")
    from dcoach.arm.suite.reaching import make_env
    env = make_env()
    yield env
    env.close()


def step_event(env, action, h):
    from dcoach.session import StepEvent
    env.reset(seed=0)
    observation, _, _, _, info = env.step(np.asarray(action, dtype=np.float32))
    return StepEvent(step=0, time=0.1, observation=observation, action=np.asarray(action, np.float32),
                     h=np.asarray(h, np.int8), label=None, agent_step=0, info=info, corrections=0, agent=None)


def test_the_window_takes_held_keys_and_draws_the_target_and_correction(window_env):
    import pygame

    from dcoach.viz.window import CORRECTION_COLOUR, TARGET_COLOUR, WindowFrontEnd, correction_arrow
    window = WindowFrontEnd(window_env, KeyMap.arrows())
    teacher = KeyboardTeacher(KeyMap.arrows(), window)
    try:
        pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_LEFT))
        pygame.event.post(pygame.event.Event(pygame.KEYDOWN, key=pygame.K_t))
        assert teacher.poll() == [Command.LEARNING]
        assert teacher.feedback(np.zeros(2), np.zeros(2), 0).tolist() == [-1, 0]
        assert teacher.feedback(np.zeros(2), np.zeros(2), 1).tolist() == [-1, 0]  # still held
        pygame.event.post(pygame.event.Event(pygame.KEYUP, key=pygame.K_LEFT))
        teacher.poll()
        assert teacher.feedback(np.zeros(2), np.zeros(2), 2).tolist() == [0, 0]

        event = step_event(window_env, [0.2, -0.3], [0, 1])
        window.on_step(event)
        target = window_env.target_px(event.action)
        assert tuple(window.screen.get_at((int(round(target[0])) + 6, int(round(target[1]))))[:3]) == TARGET_COLOUR
        end = correction_arrow(target, event.h)
        assert end[1] < target[1]  # +y (up in the image) is drawn upward on screen
        assert tuple(window.screen.get_at(tuple(int(round(v)) for v in end))[:3]) == CORRECTION_COLOUR
        pygame.event.post(pygame.event.Event(pygame.QUIT))
        assert teacher.poll() == [Command.QUIT]  # closing the window saves and quits
    finally:
        teacher.close()


@pytest.mark.skipif(shutil.which("Xvfb") is None, reason="no Xvfb on this machine to open a real window")
def test_the_window_opens_on_a_virtual_x_server(tmp_path):
    # Xvfb picks a free display and writes its number once it accepts clients: two suites (or two
    # workers of one) never share a display, and nothing waits a guessed time for the server.
    ready, told = os.pipe()
    server = subprocess.Popen(["Xvfb", "-displayfd", str(told), "-screen", "0", "800x600x24"], pass_fds=(told,),
                              stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    os.close(told)
    try:
        with os.fdopen(ready) as stream:
            assert select.select([stream], [], [], 60)[0], "Xvfb opened no display within 60 s"
            display = ":" + stream.readline().strip()
        assert display != ":", "Xvfb ended without opening a display"
        code = ("from dcoach.arm.suite.reaching import make_env; from dcoach.session.keys import KeyMap; "
                "from dcoach.viz.window import WindowFrontEnd; import pygame; env = make_env(); "
                "w = WindowFrontEnd(env, KeyMap.arrows()); print(pygame.display.get_driver(), "
                "w.screen.get_size()); w.close(); env.close()")
        env = dict(os.environ, DISPLAY=display, PYTHONPATH=str(ROOT), MUJOCO_GL="egl")
        env.pop("SDL_VIDEODRIVER", None)
        result = subprocess.run([sys.executable, "-c", code], env=env, capture_output=True, text=True, timeout=120)
        assert result.returncode == 0, result.stderr
        assert result.stdout.split()[0] == "x11" and "(640, 546)" in result.stdout
    finally:
        server.terminate()
        server.wait(timeout=10)


def test_the_keyboard_teacher_demonstrates_by_moving_the_previous_target_with_the_held_keys():
    front = ScriptedFrontEnd([KeyEvent("right", True), KeyEvent("down", True)])
    teacher = KeyboardTeacher(KeyMap.arrows(), front, demonstration_step=0.05)
    teacher.poll()
    oracle = np.array([0.9, 0.9], np.float32)  # not used: the human drives
    np.testing.assert_allclose(teacher.demonstrate(np.array([0.2, -0.3]), oracle), [0.25, -0.35])
    front.events = [KeyEvent("right", False), KeyEvent("down", False)]
    teacher.poll()
    np.testing.assert_allclose(teacher.demonstrate(np.array([0.2, -0.3]), oracle), [0.2, -0.3])
    front.events = [KeyEvent("right", True)]
    teacher.poll()
    np.testing.assert_allclose(teacher.demonstrate(np.array([0.98, 0.0]), oracle), [1.0, 0.0])  # clipped


def test_a_person_takes_over_for_hg_dagger_while_a_key_is_held():
    front = ScriptedFrontEnd([])
    teacher = KeyboardTeacher(KeyMap.arrows(), front, demonstration_step=0.05)
    agent, oracle, previous = np.array([0.5, 0.5]), np.array([0.9, 0.9]), np.array([0.2, -0.3])
    teacher.poll()
    assert teacher.intervene(agent, oracle, previous, 0) is None  # no key: the agent keeps control
    front.events = [KeyEvent("left", True)]
    teacher.poll()
    np.testing.assert_allclose(teacher.intervene(agent, oracle, previous, 1), [0.15, -0.3])  # drives from the last target
    front.events = [KeyEvent("left", False)]
    teacher.poll()
    assert teacher.intervene(agent, oracle, previous, 2) is None
