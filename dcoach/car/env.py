"""Car Racing as a teachable environment: gymnasium's `CarRacing-v3` (continuous), its state pixels
turned into the paper's observation, the expert's action in every step's info.

The observation: the 96x96x3 state pixels, downsampled to `image_size` square and, unless
`colour`, turned grey (the paper's 64x64x1). Actions [steer, gas, brake] in [-1, 1] x [0, 1] x [0, 1].
The episode's return is the environment's: +1000/N per new tile of a track of N tiles, -0.1 a
frame, -100 for leaving the playfield; an episode ends with the lap, off the playfield, or after
`episode_steps` frames. With `action_repeat` above 1 each action is held for that many frames (their
rewards summed) and the policy sees only the last.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import cv2
import gymnasium as gym
import numpy as np
import pygame
from pygame import gfxdraw
from gymnasium.envs.box2d import car_racing as box2d_car_racing

from dcoach.car.expert import ExpertConfig, TrackGeometry, expert_action
from dcoach.errors import ConfigError

ACTION_LOW = np.array([-1.0, 0.0, 0.0], dtype=np.float32)
ACTION_HIGH = np.array([1.0, 1.0, 1.0], dtype=np.float32)
"""Bounds of [steer, gas, brake]: steer -1 full left, +1 full right."""


@dataclass(frozen=True)
class CarRacingConfig:
    """The Car Racing environment's settings."""

    image_size: int = 64
    """Side of the square image the policy sees [px]. It is downsampled from the 96x96 state pixels."""
    colour: bool = False
    """Colour images; grey otherwise, as the paper. Colour: (H, W, 3); grey: (H, W, 1), as the paper
    and its reference code."""
    episode_steps: int = 1000
    """Frames after which an episode is truncated. gymnasium's limit for CarRacing-v3; 50 frames a
    second."""
    action_repeat: int = 1
    """Frames each action is held for. 1: the policy acts on every one of the 50 frames a second;
    2: 25 times a second (how a slower learner's loop would step), so half the corrections."""
    steps_per_second: float = 0.0
    """Teacher-time steps a second (0: the frame rate). The session's clock: 0 counts time as the
    car drives it, 50 / action_repeat steps a second; the paper's minutes were wall minutes of a
    loop that ran about 20.5 steps a second (docs/evaluation.md#the-time-axis-simulated-minutes-here-wall-clock-minutes-in-the-paper), which 20.5 counts."""
    lap_complete_percent: float = 0.95
    """Share of tiles visited that finishes a lap. The start tile ends a lap only once this share of
    the track's tiles has been visited."""

    def __post_init__(self) -> None:
        if not 8 <= self.image_size <= box2d_car_racing.STATE_W:
            raise ConfigError(f"image_size must lie in [8, {box2d_car_racing.STATE_W}] px, got {self.image_size}")
        if self.episode_steps < 1:
            raise ConfigError(f"episode_steps must be >= 1, got {self.episode_steps}")
        if not 1 <= self.action_repeat <= 10:
            raise ConfigError(f"action_repeat must be an integer frame count in 1-10, got {self.action_repeat}")
        if not (self.steps_per_second == 0.0 or 1.0 <= self.steps_per_second <= 1000.0):
            raise ConfigError(f"steps_per_second must be 0 (the frame rate) or lie in [1, 1000], got "
                              f"{self.steps_per_second}")
        if not 0.0 < self.lap_complete_percent <= 1.0:
            raise ConfigError(f"lap_complete_percent must lie in (0, 1], got {self.lap_complete_percent}")


class StatePixelsCarRacing(box2d_car_racing.CarRacing):
    """CarRacing whose step draws its state pixels on a 96x96 surface directly, where gymnasium's
    draws the 1000x800 window and shrinks it (most of a step's time); the score's digits are left
    out (unreadable at 96 px). Other render modes are gymnasium's."""

    skip_pixels = False
    """True while a frame's pixels will not be seen (an action held over several frames): its step
    draws nothing."""

    def _render(self, mode: str):
        if mode == "state_pixels" and self.skip_pixels:
            return None
        if mode != "state_pixels" or "t" not in self.__dict__:
            return super()._render(mode)
        width, height = box2d_car_racing.STATE_W, box2d_car_racing.STATE_H
        shrink = width / box2d_car_racing.WINDOW_W
        self.surf = pygame.Surface((width, height))
        angle = -self.car.hull.angle
        # gymnasium's zoom (with its first-second zoom-in) and view, scaled to the small surface.
        zoom = shrink * (0.1 * box2d_car_racing.SCALE * max(1 - self.t, 0)
                         + box2d_car_racing.ZOOM * box2d_car_racing.SCALE * min(self.t, 1))
        scroll = pygame.math.Vector2(-self.car.hull.position[0] * zoom,
                                     -self.car.hull.position[1] * zoom).rotate_rad(angle)
        translation = (width / 2 + scroll[0], box2d_car_racing.WINDOW_H * shrink / 4 + scroll[1])
        self._draw_world(zoom, translation, angle)
        self.car.draw(self.surf, zoom, translation, angle, False)
        self.surf = pygame.transform.flip(self.surf, False, True)
        self._render_indicators(width, height)
        return np.transpose(np.array(pygame.surfarray.pixels3d(self.surf)), axes=(1, 0, 2))


    def _polygons(self) -> tuple[np.ndarray, list]:
        """The grass patches and road tiles (P, 4, 2) [track units], in gymnasium's drawing order,
        and their colours (the tiles' are the live arrays the contact listener recolours)."""
        if getattr(self, "_polygons_of", None) is not self.road_poly:
            dim = box2d_car_racing.GRASS_DIM
            corners = np.array([(dim, 0), (0, 0), (0, dim), (dim, dim)], dtype=np.float64)
            grass = [corners + (dim * x, dim * y) for x in range(-20, 20, 2) for y in range(-20, 20, 2)]
            roads = [np.array(poly, dtype=np.float64) for poly, _ in self.road_poly]
            self._polygon_points = np.stack(grass + roads)
            self._polygon_colours = [self.grass_color] * len(grass) + [colour for _, colour in self.road_poly]
            self._polygons_of = self.road_poly
        return self._polygon_points, self._polygon_colours

    def _draw_world(self, zoom: float, translation: tuple[float, float], angle: float) -> None:
        """gymnasium's `_render_road` (background, grass, road) with the polygons transformed at
        once and only those that overlap the surface drawn (its own loop transforms each of the
        ~800 in Python and keeps all that overlap the big window)."""
        width, height = self.surf.get_size()
        self.surf.fill([int(c) for c in self.bg_color])
        points, colours = self._polygons()
        cos, sin = math.cos(angle), math.sin(angle)
        x = (points[..., 0] * cos - points[..., 1] * sin) * zoom + translation[0]
        y = (points[..., 0] * sin + points[..., 1] * cos) * zoom + translation[1]
        visible = ((x.max(axis=1) >= 0) & (x.min(axis=1) <= width) & (y.max(axis=1) >= 0) & (y.min(axis=1) <= height))
        for index in np.flatnonzero(visible):
            polygon = list(zip(x[index].tolist(), y[index].tolist()))
            colour = [int(c) for c in colours[index]]
            gfxdraw.aapolygon(self.surf, polygon, colour)
            gfxdraw.filled_polygon(self.surf, polygon, colour)


class CarRacingEnv(gym.Env):
    """Car Racing for a teaching session (dcoach.session.TeachableEnv): observations (S, S, 1)
    uint8 grey (or (S, S, 3) colour), actions [steer, gas, brake] (3,) float32 within
    ACTION_LOW..ACTION_HIGH (clipped to them), info['teacher_action'] the expert's action (3,) for
    the observation returned, info['lap_finished'] at a lap's end. No info['cost']: the task's
    figure is the episode's return."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": box2d_car_racing.FPS}

    control_period = 1.0 / box2d_car_racing.FPS
    """Teacher time a step takes [s] (set per instance): one frame of the environment's 50 a
    second times config.action_repeat, or 1 / config.steps_per_second. The car's physics advances
    1/50 s a frame either way."""
    replayable = True
    episodic_success = False
    action_names = ("steer", "gas", "brake")
    """What each action dimension is (recordings name their series so)."""

    def __init__(self, config: CarRacingConfig = CarRacingConfig(), expert: ExpertConfig = ExpertConfig(),
                 render_mode: str | None = None):
        if render_mode not in (None, *self.metadata["render_modes"]):
            raise ConfigError(f"render_mode must be one of None, {', '.join(self.metadata['render_modes'])}; "
                              f"got {render_mode!r}")
        self.config = config
        self.expert = expert
        self.render_mode = render_mode
        self.car_racing = StatePixelsCarRacing(continuous=True, lap_complete_percent=config.lap_complete_percent,
                                               render_mode=render_mode)
        channels = 3 if config.colour else 1
        self.observation_space = gym.spaces.Box(0, 255, (config.image_size, config.image_size, channels), np.uint8)
        self.action_space = gym.spaces.Box(ACTION_LOW, ACTION_HIGH, dtype=np.float32)
        self.control_period = (1.0 / config.steps_per_second if config.steps_per_second
                               else config.action_repeat / box2d_car_racing.FPS)
        self.track: TrackGeometry | None = None
        self.steps = 0
        """Frames since the episode's start (an action held for action_repeat frames counts them all)."""

    @property
    def home_action(self) -> np.ndarray:
        """No steering, no gas, no brake: the car stands still."""
        return np.zeros(3, dtype=np.float32)

    def device_report(self) -> None:
        return None

    def observation(self, pixels: np.ndarray) -> np.ndarray:
        """The state pixels (96, 96, 3) uint8 as the policy's image (S, S, C) uint8."""
        size = self.config.image_size
        image = pixels if size == pixels.shape[0] else cv2.resize(pixels, (size, size), interpolation=cv2.INTER_AREA)
        if self.config.colour:
            return np.ascontiguousarray(image)
        return cv2.cvtColor(image, cv2.COLOR_RGB2GRAY)[:, :, None]

    def teacher_action(self) -> np.ndarray:
        """The expert's action (3,) for the car as it is now."""
        hull = self.car_racing.car.hull
        angle = hull.angle
        # The car's body points along its local +y axis.
        forward = np.array([-math.sin(angle), math.cos(angle)])
        return expert_action(self.expert, self.track, np.array(hull.position), forward, np.array(hull.linearVelocity))

    def reset(self, *, seed: int | None = None, options: dict | None = None) -> tuple[np.ndarray, dict]:
        super().reset(seed=seed)
        # The track is drawn from the inner env's generator, seeded from ours.
        inner_seed = int(self.np_random.integers(2**31)) if seed is not None else None
        pixels, _ = self.car_racing.reset(seed=inner_seed, options=options)
        self.track = TrackGeometry(self.car_racing.track)
        self.steps = 0
        return self.observation(pixels), {"teacher_action": self.teacher_action()}

    def step(self, action: np.ndarray) -> tuple[np.ndarray, float, bool, bool, dict]:
        if self.track is None:
            raise gym.error.ResetNeeded("call reset() before step()")
        action = np.clip(np.asarray(action, dtype=np.float32).reshape(3), ACTION_LOW, ACTION_HIGH)
        reward, terminated, inner_info = 0.0, False, {}
        frames = min(self.config.action_repeat, self.config.episode_steps - self.steps)
        for frame in range(frames):
            self.car_racing.skip_pixels = frame < frames - 1
            pixels, frame_reward, terminated, _, inner_info = self.car_racing.step(action)
            reward += frame_reward
            self.steps += 1
            if terminated:
                break
        self.car_racing.skip_pixels = False
        if pixels is None:  # the episode ended on a frame that was not drawn
            pixels = self.car_racing._render("state_pixels")
        truncated = not terminated and self.steps >= self.config.episode_steps
        info = {"teacher_action": self.teacher_action(), "tiles": self.car_racing.tile_visited_count,
                "track_tiles": len(self.track)}
        if "lap_finished" in inner_info:
            info["lap_finished"] = inner_info["lap_finished"]
        return self.observation(pixels), float(reward), bool(terminated), bool(truncated), info

    def render(self) -> np.ndarray | None:
        """The 600x400 view gymnasium draws, for viewing (render_mode 'rgb_array'); not drawn per step."""
        return self.car_racing.render() if self.render_mode == "rgb_array" else None

    def close(self) -> None:
        self.car_racing.close()


def make_env(config: CarRacingConfig = CarRacingConfig(), task: ExpertConfig = ExpertConfig(),
             render_mode: str | None = None, backend=None) -> CarRacingEnv:
    """The Car Racing environment (what gymnasium.make('dcoach/CarRacing-v0') builds). task: the
    expert's settings; backend must be None (it runs in simulation only)."""
    if backend is not None:
        raise ConfigError("Car Racing runs in simulation only: no --backend real")
    return CarRacingEnv(config, task, render_mode=render_mode)


make_env.metadata = CarRacingEnv.metadata  # gymnasium.make reads its render modes off the entry point

__all__ = ["ACTION_HIGH", "ACTION_LOW", "CarRacingConfig", "CarRacingEnv", "StatePixelsCarRacing", "make_env"]
