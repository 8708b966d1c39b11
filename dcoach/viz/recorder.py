"""Recording teaching sessions with rerun: what the policy sees, does, is told, and how it fares."""

from __future__ import annotations

import io
import ipaddress
import time
from collections import deque
from dataclasses import dataclass

import numpy as np
import PIL.Image
import rerun as rr
import rerun.blueprint as rrb

from dcoach.arm.env import ArmEnv
from dcoach.session.loop import StepEvent
from dcoach.viz.scene3d import SceneGeometry
from dcoach.viz.server import ViewerServer
from dcoach.viz.target import RerunTarget


@dataclass(frozen=True)
class RecorderConfig:
    """What a recording holds and how often."""

    frame_every: int = 10
    """Log the full camera frame and the reconstruction every this many steps (10 at 10 Hz: 1 Hz)."""
    jpeg_quality: int = 85
    """JPEG quality of the logged full frames (the 64x64 images are logged raw)."""
    path_length: int = 50
    """Steps of the end effector's recent path drawn in 3D."""
    flush_every: int = 20
    """Time series are sent in columns of this many steps (one log call per series, not per step)."""


def jpeg(image: np.ndarray, quality: int) -> rr.EncodedImage:
    """An RGB uint8 image (H, W, 3) as a JPEG rerun image (encoded once, with no round trip)."""
    stream = io.BytesIO()
    PIL.Image.fromarray(image).save(stream, format="JPEG", quality=quality)
    return rr.EncodedImage(contents=stream.getvalue(), media_type="image/jpeg")


X_COLOUR, Y_COLOUR = [31, 119, 180], [255, 127, 14]
"""The action's x and y series (and their labels and corrections) in every panel."""
CORRECTION_RATE_SECONDS = 1.0
"""feedback/rate counts the corrections over this much simulated time [s]."""


def default_blueprint() -> rrb.Blueprint:
    """Camera, policy input and reconstruction on the left; a tall 3D scene and one plot per
    quantity on the right, so that each reads at a glance."""
    legend = rrb.PlotLegend(corner=rrb.components.Corner2D.LeftTop, visible=True)
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(origin="camera", name="overhead camera"),
                rrb.Horizontal(rrb.Spatial2DView(origin="policy/input", name="policy input"),
                               rrb.Spatial2DView(origin="policy/reconstruction", name="reconstruction")),
                row_shares=[2, 1]),
            rrb.Vertical(
                # Looking at the workspace from in front of the table, a little above the arm.
                rrb.Spatial3DView(origin="world", name="scene",
                                  eye_controls=rrb.EyeControls3D(position=(0.0, -0.45, 0.40),
                                                                 look_target=(0.0, 0.05, 0.05),
                                                                 eye_up=(0.0, 0.0, 1.0))),
                rrb.TimeSeriesView(contents=["metrics/cost", "metrics/ae_error"], name="cost and AE error",
                                   plot_legend=legend),
                rrb.TimeSeriesView(contents=["action/**"], name="actions (lines) and labels (dots)",
                                   plot_legend=legend, axis_y=rrb.ScalarAxis(range=(-1.1, 1.1))),
                rrb.TimeSeriesView(contents=["feedback/h", "feedback/rate"],
                                   name="corrections: h (dots) and per second", plot_legend=legend),
                rrb.TimeSeriesView(contents=["metrics/encoder_frozen"], name="encoder frozen (1) or training (0)",
                                   plot_legend=rrb.PlotLegend(visible=False), axis_y=rrb.ScalarAxis(range=(-0.1, 1.1))),
                rrb.TextLogView(origin="feedback/events", name="corrections"),
                row_shares=[4, 1.5, 1.5, 1.5, 0.8, 1]),
            column_shares=[1, 1]),
        collapse_panels=True)


class SeriesBuffer:
    """Per-step rows of several entities, sent to rerun as columns every few steps: one call per
    entity instead of one per step, which is most of what logging costs."""

    def __init__(self, recording: rr.RecordingStream):
        self.recording = recording
        self.rows: dict[str, tuple[str, list[int], list[float], list]] = {}

    def add(self, kind: str, entity: str, step: int, time: float, value) -> None:
        """One row of `entity`: kind 'scalars' (a float or floats), 'text' (a str), 'transform'
        (position (3,), quaternion xyzw (4,)), 'point' (position (3,)) or 'image' (uint8 (H, W, 3))."""
        _, steps, times, values = self.rows.setdefault(entity, (kind, [], [], []))
        steps.append(step)
        times.append(time)
        values.append(value)

    @staticmethod
    def _columns(kind: str, values: list):
        if kind == "text":
            return rr.TextLog.columns(text=values, level=["INFO"] * len(values))
        if kind == "transform":
            return rr.Transform3D.columns(translation=np.array([v[0] for v in values]),
                                          quaternion=np.array([v[1] for v in values]))
        if kind == "point":
            return rr.Points3D.columns(positions=np.array(values)).partition([1] * len(values))
        if kind == "image":
            height, width, _ = values[0].shape
            image_format = rr.components.ImageFormat(width=width, height=height, color_model="RGB",
                                                     channel_datatype="U8")
            return rr.Image.columns(buffer=np.array(values).reshape(len(values), -1),
                                    format=[image_format] * len(values))
        return rr.Scalars.columns(scalars=np.array(values, dtype=np.float64))

    def flush(self) -> None:
        """Send every buffered row."""
        for entity, (kind, steps, times, values) in self.rows.items():
            if not steps:
                continue
            self.recording.send_columns(
                entity, indexes=[rr.TimeColumn("step", sequence=steps), rr.TimeColumn("sim_time", duration=times)],
                columns=self._columns(kind, values))
            steps.clear()
            times.clear()
            values.clear()


class SessionRecorder:
    """Logs every step of a teaching session on the `step` and `sim_time` timelines."""

    def __init__(self, target: RerunTarget, env: ArmEnv, config: RecorderConfig = RecorderConfig(),
                 application_id: str = "dcoach"):
        self.config = config
        self.env = env
        self.target = target
        self.recording = rr.RecordingStream(application_id)
        self.server: ViewerServer | None = None
        blueprint = default_blueprint()
        if target.kind == "save":
            target.path.parent.mkdir(parents=True, exist_ok=True)
            self.recording.save(target.path, default_blueprint=blueprint)
        elif target.kind == "spawn":
            self.recording.spawn(default_blueprint=blueprint)
        else:
            self.server = ViewerServer(target.bind)
            self.recording.connect_grpc(self.server.grpc_url, default_blueprint=blueprint)
            print(f"rerun: open the web viewer at {self.server.viewer_url}"
                  + ("" if ipaddress.ip_address(target.bind).is_loopback else
                     f" (listening on {target.bind}: anyone who reaches this machine can watch)"), flush=True)
        self.arm = isinstance(env, ArmEnv)
        """The arm's 3D scene, full frame and marks are logged; for another env (Car Racing) the
        policy's images, the actions per dimension (`env.action_names`), feedback and metrics."""
        self.action_names = ("x", "y") if self.arm else tuple(
            getattr(env, "action_names", [f"a{index}" for index in range(env.action_space.shape[0])]))
        if self.arm:
            self.scene = SceneGeometry.from_model(env.backend.model)
            self.body_entities = [self.scene.body_entity("world/scene", body) for body in self.scene.body_ids]
            self.ee_path: deque[np.ndarray] = deque([env.backend.ee_position()], maxlen=config.path_length)
        self.series = SeriesBuffer(self.recording)
        self.corrected_at: deque[bool] = deque(maxlen=max(1, round(CORRECTION_RATE_SECONDS / env.control_period)))
        """Whether each of the last CORRECTION_RATE_SECONDS' steps was corrected."""
        self._log_static()

    def _log(self, path: str, archetype, static: bool = False) -> None:
        self.recording.log(path, archetype, static=static)

    def _log_static(self) -> None:
        if self.arm:
            self.scene.log_static(self.recording, "world/scene")
            self._log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        colours = [X_COLOUR, Y_COLOUR, [44, 160, 44], [214, 39, 40]]
        colours = [colours[index % len(colours)] for index in range(len(self.action_names))]
        for name, colour in zip(self.action_names, colours):
            self._log(f"action/{name}", rr.SeriesLines(names=[name], colors=[colour]), static=True)
            self._log(f"action/label_{name}", rr.SeriesPoints(names=[f"label {name}"], colors=[colour],
                                                              marker_sizes=[2.0]), static=True)
        self._log("feedback/h", rr.SeriesPoints(names=[f"h {name}" for name in self.action_names], colors=colours,
                                                marker_sizes=[2.0] * len(colours)), static=True)
        self._log("feedback/rate", rr.SeriesLines(names=["corrections per second"], colors=[[44, 160, 44]]),
                  static=True)
        self._log("metrics/encoder_frozen", rr.SeriesLines(names=["frozen"], colors=[[148, 103, 189]]), static=True)
        if self.arm:
            self._log("world/target", rr.Points3D.from_fields(radii=0.006, colors=[[255, 200, 0]]), static=True)

    def on_step(self, event: StepEvent) -> None:
        """Log one step: images, 3D poses, action, correction and metrics."""
        config = self.config
        self.recording.set_time("step", sequence=event.step)
        self.recording.set_time("sim_time", duration=event.time)
        add = self.series.add
        step, time = event.step, event.time
        # Raw: 12 KiB a step, cheaper to log than to compress, and exactly what the policy saw.
        if event.observation.ndim == 3:  # an image; a state observation is in the 3D scene already
            add("image", "policy/input", step, time, event.observation)
        if step % config.frame_every == 0:
            if self.arm:
                self._log("world/ee_path", rr.LineStrips3D([np.array(self.ee_path)], radii=0.002,
                                                           colors=[[40, 90, 255]]))
                self._log("camera/full", jpeg(self.env.backend.full_frame(), config.jpeg_quality))
                self._log("camera/full/ee", rr.Points2D([event.info["ee_px"]], radii=4, colors=[[40, 90, 255]]))
                self._log("camera/full/object", rr.Points2D([event.info["object_px"]], radii=4,
                                                            colors=[[230, 30, 30]]))
            if event.agent.config.uses_autoencoder:
                self._log("policy/reconstruction", rr.Image(event.agent.reconstruct(event.observation)))
        if self.arm:
            positions, quaternions = self.scene.body_poses(self.env.backend.data)
            for entity, position, quaternion in zip(self.body_entities, positions, quaternions):
                add("transform", entity, step, time, (position, quaternion))
            add("point", "world/target", step, time,
                self.env.workspace.action_to_point(np.clip(event.action, -1, 1)))
            self.ee_path.append(self.env.backend.ee_position())

        for index, name in enumerate(self.action_names):
            add("scalars", f"action/{name}", step, time, float(event.action[index]))
        self.corrected_at.append(event.label is not None)
        add("scalars", "feedback/rate", step, time, sum(self.corrected_at) / CORRECTION_RATE_SECONDS)
        if event.label is not None:
            add("scalars", "feedback/h", step, time, event.h.astype(np.float64))
            for index, name in enumerate(self.action_names):
                add("scalars", f"action/label_{name}", step, time, float(event.label[index]))
            add("text", "feedback/events", step, time,
                f"step {step}: h = {event.h.tolist()}, label = {np.round(event.label, 3).tolist()}")
        if "cost" in event.info:  # a task scored by its return has none
            add("scalars", "metrics/cost", step, time, float(event.info["cost"]))
        if not np.isnan(event.agent.ae_error):
            add("scalars", "metrics/ae_error", step, time, event.agent.ae_error)
        add("scalars", "metrics/corrections", step, time, float(event.corrections))
        add("scalars", "metrics/encoder_frozen", step, time, float(event.agent.encoder_frozen))
        if (step + 1) % self.config.flush_every == 0:
            self.series.flush()

    def __enter__(self) -> "SessionRecorder":
        return self

    def __exit__(self, exc_type, *rest) -> None:
        self.close(keep_serving=exc_type is None)  # a failed session's recording is not kept served

    def close(self, keep_serving: bool = True) -> None:
        """Flush and close the recording (the .rrd file is complete after this). A served
        recording is kept served until Ctrl-C, so that it can still be watched, unless
        keep_serving is False (the session failed)."""
        self.series.flush()
        self.recording.flush()
        if self.target.kind == "serve" and keep_serving:
            print("rerun: the session is over; still serving the recording, Ctrl-C to stop", flush=True)
            try:
                while True:
                    time.sleep(1.0)
            except KeyboardInterrupt:
                pass
        self.recording.disconnect()
        if self.server is not None:
            self.server.close()
