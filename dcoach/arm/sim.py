"""The MuJoCo simulation backend: joint readings, joint targets and camera frames of a scene."""

from __future__ import annotations

import copy

import mujoco
import numpy as np

from dcoach.arm.camera import PinholeCamera
from dcoach.arm.image import resize_area
from dcoach.arm.model import ARM_PREFIX, CAMERA_NAME, EE_SITE, JOINT_NAMES, OBJECT_BODY, ArmScene

FULL_FRAME = (480, 640)
"""(height, width) of the overhead camera's full frame [px]."""
SUPERSAMPLING = 2
"""Observations are rendered at this multiple of their size, then area-averaged (anti-aliasing)."""
OBSERVATION_TESSELLATION = (12, 6)
"""(slices, stacks) of round geoms in observation renders: MuJoCo's default (28, 16) costs twice
the CPU render time and makes no visible difference at 128 px."""
VISUAL_FIELDS = ("geom_rgba", "geom_size", "geom_matid", "mat_rgba", "light_diffuse", "light_ambient",
                 "light_specular")
"""Model arrays a scene randomiser may change between episodes that MuJoCo's renderer reads from
its own model (poses it reads from the data): `SimBackend.sync_visuals` copies them."""
HEADLIGHT_FIELDS = ("ambient", "diffuse", "specular")
"""The same for the headlight's colours (model.vis.headlight)."""


class SimBackend:
    """The arm and its scene simulated in MuJoCo, seen through the overhead camera."""

    simulated = True
    """The world is simulated: tasks place and move its objects, and episodes can be replayed."""
    paces_itself = False
    """Simulated time passes as fast as the machine computes it."""
    pacer = None

    def __init__(self, scene: ArmScene):
        self.scene = scene
        self.model = scene.model
        self.data = mujoco.MjData(self.model)
        self.qpos_index = np.array([self.model.joint(ARM_PREFIX + n).qposadr[0] for n in JOINT_NAMES])
        self.dof_index = np.array([self.model.joint(ARM_PREFIX + n).dofadr[0] for n in JOINT_NAMES])
        self.actuator_index = np.array([self.model.actuator(ARM_PREFIX + n).id for n in JOINT_NAMES])
        self._renderers: dict[tuple[int, int], mujoco.Renderer] = {}
        mujoco.mj_forward(self.model, self.data)
        self.refresh_camera()

    # -- the arm ----------------------------------------------------------------------------------
    def reset(self, q: np.ndarray) -> None:
        """Put the scene at its initial state with the arm at rest at joint angles q (3,) [rad]."""
        mujoco.mj_resetData(self.model, self.data)
        self.data.qpos[self.qpos_index] = q
        self.data.ctrl[self.actuator_index] = q
        mujoco.mj_forward(self.model, self.data)

    def forward(self) -> None:
        """Recompute positions after the state was set by hand (e.g. a moved mocap body)."""
        mujoco.mj_forward(self.model, self.data)

    def sense(self) -> None:
        """Nothing to read: the simulation is always current."""

    def report(self) -> None:
        """No device figures in simulation."""
        return None

    def joint_positions(self) -> np.ndarray:
        """Measured joint angles (3,) [rad]."""
        return self.data.qpos[self.qpos_index].copy()

    def joint_velocities(self) -> np.ndarray:
        """Measured joint velocities (3,) [rad/s]."""
        return self.data.qvel[self.dof_index].copy()

    def command(self, q: np.ndarray) -> None:
        """Set the joint targets (3,) [rad] of the position actuators."""
        self.data.ctrl[self.actuator_index] = q

    def advance(self, duration: float) -> None:
        """Simulate `duration` seconds (a whole number of physics steps)."""
        steps = max(1, round(duration / self.model.opt.timestep))
        mujoco.mj_step(self.model, self.data, nstep=steps)

    @property
    def time(self) -> float:
        """Simulated time since reset [s]."""
        return float(self.data.time)

    def ee_position(self) -> np.ndarray:
        """The end-effector site in the world (3,) [m]."""
        return self.data.site(ARM_PREFIX + EE_SITE).xpos.copy()

    def body_position(self, name: str) -> np.ndarray:
        """A scene body's origin in the world (3,) [m]."""
        return self.data.body(name).xpos.copy()

    # -- the camera -------------------------------------------------------------------------------
    def _renderer(self, height: int, width: int, coarse: bool) -> mujoco.Renderer:
        key = (height, width, coarse)
        if key not in self._renderers:
            # A copy of the model whose offscreen buffer is just this size renders faster; the
            # copy only serves the visual settings, the state comes from self.data each time.
            model = copy.copy(self.model)
            model.vis.global_.offwidth, model.vis.global_.offheight = width, height
            if coarse:
                model.vis.quality.numslices, model.vis.quality.numstacks = OBSERVATION_TESSELLATION
            self._renderers[key] = mujoco.Renderer(model, height=height, width=width)
        return self._renderers[key]

    def render(self, height: int, width: int, coarse: bool = False) -> np.ndarray:
        """The overhead camera's image at height x width, uint8 (height, width, 3).

        coarse: draw round geoms with fewer triangles (OBSERVATION_TESSELLATION), for speed.
        """
        renderer = self._renderer(height, width, coarse)
        renderer.update_scene(self.data, camera=CAMERA_NAME)
        return renderer.render()

    def ee_px(self) -> np.ndarray:
        """Where the end-effector marker's centre appears in the full frame (2,) [px], projected exactly."""
        return self.camera.project(self.ee_position())

    def object_px(self) -> np.ndarray:
        """Where the object's centre appears in the full frame (2,) [px], projected exactly."""
        return self.camera.project(self.body_position(OBJECT_BODY))

    def full_frame(self) -> np.ndarray:
        """The overhead camera's full frame, uint8 (480, 640, 3)."""
        return self.render(*FULL_FRAME)

    def observation(self, height: int, width: int) -> np.ndarray:
        """The policy's view: the camera's whole field at (height, width, 3), uint8.

        The camera is defined by its intrinsics, so a render at any size shows the full frame's
        field. Rendered at SUPERSAMPLING x the size and area-averaged: close to downsampling the
        full frame, for a fraction of its render time.
        """
        frame = self.render(SUPERSAMPLING * height, SUPERSAMPLING * width, coarse=True)
        return resize_area(frame, height, width)

    def sync_visuals(self) -> None:
        """Make the renderers draw the colours, sizes, materials and lights now in `self.model`.

        Each renderer keeps its own copy of the model (see `_renderer`), and MuJoCo's renderer takes
        colours and lights from its model, not from the data: a change of those in `self.model`
        shows only once copied. Renderers made later copy `self.model` as it is then.
        """
        for renderer in self._renderers.values():
            model = renderer.model
            for name in VISUAL_FIELDS:
                getattr(model, name)[:] = getattr(self.model, name)
            for name in HEADLIGHT_FIELDS:
                setattr(model.vis.headlight, name, getattr(self.model.vis.headlight, name))

    def refresh_camera(self) -> None:
        """Read the overhead camera's pose anew (after its model pose was changed and `forward`),
        so that projections, and so the cost, follow the camera that renders."""
        self.camera = PinholeCamera.from_model(self.model, self.data, CAMERA_NAME,
                                               width=FULL_FRAME[1], height=FULL_FRAME[0])

    def close(self) -> None:
        for renderer in self._renderers.values():
            renderer.close()
        self._renderers.clear()
