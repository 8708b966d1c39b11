"""The keyboard teacher: keys held down give the correction h; other keys give commands.

Pure logic, no device: a front end (a window, a terminal) turns its input into `KeyEvent`s and
draws the status; `KeyboardTeacher` maps the events to corrections and commands.
"""

from __future__ import annotations

import dataclasses
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Protocol

import numpy as np

from dcoach.config_io import read_toml
from dcoach.errors import ConfigError
from dcoach.session.controls import Command, LoopStatus
from dcoach.session.loop import StepEvent

COMMAND_KEYS: dict[str, Command] = {
    "space": Command.PAUSE, "r": Command.RESET, "t": Command.LEARNING, "s": Command.SAVE, "q": Command.QUIT,
}
"""Keys of the loop's commands (the same in every front end)."""

DEMONSTRATION_STEP = 0.05
"""Action units a held key moves the target per control step while demonstrating (0.5 a second
at 10 Hz: the workspace's half width in two seconds)."""

KEYMAPS_DIR = Path(__file__).resolve().parent / "keymaps"
"""The key maps that ship with the testbed (package data); --key-map takes their names."""

COMMAND_HELP = "space pause/resume   r reset episode   t learning on/off (test)   s save   q save and quit"


@dataclass(frozen=True)
class KeyMap:
    """Which key corrects which action dimensions: key name -> its h (A,) with entries in {-1, 0, 1}.

    A key may move several dimensions at once (a coupled map, as the paper's Car Racing keys did).
    Keys held together add up; opposite keys cancel.
    """

    keys: dict[str, tuple[int, ...]]
    names: tuple[str, ...] = ()
    """What each action dimension is, for the legend (empty: x, y, z, w, the image axes)."""

    def __post_init__(self) -> None:
        if not self.keys:
            raise ConfigError("a key map needs at least one key")
        sizes = {len(h) for h in self.keys.values()}
        if len(sizes) != 1:
            raise ConfigError(f"every key of a key map must correct the same number of action dimensions, got {sorted(sizes)}")
        for key, h in self.keys.items():
            if key in COMMAND_KEYS:
                raise ConfigError(f"key {key!r} is the {COMMAND_KEYS[key].value} command; a correction key "
                                  f"must be another (commands: {', '.join(COMMAND_KEYS)})")
            if any(value not in (-1, 0, 1) for value in h) or not any(h):
                raise ConfigError(f"key {key!r} must give h in {{-1, 0, 1}} per dimension, not all 0, got {list(h)}")
        if self.names and len(self.names) != self.action_size:
            raise ConfigError(f"the key map corrects {self.action_size} action dimensions, but "
                              f"{len(self.names)} are named: {', '.join(self.names)}")

    @property
    def action_size(self) -> int:
        return len(next(iter(self.keys.values())))

    def correction(self, keys: Iterable[str]) -> np.ndarray:
        """h (A,) int8 for the keys held: the sign of the sum of their corrections."""
        total = np.zeros(self.action_size, dtype=np.int64)
        for key in keys:
            if key in self.keys:
                total += self.keys[key]
        return np.sign(total).astype(np.int8)

    def named(self, names: Sequence[str]) -> "KeyMap":
        """This map with its action dimensions named (an environment's `action_names`)."""
        return dataclasses.replace(self, names=tuple(names))

    def describe(self) -> str:
        """One line of help, each key with the dimensions it moves: 'left -x   right +x ...' in image
        axes, or with the dimensions' names: 'up +gas -brake   down -gas +brake ...'."""
        names = self.names or tuple("xyzw"[i] if i < 4 else str(i) for i in range(self.action_size))

        def name(h: tuple[int, ...]) -> str:
            return " ".join(f"{'+' if v > 0 else '-'}{names[i]}" for i, v in enumerate(h) if v)
        return "   ".join(f"{key} {name(h)}" for key, h in self.keys.items())

    @classmethod
    def arrows(cls) -> "KeyMap":
        """Arrow keys in image axes: left/right = -x/+x, up/down = +y/-y."""
        return cls({"left": (-1, 0), "right": (1, 0), "up": (0, 1), "down": (0, -1)})

    @classmethod
    def from_file(cls, path: str | Path) -> "KeyMap":
        """A key map from a TOML file with a [keys] table: `left = [-1, 0]`, `u = [-1, 1]`..., or
        the name of one that ships with the testbed (`diagonals`: KEYMAPS_DIR/diagonals.toml)."""
        path = Path(path)
        if not path.exists() and (KEYMAPS_DIR / f"{path}.toml").is_file():
            path = KEYMAPS_DIR / f"{path}.toml"
        table = read_toml(path, "key map file")
        keys = table.get("keys")
        if not isinstance(keys, dict) or not all(isinstance(h, list) for h in keys.values()):
            raise ConfigError(f"key map file {path} needs a [keys] table of key = [h per dimension]")
        return cls({str(key): tuple(int(v) for v in h) for key, h in keys.items()})


@dataclass(frozen=True)
class KeyEvent:
    """A key went down (or, where the front end can tell, up)."""

    key: str
    """Key name: 'left', 'right', 'up', 'down', 'space', 'escape' or the character ('r', 'q', '7'...)."""
    down: bool = True
    time: float = 0.0
    """When it happened [s, time.monotonic]."""


class HeldKeys:
    """Which correction keys count as held at a step.

    hold_seconds None: a key is held from its down event to its up event (a window tells both).
    A float: a key counts as held for that long after its last down event; a terminal only sends
    repeated down events while a key is held (after the auto-repeat delay). In both, a key pressed
    and released between two steps still counts for one step.
    """

    def __init__(self, hold_seconds: float | None = None):
        self.hold_seconds = hold_seconds
        self._down: dict[str, float] = {}
        self._tapped: set[str] = set()

    def handle(self, event: KeyEvent) -> None:
        if event.down:
            self._down[event.key] = event.time
            self._tapped.add(event.key)
        else:
            self._down.pop(event.key, None)

    def held(self, now: float) -> set[str]:
        """The keys held at `now` [s], and those tapped since the last call."""
        if self.hold_seconds is not None:
            for key in [key for key, t in self._down.items() if now - t > self.hold_seconds]:
                del self._down[key]
        keys = set(self._down) | self._tapped
        self._tapped = set()
        return keys


class FrontEnd(Protocol):
    """A keyboard and a display: a window, or a terminal."""

    hold_seconds: float | None
    """None if the front end reports key releases; else how long a key counts as held after a press."""

    def read_events(self) -> list[KeyEvent]:
        """Key events since the last call; never blocks."""

    def show(self, status: LoopStatus) -> None:
        """Show the loop's status."""

    def on_step(self, event: StepEvent) -> None:
        """Show a step (a window draws the frame)."""

    def close(self) -> None: ...


class KeyboardTeacher:
    """A human at the keyboard: a Teacher (h from the held keys), the loop's Controls (commands
    from the other keys) and a StepObserver (its front end shows the steps)."""

    def __init__(self, key_map: KeyMap, front_end: FrontEnd, clock: Callable[[], float] = time.monotonic,
                 demonstration_step: float = DEMONSTRATION_STEP):
        self.demonstration_step = demonstration_step
        """How far the held keys move the target per control step while demonstrating (action units)."""
        self.key_map = key_map
        self.front_end = front_end
        self.clock = clock
        self.held = HeldKeys(front_end.hold_seconds)

    def poll(self) -> list[Command]:
        commands = []
        for event in self.front_end.read_events():
            if event.key in COMMAND_KEYS:
                if event.down:
                    commands.append(COMMAND_KEYS[event.key])
            elif event.key in self.key_map.keys:
                self.held.handle(event)
        return commands

    def feedback(self, agent_action: np.ndarray, teacher_action: np.ndarray, step: int) -> np.ndarray:
        """h (A,) from the correction keys held now (the oracle's action is not used)."""
        return self.key_map.correction(self.held.held(self.clock()))

    def demonstrate(self, previous_action: np.ndarray, teacher_action: np.ndarray) -> np.ndarray:
        """Basic D-COACH's demonstration: the keys held move the previous target by
        demonstration_step per dimension of their h (the oracle's action is not used)."""
        h = self.key_map.correction(self.held.held(self.clock()))
        return np.clip(np.asarray(previous_action, dtype=np.float32) + self.demonstration_step * h, -1.0, 1.0)

    def intervene(self, agent_action: np.ndarray, teacher_action: np.ndarray, previous_action: np.ndarray,
                  step: int) -> np.ndarray | None:
        """hg-dagger: while an arrow key is held the person drives, as in a demonstration (the keys
        move the previous target); None while no key is held."""
        if not np.any(self.key_map.correction(self.held.held(self.clock()))):
            return None
        return self.demonstrate(previous_action, teacher_action)

    def show(self, status: LoopStatus) -> None:
        self.front_end.show(status)

    def on_step(self, event: StepEvent) -> None:
        self.front_end.on_step(event)

    def state_dict(self) -> None:
        """A person keeps no state a resumed session could restore."""
        return None

    def load_state_dict(self, state: dict) -> None:
        pass

    def __enter__(self) -> "KeyboardTeacher":
        return self

    def __exit__(self, *exc) -> None:
        self.close()

    def close(self) -> None:
        self.front_end.close()


def status_line(status: LoopStatus) -> str:
    """The loop's status in one line."""
    state = "PAUSED" if status.paused else ("learning" if status.learning else "TESTING (learning off)")
    cost = "-" if status.cost is None else f"{status.cost:.4f}"
    figure = f"return {status.episode_return:.1f}" if status.episode_return is not None else f"cost {cost}"
    h = "-" if status.h is None else " ".join(f"{int(v):+d}" for v in status.h)
    line = (f"{status.time / 60:5.2f}/{status.total / 60:g} min  {state}  episode {status.episode}  {figure}"
            f"  corrections {status.corrections}  last h {h}")
    if status.overruns:
        line += f"  overruns {status.overruns}"
    if status.message:
        line += f"  [{status.message}]"
    return line
