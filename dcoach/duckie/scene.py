"""The Duckie Racing scene: the Duckiebot (assets/duckiebot.xml) on a free joint, on a floor whose
texture is the map's road (dcoach.duckie.road_texture), lit for contrast, composed with MjSpec."""

from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from dcoach.duckie.road_texture import GRASS, paint_road, texture_extent
from dcoach.duckie.track import LaneCurve

ASSETS_DIR = Path(__file__).resolve().parent / "assets"
ROBOT_FILE = ASSETS_DIR / "duckiebot.xml"
ROBOT_BODY = "duckiebot"
CAMERA_NAME = "onboard"
WHEELS = ("left_wheel", "right_wheel")
"""The wheels' joints and their velocity actuators, left then right."""
ROBOT_GROUP = 2
"""The geom group of the robot's own visual geoms, left out of the onboard camera's images."""
SKY_MARGIN = 2.0
"""How far beyond the painted area the horizon's walls stand [m]."""
PHYSICS_STEPS_PER_FRAME = 20
"""Physics steps in one control period: 1/600 s at 30 frames a second."""


def build_scene(curve: LaneCurve, frame_rate: float = 30.0) -> mujoco.MjModel:
    """The compiled scene of the robot on `curve`'s map; physics at PHYSICS_STEPS_PER_FRAME x
    `frame_rate` [Hz]."""
    spec = mujoco.MjSpec.from_file(str(ROBOT_FILE))
    spec.modelname = "duckie_racing"
    spec.option.timestep = 1.0 / (frame_rate * PHYSICS_STEPS_PER_FRAME)
    # implicitfast integrates the velocity actuators' damping implicitly: stable at kv's stiffness.
    spec.option.integrator = mujoco.mjtIntegrator.mjINT_IMPLICITFAST
    # No shadows and no multisampling: they dominate CPU render time (shared/facts.md).
    spec.visual.quality.shadowsize = 0
    spec.visual.quality.offsamples = 0
    spec.visual.global_.offwidth, spec.visual.global_.offheight = 160, 120
    spec.visual.headlight.ambient = [0.45, 0.45, 0.45]
    spec.visual.headlight.diffuse = [0.25, 0.25, 0.25]
    spec.visual.headlight.specular = [0.0, 0.0, 0.0]
    spec.body(ROBOT_BODY).add_freejoint(name="floating")

    image = paint_road(curve)
    road = spec.add_texture(name="road", type=mujoco.mjtTexture.mjTEXTURE_2D, width=image.shape[1],
                            height=image.shape[0], nchannel=3)
    road.data = np.ascontiguousarray(image).tobytes()
    spec.add_material(name="road", textures=["", "road"], specular=0.0, shininess=0.0, reflectance=0.0)
    spec.add_material(name="sky", rgba=[0.33, 0.38, 0.45, 1.0], emission=1.0, specular=0.0, shininess=0.0)
    # The grass beyond is a texture of one colour, so that it is drawn as the painted grass is.
    grass = spec.add_texture(name="grass", type=mujoco.mjtTexture.mjTEXTURE_2D, width=4, height=4, nchannel=3)
    grass.data = np.tile(np.array(GRASS, dtype=np.uint8), (4, 4, 1)).tobytes()
    spec.add_material(name="grass", textures=["", "grass"], specular=0.0, shininess=0.0, reflectance=0.0)

    world = spec.worldbody
    world.add_light(name="sun", pos=[0, 0, 3], dir=[0.3, 0.2, -1], type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
                    castshadow=False, diffuse=[0.5, 0.5, 0.5], specular=[0, 0, 0])
    low, high = texture_extent(curve)
    middle, half = (low + high) / 2, (high - low) / 2
    # The collision floor, grass beyond the painted area; the road is drawn on a visual plane a
    # millimetre above it, textured once over the painted area. A plane's third size is its grid
    # spacing when drawn: one cell each, since MuJoCo draws each cell (400 x 400 at 5 cm, 25 ms a frame).
    world.add_geom(name="floor", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[20, 20, 20], pos=[middle[0], middle[1], 0],
                   material="grass", friction=[1.0, 0.005, 0.0001])
    world.add_geom(name="road", type=mujoco.mjtGeom.mjGEOM_PLANE, size=[half[0], half[1], 2],
                   pos=[middle[0], middle[1], 0.001], material="road", contype=0, conaffinity=0)
    # The horizon: four unlit walls round the map, their faces toward it (a skybox doubles a 64x64
    # frame's render time; MuJoCo culls the inside of a box).
    reach = half + SKY_MARGIN
    walls = (("sky_north", [0, reach[1]], [reach[0], 0.05]), ("sky_south", [0, -reach[1]], [reach[0], 0.05]),
             ("sky_east", [reach[0], 0], [0.05, reach[1]]), ("sky_west", [-reach[0], 0], [0.05, reach[1]]))
    for name, centre, size in walls:
        world.add_geom(name=name, type=mujoco.mjtGeom.mjGEOM_BOX, size=[*size, 5.0],
                       pos=[middle[0] + centre[0], middle[1] + centre[1], 0], material="sky", contype=0, conaffinity=0)
    # The clipping planes are set relative to the extent: 3 m puts the near one 3 cm from the
    # camera, which sees the floor from 13 cm on.
    spec.stat.extent = 3.0
    return spec.compile()


__all__ = ["CAMERA_NAME", "PHYSICS_STEPS_PER_FRAME", "ROBOT_GROUP", "ROBOT_BODY", "WHEELS", "build_scene"]
