"""The cluttered scene: the task's scene with its looks randomised per episode and distractors moving.

`--scene cluttered` (EnvConfig.scene) keeps the task, its objects, its cost and its teacher, and
changes only what the camera sees, so that the policy's image encoder must pick the end effector
and the object out of a varied picture instead of a fixed one. Per episode: the table's and the
workspace's look (plain, checker or grain, in a random muted colour), the scene light's direction,
intensity and colour and the headlight's, a jitter of the overhead camera of a few millimetres
and a fraction of a degree, and 2 or 3 distractors (flat shapes, in colours other than the task
object's red and the marker's blue) that glide over the workspace on their own smooth paths.

The distractors are mocap bodies of the scene's world, visual only (contype = conaffinity = 0), lying
flat just above the workspace and below every task object and the arm: they never hide the object
or the end-effector marker, and never touch anything, so the physics is the plain scene's.
`add_clutter` adds them, and the looks' textures and materials, to the scene's spec before it is
compiled (the XML files stay the plain scenes); `Clutter` draws an episode's looks at reset from
its own generator and moves the distractors before each control period.
"""

from __future__ import annotations

import colorsys
import math
from dataclasses import dataclass

import mujoco
import numpy as np

from dcoach.arm.model import CAMERA_NAME, WORKSPACE_GEOM
from dcoach.arm.paths import SmoothRandomPath
from dcoach.arm.sim import SimBackend
from dcoach.arm.workspace import Workspace

SCENES = ("plain", "cluttered")
"""The scenes an arm task can be seen in (EnvConfig.scene)."""

PREFIX = "clutter_"
"""Prefix of every element `add_clutter` adds."""
TABLE_GEOM = "table"
"""The table's top (around the workspace) in every scene; the workspace geom is dcoach.arm.model's."""
LIGHT = "top"
"""The scene's light (table.xml), whose direction and colour are drawn per episode."""
LOOKS = ("plain", "checker", "grain")
"""What the table and the workspace may look like: one colour, a checkerboard, wood-like stripes.
The textures are grey; the material's random colour tints them."""
SHAPES = (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_BOX, mujoco.mjtGeom.mjGEOM_ELLIPSOID)
"""The distractors' shapes, one each: a disc, a square tile, a flat ellipse."""
DISTRACTOR_COUNTS = (2, 3)
"""How many distractors an episode shows (drawn uniformly)."""
DISTRACTOR_HEIGHTS = (0.0015, 0.0025, 0.0035)
"""World z of each distractor's centre [m]: above the workspace's top (1 mm), below the reacher's disc
(whose top is at 1 cm) and the puck, and apart from each other so that overlaps draw cleanly."""
DISTRACTOR_HALF_THICKNESS = 0.0004
"""Half the distractors' thickness [m]: flat as stickers."""
DISTRACTOR_RADIUS = (0.012, 0.024)
"""Range of a distractor's half size in the table plane [m] (the reacher's disc has 0.016)."""
DISTRACTOR_SPEED = (0.015, 0.05)
"""Range of a distractor's speed [m/s] (the reacher's object moves at 0.03)."""
DISTRACTOR_TURN_RADIUS = (0.02, 0.05)
"""Range of a distractor path's tightest turn [m]."""
DISTRACTOR_HUES = ((45.0, 70.0), (85.0, 150.0), (160.0, 185.0))
"""Hue bands [deg] of the chromatic distractors: yellows, greens, cyans; far from the object's red
(0) and the marker's blue (about 225), and neither orange nor magenta, which lie between them. A
distractor is dark or light grey instead with probability 1/4."""
HIDDEN = np.array([0.0, 0.0, -0.5])
"""Where a distractor not shown this episode waits [m]: under the table, out of the camera's sight."""
LIGHT_TILT = math.radians(35.0)
"""The scene light's largest angle from straight down [rad]."""
LIGHT_DIFFUSE = (0.15, 0.4)
"""Range of the scene light's diffuse intensity (plain scene: 0.3)."""
HEADLIGHT_AMBIENT = (0.25, 0.4)
"""Range of the headlight's ambient intensity (plain scene: 0.35)."""
HEADLIGHT_DIFFUSE = (0.2, 0.4)
"""Range of the headlight's diffuse intensity (plain scene: 0.35)."""
LIGHT_TINT = 0.12
"""Each colour channel of a light is scaled by a factor within 1 +- this."""
CAMERA_SHIFT = 0.003
"""The camera's position moves by up to +-this per axis [m] from the scene's."""
CAMERA_TILT = math.radians(0.3)
"""The camera turns by up to +-this about each axis [rad] (0.3 deg: about 3 mm on the table)."""
GRAIN_TEXTURE = (256, 256)
"""(width, height) of the grain texture [texels]."""


def _grain_texture() -> bytes:
    """Wood-like grey grain, RGB uint8 (height, width, 3) as bytes: rings along the texture's width,
    bent gently by a fixed seeded noise, with fine streaks; every episode's grain has this pattern
    (its colour is random)."""
    width, height = GRAIN_TEXTURE
    rng = np.random.default_rng(0)
    x = np.linspace(0.0, 1.0, width, endpoint=False)[None, :]
    y = np.linspace(0.0, 1.0, height, endpoint=False)[:, None]
    # Low sine waves (whole periods, so the texture tiles) bend the rings as a plank's grain bends.
    bend = sum(rng.uniform(0.005, 0.02) * np.sin(2 * math.pi * (k * x + rng.uniform())) for k in (1, 2, 3))
    rings = 0.5 + 0.5 * np.sin(2 * math.pi * 10 * (y + bend))
    streaks = rng.normal(0.0, 1.0, (height, 1)) * 0.04  # fibres along the rings
    value = 0.7 + 0.3 * rings ** 4 + streaks + rng.normal(0.0, 0.015, (height, width))
    grey = (255 * np.clip(value, 0.0, 1.0)).astype(np.uint8)
    return np.repeat(grey[:, :, None], 3, axis=2).tobytes()


def _material_name(geom: str, look: str) -> str:
    return f"{PREFIX}{geom}_{look}"


def distractor_name(index: int) -> str:
    """The body (and geom) name of distractor `index`."""
    return f"{PREFIX}distractor{index}"


def add_clutter(spec: mujoco.MjSpec) -> None:
    """Add the distractors and the looks' textures and materials to a scene's spec (before the
    arm is attached): the `edit` of dcoach.arm.model.load_scene for the cluttered scene."""
    checker = spec.add_texture(name=PREFIX + "checker", type=mujoco.mjtTexture.mjTEXTURE_2D,
                               builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER, width=64, height=64,
                               rgb1=[1.0, 1.0, 1.0], rgb2=[0.72, 0.72, 0.72])
    width, height = GRAIN_TEXTURE
    grain = spec.add_texture(name=PREFIX + "grain", type=mujoco.mjtTexture.mjTEXTURE_2D, width=width,
                             height=height, nchannel=3)
    grain.data = _grain_texture()
    # texuniform: the pattern's size is in metres, whatever the geom's (a square is 2.5 cm, a ring 2.5 cm).
    textures = {"checker": (checker.name, [20.0, 20.0]), "grain": (grain.name, [4.0, 4.0])}
    for geom in (TABLE_GEOM, WORKSPACE_GEOM):
        for look in LOOKS:
            material = spec.add_material(name=_material_name(geom, look), specular=0.0, shininess=0.0)
            if look in textures:
                texture, repeat = textures[look]
                material.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = texture
                material.texrepeat = repeat
                material.texuniform = True
    for index, (shape, z) in enumerate(zip(SHAPES, DISTRACTOR_HEIGHTS)):
        body = spec.worldbody.add_body(name=distractor_name(index), mocap=True, pos=HIDDEN + [0, 0, z])
        # group 2, as the scenes' other visual geoms; its size is drawn per episode.
        body.add_geom(name=distractor_name(index), type=shape, contype=0, conaffinity=0, group=2, density=0,
                      size=[0.015, 0.015, DISTRACTOR_HALF_THICKNESS], rgba=[0.5, 0.5, 0.5, 1.0])


def _random_tint(rng: np.random.Generator, intensity: float) -> np.ndarray:
    """A light colour (3,): `intensity` grey, each channel scaled within 1 +- LIGHT_TINT."""
    return intensity * rng.uniform(1.0 - LIGHT_TINT, 1.0 + LIGHT_TINT, 3)


def _distractor_colour(rng: np.random.Generator) -> np.ndarray:
    """An RGBA colour (4,) that is neither the object's red nor the marker's blue."""
    if rng.uniform() < 0.25:
        # Dark or light, not the mid grey a table may have.
        grey = rng.uniform(0.08, 0.25) if rng.uniform() < 0.5 else rng.uniform(0.85, 1.0)
        return np.array([grey, grey, grey, 1.0])
    low, high = DISTRACTOR_HUES[rng.integers(len(DISTRACTOR_HUES))]
    rgb = colorsys.hsv_to_rgb(rng.uniform(low, high) / 360.0, rng.uniform(0.6, 1.0), rng.uniform(0.6, 1.0))
    return np.array([*rgb, 1.0])


def _surface_colour(rng: np.random.Generator, value: tuple[float, float]) -> np.ndarray:
    """A muted RGBA colour (4,) for the table or the workspace: any hue, saturation at most 0.35
    (a red object stays the reddest thing in view), brightness within `value`."""
    rgb = colorsys.hsv_to_rgb(rng.uniform(), rng.uniform(0.0, 0.35), rng.uniform(*value))
    return np.array([*rgb, 1.0])


def _small_rotation(rng: np.random.Generator, limit: float) -> np.ndarray:
    """A unit quaternion (4,) w, x, y, z of a rotation by up to +-limit [rad] about each axis."""
    quaternion = np.array([1.0, 0.0, 0.0, 0.0])
    for axis in np.eye(3):
        turn = np.empty(4)
        mujoco.mju_axisAngle2Quat(turn, axis, rng.uniform(-limit, limit))
        mujoco.mju_mulQuat(quaternion, quaternion, turn)
    return quaternion


@dataclass
class Distractor:
    """One distractor's mocap index, its path this episode, and whether it is shown."""

    mocap: int
    height: float
    """World z of its centre [m]."""
    path: SmoothRandomPath | None = None
    """None while hidden."""


class Clutter:
    """The cluttered scene's per-episode looks and its moving distractors, over a compiled model
    that `add_clutter` edited."""

    def __init__(self, model: mujoco.MjModel, workspace: Workspace):
        self.workspace = workspace
        self.distractors = [Distractor(mocap=int(model.body(distractor_name(i)).mocapid[0]), height=z)
                            for i, z in enumerate(DISTRACTOR_HEIGHTS)]
        self.geoms = [model.geom(distractor_name(i)).id for i in range(len(DISTRACTOR_HEIGHTS))]
        self.materials = {geom: {look: model.material(_material_name(geom, look)).id for look in LOOKS}
                          for geom in (TABLE_GEOM, WORKSPACE_GEOM)}
        self.light = model.light(LIGHT).id
        self.camera = model.camera(CAMERA_NAME).id
        # The scene's own camera pose, which each episode's jitter starts from.
        self.camera_pos = model.cam_pos[self.camera].copy()
        self.camera_quat = model.cam_quat[self.camera].copy()

    def reset(self, backend: SimBackend, rng: np.random.Generator) -> None:
        """Draw a new episode's looks and distractors from `rng`, and show them (after the task's reset)."""
        model = backend.model
        for geom, value in ((TABLE_GEOM, (0.25, 0.65)), (WORKSPACE_GEOM, (0.45, 0.9))):
            look = LOOKS[rng.integers(len(LOOKS))]
            material = self.materials[geom][look]
            model.geom_matid[model.geom(geom).id] = material
            model.mat_rgba[material] = _surface_colour(rng, value)

        tilt, azimuth = rng.uniform(0.0, LIGHT_TILT), rng.uniform(-math.pi, math.pi)
        model.light_dir[self.light] = [math.sin(tilt) * math.cos(azimuth), math.sin(tilt) * math.sin(azimuth),
                                       -math.cos(tilt)]
        model.light_diffuse[self.light] = _random_tint(rng, rng.uniform(*LIGHT_DIFFUSE))
        model.vis.headlight.ambient = _random_tint(rng, rng.uniform(*HEADLIGHT_AMBIENT))
        model.vis.headlight.diffuse = _random_tint(rng, rng.uniform(*HEADLIGHT_DIFFUSE))

        model.cam_pos[self.camera] = self.camera_pos + rng.uniform(-CAMERA_SHIFT, CAMERA_SHIFT, 3)
        quaternion = np.empty(4)
        mujoco.mju_mulQuat(quaternion, self.camera_quat, _small_rotation(rng, CAMERA_TILT))
        model.cam_quat[self.camera] = quaternion

        count = int(rng.choice(DISTRACTOR_COUNTS))
        # The paths roam the whole workspace; the distractors may pass under the object and the arm.
        low = self.workspace.center - self.workspace.half_extent
        high = self.workspace.center + self.workspace.half_extent
        for rank, index in enumerate(rng.permutation(len(self.distractors))):  # which shapes show: random
            distractor, geom = self.distractors[index], self.geoms[index]
            if rank >= count:
                distractor.path = None
                backend.data.mocap_pos[distractor.mocap] = HIDDEN + [0.0, 0.0, distractor.height]
                continue
            half = rng.uniform(*DISTRACTOR_RADIUS, 2)
            if int(model.geom_type[geom]) == mujoco.mjtGeom.mjGEOM_CYLINDER:
                half[1] = DISTRACTOR_HALF_THICKNESS  # a cylinder's size is (radius, half height)
            model.geom_size[geom] = [half[0], half[1], DISTRACTOR_HALF_THICKNESS]
            model.geom_rgba[geom] = _distractor_colour(rng)
            distractor.path = SmoothRandomPath(low, high, rng.uniform(*DISTRACTOR_SPEED),
                                               rng.uniform(*DISTRACTOR_TURN_RADIUS), rng)
            self._place(backend, distractor)
        backend.forward()  # the new camera pose and the distractors' places, into the data
        backend.refresh_camera()
        backend.sync_visuals()

    def before_physics(self, backend: SimBackend, period: float) -> None:
        """Move the shown distractors along their paths over the coming control period [s]. The
        physics step's own kinematics places them, so no extra mj_forward is needed."""
        for distractor in self.distractors:
            if distractor.path is not None:
                distractor.path.advance(period)
                self._place(backend, distractor)

    @staticmethod
    def _place(backend: SimBackend, distractor: Distractor) -> None:
        """Put a distractor where its path is, turned to its heading (a tile slides edge first)."""
        x, y = distractor.path.position
        backend.data.mocap_pos[distractor.mocap] = [x, y, distractor.height]
        heading = distractor.path.heading
        backend.data.mocap_quat[distractor.mocap] = [math.cos(heading / 2), 0.0, 0.0, math.sin(heading / 2)]


def clutter_generator(env_rng: np.random.Generator) -> np.random.Generator:
    """The clutter's own generator, derived from the env's without drawing from it: the child of the
    env's seed sequence, so the task's draws under a seed are the plain scene's."""
    return np.random.default_rng(env_rng.bit_generator.seed_seq.spawn(1)[0])


__all__ = ["Clutter", "SCENES", "add_clutter", "clutter_generator", "distractor_name"]
