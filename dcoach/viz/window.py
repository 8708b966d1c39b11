"""The keyboard teacher's window: the overhead view with the target and the last correction drawn
on it, the loop's status and the keys' help; it takes the keys (SDL 2 through pygame)."""

from __future__ import annotations

import os
import time

os.environ.setdefault("PYGAME_HIDE_SUPPORT_PROMPT", "1")

import numpy as np  # noqa: E402
import pygame  # noqa: E402

from dcoach.arm.env import ArmEnv  # noqa: E402
from dcoach.arm.sim import FULL_FRAME  # noqa: E402
from dcoach.errors import ConfigError  # noqa: E402
from dcoach.session.controls import LoopStatus  # noqa: E402
from dcoach.session.keys import COMMAND_HELP, KeyEvent, KeyMap, status_line  # noqa: E402
from dcoach.session.loop import StepEvent  # noqa: E402

PANEL_HEIGHT = 66
"""Status and help lines under the camera view [px]."""
TARGET_COLOUR = (255, 200, 0)
EE_COLOUR = (40, 90, 255)
OBJECT_COLOUR = (230, 30, 30)
CORRECTION_COLOUR = (0, 220, 90)
ARROW_PX = 60
"""Length of the drawn correction arrow per unit of h [px]."""


def correction_arrow(start_px: np.ndarray, h: np.ndarray) -> np.ndarray | None:
    """The end (2,) [px] of the arrow drawn for correction h (image axes: +y is up, so the screen's
    row goes the other way), or None for no correction."""
    if h is None or not np.any(h[:2]):
        return None
    return np.asarray(start_px, dtype=np.float64) + ARROW_PX * np.array([h[0], -h[1]], dtype=np.float64)


OBSERVATION_VIEW_PX = 480
"""Side of the window's view of another env than the arm's: the policy's image, enlarged [px]."""


def enlarged(observation: np.ndarray, size: int) -> np.ndarray:
    """A uint8 image (H, W, 1 or 3) as RGB (size, size, 3), each pixel repeated (no smoothing)."""
    rows = np.arange(size) * observation.shape[0] // size
    cols = np.arange(size) * observation.shape[1] // size
    image = observation[rows][:, cols]
    return np.repeat(image, 3, axis=2) if image.shape[2] == 1 else image


class WindowFrontEnd:
    """A pygame window over the env: the arm's overhead view with its marks, or for another env
    (Car Racing) the policy's image enlarged. Key names are pygame's ('left', 'space', 'r', ...)."""

    hold_seconds = None  # a window reports key releases

    def __init__(self, env: ArmEnv, key_map: KeyMap, title: str = "D-COACH teacher"):
        self.env = env
        self.key_map = key_map
        self.arm = isinstance(env, ArmEnv)
        try:
            pygame.display.init()
            pygame.font.init()
            width, height = (FULL_FRAME[1], FULL_FRAME[0]) if self.arm else (OBSERVATION_VIEW_PX,) * 2
            self.screen = pygame.display.set_mode((width, height + PANEL_HEIGHT))
        except pygame.error as error:
            raise ConfigError(f"cannot open the teacher's window ({error}); use --keyboard terminal") from None
        pygame.display.set_caption(title)
        self.font = pygame.font.Font(None, 20)
        self.frame_size = (width, height)
        self.last_event: StepEvent | None = None
        self.last_status: LoopStatus | None = None
        self._draw_help()
        pygame.display.flip()

    def read_events(self) -> list[KeyEvent]:
        events = []
        now = time.monotonic()
        for event in pygame.event.get():
            if event.type == pygame.QUIT:
                events.append(KeyEvent("q", True, now))  # closing the window saves and quits
            elif event.type in (pygame.KEYDOWN, pygame.KEYUP):
                name = pygame.key.name(event.key).strip("[]")  # the number pad's "[7]" is "7", as in a terminal
                events.append(KeyEvent(name, event.type == pygame.KEYDOWN, now))
        return events

    def on_step(self, event: StepEvent) -> None:
        self.last_event = event
        if not self.arm:
            view = enlarged(np.asarray(event.observation), OBSERVATION_VIEW_PX)
            self.screen.blit(pygame.surfarray.make_surface(np.ascontiguousarray(view.transpose(1, 0, 2))), (0, 0))
            return
        frame = self.env.backend.full_frame()
        surface = pygame.surfarray.make_surface(np.ascontiguousarray(frame.transpose(1, 0, 2)))
        self.screen.blit(surface, (0, 0))
        info = event.info
        target = self.env.target_px(event.action)
        pygame.draw.circle(self.screen, OBJECT_COLOUR, info["object_px"], 6, width=2)
        pygame.draw.circle(self.screen, EE_COLOUR, info["ee_px"], 5, width=2)
        x, y = target
        pygame.draw.line(self.screen, TARGET_COLOUR, (x - 8, y), (x + 8, y), 2)
        pygame.draw.line(self.screen, TARGET_COLOUR, (x, y - 8), (x, y + 8), 2)
        end = correction_arrow(target, event.h)
        if end is not None:
            pygame.draw.line(self.screen, CORRECTION_COLOUR, target, end, 3)
            pygame.draw.circle(self.screen, CORRECTION_COLOUR, end, 5)

    def show(self, status: LoopStatus) -> None:
        self.last_status = status
        width, height = self.frame_size
        pygame.draw.rect(self.screen, (20, 20, 20), (0, height, width, PANEL_HEIGHT))
        self.screen.blit(self.font.render(status_line(status), True, (235, 235, 235)), (6, height + 6))
        self._draw_help()
        if status.paused:
            banner = pygame.font.Font(None, 48).render("PAUSED (space resumes)", True, (255, 255, 255))
            self.screen.blit(banner, banner.get_rect(center=(width // 2, height // 2)))
        pygame.display.flip()

    def _draw_help(self) -> None:
        height = self.frame_size[1]
        self.screen.blit(self.font.render(self.key_map.describe(), True, (170, 200, 255)), (6, height + 26))
        self.screen.blit(self.font.render(COMMAND_HELP, True, (170, 170, 170)), (6, height + 45))

    def close(self) -> None:
        pygame.display.quit()  # a no-op once closed
