"""Recording teaching sessions with rerun: what the policy sees, does, is told, and how it fares."""

from __future__ import annotations

import io
import ipaddress
import signal
import threading
from collections import deque
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import PIL.Image
import rerun as rr
import rerun.blueprint as rrb

from dcoach.arm.env import ArmEnv
from dcoach.session.contract import action_names
from dcoach.session.loop import StepEvent
from dcoach.viz.scene3d import SceneGeometry
from dcoach.viz.server import RerunProcess, ViewerServer, ViewerWindow, running_viewer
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
    """To a viewer (spawn, serve), every entity's rows are sent as columns every this many steps:
    one call per entity instead of one per step, and the viewer stays within 2 s of the session."""
    chunk_bytes: int = 2 * 1024 * 1024
    """To a file, an entity's rows are sent once they fill this many bytes (and at the end): a
    file of chunks this size needs no `rerun rrd optimize` (whose target is 2 MiB)."""


def jpeg(image: np.ndarray, quality: int) -> bytes:
    """An RGB uint8 image (H, W, 3) as JPEG bytes."""
    stream = io.BytesIO()
    PIL.Image.fromarray(image).save(stream, format="JPEG", quality=quality)
    return stream.getvalue()


SERIES_COLOURS = ([31, 119, 180], [255, 127, 14], [44, 160, 44], [214, 39, 40])
"""The action's dimensions (and their labels and corrections) in every panel, in this order."""
SERIES_COLOUR_NAMES = ("blue", "orange", "green", "red")
CORRECTION_RATE_SECONDS = 1.0
"""feedback/rate counts the corrections over this much simulated time [s]."""
TARGET_COLOUR = [255, 215, 0]
TARGET_CROSS = 0.035
"""Half the span of the 3D target's cross [m]: wider than the end effector's marker (15 mm), so
the target shows while the arm sits on it."""


def series_legend(action_names: Sequence[str]) -> str:
    """'x blue, y orange': the colour of each action dimension, for titles that stand in for legends."""
    return ", ".join(f"{name} {SERIES_COLOUR_NAMES[index % len(SERIES_COLOUR_NAMES)]}"
                     for index, name in enumerate(action_names))


def plot(contents: str | list[str], name: str, y_range: tuple[float, float] | None = None) -> rrb.TimeSeriesView:
    """A time series view whose title names its series: a legend inside the plot covers the
    curves and is cut in a short panel."""
    return rrb.TimeSeriesView(contents=contents, name=name, plot_legend=rrb.PlotLegend(visible=False),
                              axis_y=None if y_range is None else rrb.ScalarAxis(range=y_range))


def default_blueprint(action_names: Sequence[str] = ("x", "y"), max_rate: float = 10.0) -> rrb.Blueprint:
    """Three columns, one quantity a plot (each on its own axis, so that h's +-1 is not squashed
    under a rate of up to `max_rate` corrections a second): the camera and what the policy sees;
    the 3D scene, the actions and the corrections; the costs, the autoencoder and the log."""
    legend = series_legend(action_names)
    # The frame and its markers are logged at the same steps; latest-at (no time range) shows
    # exactly one frame with the markers of that same step.
    camera = rrb.Spatial2DView(origin="camera", name="overhead camera (blue: end effector, red: object)")
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                camera,
                rrb.Horizontal(rrb.Spatial2DView(origin="policy/input", name="policy input"),
                               rrb.Spatial2DView(origin="policy/reconstruction", name="reconstruction")),
                row_shares=[2, 1]),
            rrb.Vertical(
                # Looking at the workspace from in front of the table, a little above the arm.
                rrb.Spatial3DView(origin="world", name="scene (yellow cross: the action's target)",
                                  eye_controls=rrb.EyeControls3D(position=(0.0, -0.45, 0.40),
                                                                 look_target=(0.0, 0.05, 0.05),
                                                                 eye_up=(0.0, 0.0, 1.0))),
                plot("action/**", f"actions ({legend}): lines; labels: dots", (-1.1, 1.1)),
                plot("feedback/h", f"corrections h ({legend})", (-1.3, 1.3)),
                row_shares=[2, 1.2, 0.8]),
            rrb.Vertical(
                plot("metrics/cost", "cost"),
                plot("feedback/rate", "corrections per second", (0.0, max_rate * 1.05)),
                plot("metrics/ae_error", "autoencoder error"),
                plot("metrics/encoder_frozen", "encoder frozen (1) or training (0)", (-0.1, 1.1)),
                rrb.TextLogView(origin="feedback/events", name="corrections log"),
                row_shares=[1, 1, 1, 0.7, 1.5]),
            column_shares=[1.1, 1, 1]),
        collapse_panels=True)


def row_bytes(kind: str, value) -> int:
    """About what one row of `kind` adds to a chunk [bytes]."""
    if kind in ("text", "jpeg"):
        return len(value)
    if kind == "image":
        return value.nbytes
    if kind == "transform":
        return 8 * 3 + 4 * 4
    return 8 * np.size(value)  # scalars, translation, points2d, strip3d: float64s


@dataclass
class Rows:
    """One entity's rows not yet sent."""

    kind: str
    steps: list[int] = field(default_factory=list)
    times: list[float] = field(default_factory=list)
    values: list = field(default_factory=list)
    nbytes: int = 0


class SeriesBuffer:
    """Per-step rows of several entities, sent to rerun as columns: one call per entity and
    batch instead of one per step (most of what logging costs), and chunks large enough that
    the recording needs no optimising.

    `chunk_bytes` set: an entity's rows are sent when they would pass that size (a file);
    otherwise only on `flush` (a viewer, flushed every few steps)."""

    def __init__(self, recording: rr.RecordingStream, chunk_bytes: int | None = None):
        self.recording = recording
        self.chunk_bytes = chunk_bytes
        self.rows: dict[str, Rows] = {}

    def add(self, kind: str, entity: str, step: int, time: float, value) -> None:
        """One row of `entity`: kind 'scalars' (a float or floats), 'text' (a str), 'transform'
        (position (3,), quaternion xyzw (4,)), 'translation' (position (3,)), 'points2d'
        (positions (P, 2)), 'strip3d' (points (P, 3)), 'image' (uint8 (H, W, C), C 1 or 3) or
        'jpeg' (bytes)."""
        rows = self.rows.setdefault(entity, Rows(kind))
        size = 16 + row_bytes(kind, value)  # 16: the row's step and time
        if self.chunk_bytes is not None and rows.steps and rows.nbytes + size > self.chunk_bytes:
            self._send(entity, rows)
        rows.steps.append(step)
        rows.times.append(time)
        rows.values.append(value)
        rows.nbytes += size

    @staticmethod
    def _columns(kind: str, values: list):
        if kind == "text":
            return rr.TextLog.columns(text=values, level=["INFO"] * len(values))
        if kind == "transform":
            return rr.Transform3D.columns(translation=np.array([v[0] for v in values]),
                                          quaternion=np.array([v[1] for v in values]))
        if kind == "translation":
            return rr.Transform3D.columns(translation=np.array(values))
        if kind == "points2d":
            return rr.Points2D.columns(positions=np.concatenate(values)).partition([len(v) for v in values])
        if kind == "strip3d":
            return rr.LineStrips3D.columns(strips=values).partition([1] * len(values))
        if kind == "jpeg":
            return rr.EncodedImage.columns(blob=values, media_type=["image/jpeg"] * len(values))
        if kind == "image":
            height, width, channels = values[0].shape
            image_format = rr.components.ImageFormat(width=width, height=height,
                                                     color_model="RGB" if channels == 3 else "L",
                                                     channel_datatype="U8")
            return rr.Image.columns(buffer=np.array(values).reshape(len(values), -1),
                                    format=[image_format] * len(values))
        return rr.Scalars.columns(scalars=np.array(values, dtype=np.float64))

    def _send(self, entity: str, rows: Rows) -> None:
        self.recording.send_columns(
            entity, indexes=[rr.TimeColumn("step", sequence=rows.steps), rr.TimeColumn("sim_time", duration=rows.times)],
            columns=self._columns(rows.kind, rows.values))
        rows.steps, rows.times, rows.values, rows.nbytes = [], [], [], 0

    def flush(self) -> None:
        """Send every buffered row."""
        for entity, rows in self.rows.items():
            if rows.steps:
                self._send(entity, rows)


def correction_text(step: int, h: np.ndarray, label: np.ndarray) -> str:
    """One line of the corrections log: 'step 12: h = [+1, -1], label = [-0.189, -1.000]' (the
    float32 label printed to the digits it has, not as the double nearest to it)."""
    h_text = ", ".join(f"{int(value):+d}" if value else "0" for value in h)
    label_text = ", ".join(f"{float(value):+.3f}" for value in label)
    return f"step {step}: h = [{h_text}], label = [{label_text}]"


class SessionRecorder:
    """Logs every step of a teaching session on the `step` and `sim_time` timelines."""

    def __init__(self, target: RerunTarget, env: ArmEnv, config: RecorderConfig = RecorderConfig(),
                 application_id: str = "dcoach"):
        self.config = config
        self.env = env
        self.target = target
        self.recording = rr.RecordingStream(application_id)
        self.server: RerunProcess | None = None
        """The viewer's process when this recorder started it (ended with the recorder, or with
        this process however it ends)."""
        self.keep_serving = True
        """Whether close() keeps a served recording (or the viewer's window) open until a stop
        signal; a command stopped by SIGTERM clears it, since it was asked to end."""
        self.arm = isinstance(env, ArmEnv)
        """The arm's 3D scene, full frame and marks are logged; for another env (Car Racing) the
        policy's images, the actions per dimension (`env.action_names`), feedback and metrics."""
        self.action_names = ("x", "y") if self.arm else (
            action_names(env) or tuple(f"a{index}" for index in range(env.action_space.shape[0])))
        blueprint = default_blueprint(self.action_names, max_rate=1.0 / env.control_period)
        if target.kind == "save":  # parse_rerun_target checked that the file can be written
            self.recording.save(target.path, default_blueprint=blueprint)
        elif target.kind == "spawn":
            # rerun's own spawn() starts a viewer that outlives this process; this one does not.
            url = running_viewer()  # one the user started: recordings go to it, and it stays theirs
            if url is None:
                self.server = ViewerWindow()
                url = self.server.grpc_url
            self.recording.connect_grpc(url, default_blueprint=blueprint)
        else:
            self.server = ViewerServer(target.bind)
            self.recording.connect_grpc(self.server.grpc_url, default_blueprint=blueprint)
            bind = ipaddress.ip_address(target.bind)
            print(f"rerun: open the web viewer at {self.server.viewer_url}"
                  + ("" if bind.is_loopback else
                     f" (listening on {target.bind}: anyone who reaches this machine can watch"
                     + (", at this machine's address in place of the loopback one)" if bind.is_unspecified
                        else ")")), flush=True)
        if self.arm:
            self.scene = SceneGeometry.from_model(env.backend.model)
            self.body_entities = [self.scene.body_entity("world/scene", body) for body in self.scene.body_ids]
            self.ee_path: deque[np.ndarray] = deque([env.backend.ee_position()], maxlen=config.path_length)
        # A file gets large chunks (it is read after the session); a viewer gets rows every few steps.
        self.series = SeriesBuffer(self.recording, config.chunk_bytes if target.kind == "save" else None)
        self.corrected_at: deque[bool] = deque(maxlen=max(1, round(CORRECTION_RATE_SECONDS / env.control_period)))
        """Whether each of the last CORRECTION_RATE_SECONDS' steps was corrected."""
        self._log_static()

    def _log(self, path: str, archetype, static: bool = False) -> None:
        self.recording.log(path, archetype, static=static)

    def _log_static(self) -> None:
        if self.arm:
            self.scene.log_static(self.recording, "world/scene")
            self._log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
            self._log("world/ee_path", rr.LineStrips3D.from_fields(radii=0.002, colors=[[40, 90, 255]]), static=True)
            self._log("camera/full/ee", rr.Points2D.from_fields(radii=4, colors=[[40, 90, 255]]), static=True)
            self._log("camera/full/object", rr.Points2D.from_fields(radii=4, colors=[[230, 30, 30]]), static=True)
            # The target moves as a frame; its cross (and a drop line to the table, which shows
            # where it is over the table) is drawn once in that frame.
            span, height = TARGET_CROSS, self.env.workspace.height
            self._log("world/target/cross", rr.LineStrips3D(
                [[[-span, 0, 0], [span, 0, 0]], [[0, -span, 0], [0, span, 0]], [[0, 0, 0], [0, 0, -height]]],
                radii=[0.003, 0.003, 0.001], colors=[TARGET_COLOUR] * 3), static=True)
            self._log("world/target/point", rr.Points3D([[0, 0, 0]], radii=0.008, colors=[TARGET_COLOUR]), static=True)
        colours = [SERIES_COLOURS[index % len(SERIES_COLOURS)] for index in range(len(self.action_names))]
        for name, colour in zip(self.action_names, colours):
            self._log(f"action/{name}", rr.SeriesLines(names=[name], colors=[colour]), static=True)
            self._log(f"action/label_{name}", rr.SeriesPoints(names=[f"label {name}"], colors=[colour],
                                                              marker_sizes=[2.0]), static=True)
        self._log("feedback/h", rr.SeriesPoints(names=[f"h {name}" for name in self.action_names], colors=colours,
                                                marker_sizes=[2.0] * len(colours)), static=True)
        self._log("feedback/rate", rr.SeriesLines(names=["corrections per second"], colors=[[44, 160, 44]]),
                  static=True)
        self._log("metrics/encoder_frozen", rr.SeriesLines(names=["frozen"], colors=[[148, 103, 189]]), static=True)

    def on_step(self, event: StepEvent) -> None:
        """Log one step: images, 3D poses, action, correction and metrics, every row at the
        step's own `step` and `sim_time` (the full frame and its markers at the same ones)."""
        config = self.config
        add = self.series.add
        step, time = event.step, event.time
        # Raw: 12 KiB a step, cheaper to log than to compress, and exactly what the policy saw.
        if event.observation.ndim == 3:  # an image; a state observation is in the 3D scene already
            add("image", "policy/input", step, time, event.observation)
        if step % config.frame_every == 0:
            if self.arm:
                add("strip3d", "world/ee_path", step, time, np.array(self.ee_path))
                add("jpeg", "camera/full", step, time, jpeg(self.env.backend.full_frame(), config.jpeg_quality))
                add("points2d", "camera/full/ee", step, time, np.asarray([event.info["ee_px"]], dtype=np.float64))
                add("points2d", "camera/full/object", step, time,
                    np.asarray([event.info["object_px"]], dtype=np.float64))
            if event.agent.config.uses_autoencoder:
                add("image", "policy/reconstruction", step, time, event.agent.reconstruct(event.observation))
        if self.arm:
            positions, quaternions = self.scene.body_poses(self.env.backend.data)
            for entity, position, quaternion in zip(self.body_entities, positions, quaternions):
                add("transform", entity, step, time, (position, quaternion))
            add("translation", "world/target", step, time,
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
            add("text", "feedback/events", step, time, correction_text(step, event.h, event.label))
        if "cost" in event.info:  # a task scored by its return has none
            add("scalars", "metrics/cost", step, time, float(event.info["cost"]))
        if not np.isnan(event.agent.ae_error):
            add("scalars", "metrics/ae_error", step, time, event.agent.ae_error)
        add("scalars", "metrics/corrections", step, time, float(event.corrections))
        add("scalars", "metrics/encoder_frozen", step, time, float(event.agent.encoder_frozen))
        if self.series.chunk_bytes is None and (step + 1) % self.config.flush_every == 0:
            self.series.flush()

    def __enter__(self) -> "SessionRecorder":
        return self

    def __exit__(self, exc_type, *rest) -> None:
        self.close(keep_serving=exc_type is None)  # a failed session's recording is not kept served

    def close(self, keep_serving: bool = True) -> None:
        """Flush and close the recording (the .rrd file is complete after this). A served recording,
        or the viewer window this recorder started, is kept open until SIGINT (Ctrl-C), SIGTERM or
        SIGHUP (or the window is closed), so that it can still be watched, unless keep_serving or
        the attribute of that name is False."""
        try:
            self.series.flush()
            self.recording.flush()
            if self.server is not None and keep_serving and self.keep_serving:
                self._wait_for_stop()
        finally:
            self._disconnect()

    def _wait_for_stop(self) -> None:
        if threading.current_thread() is not threading.main_thread():
            return  # signals reach the main thread only: nothing could end the wait
        what = "still serving the recording" if self.target.kind == "serve" else \
            "the viewer keeps the recording until its window is closed"
        stop = threading.Event()
        # Set here whatever they were: a shell starts a background job with SIGINT ignored. Set
        # before the line that says Ctrl-C stops it, so that a signal sent on seeing it is not missed.
        numbers = (signal.SIGINT, signal.SIGTERM, signal.SIGHUP)
        previous = {number: signal.getsignal(number) for number in numbers}
        for number in numbers:
            signal.signal(number, lambda *_: stop.set())
        try:
            print(f"rerun: the session is over; {what}, Ctrl-C to stop", flush=True)
            while self.server.running and not stop.wait(0.5):
                pass
        finally:
            for number, handler in previous.items():
                signal.signal(number, handler)

    def _disconnect(self) -> None:
        """Close the recording's connection before its server ends, so that the SDK's sender has
        nothing in flight (it reports a lost server as a transport error)."""
        self.recording.disconnect()
        if self.server is not None:
            self.server.close()
            self.server = None
