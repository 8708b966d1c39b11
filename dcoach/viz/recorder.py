"""Recording teaching sessions with rerun: what the policy sees, does, is told, and how it fares."""

from __future__ import annotations

from collections import deque
from dataclasses import dataclass

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from dcoach.arm.env import ArmEnv
from dcoach.session.loop import StepEvent
from dcoach.viz.scene3d import geom_batches, log_geoms
from dcoach.viz.target import RerunTarget


@dataclass(frozen=True)
class RecorderConfig:
    """What a recording holds and how often."""

    frame_every: int = 5
    """Log the full camera frame and the reconstruction every this many steps (5 at 10 Hz: 2 Hz)."""
    jpeg_quality: int = 85
    """JPEG quality of the logged images."""
    path_length: int = 50
    """Steps of the end effector's recent path drawn in 3D."""
    flush_every: int = 20
    """Time series are sent in columns of this many steps (one log call per series, not per step)."""


def default_blueprint() -> rrb.Blueprint:
    """Camera, policy input and reconstruction on the left; 3D scene and time series on the right."""
    return rrb.Blueprint(
        rrb.Horizontal(
            rrb.Vertical(
                rrb.Spatial2DView(origin="camera", name="overhead camera"),
                rrb.Horizontal(rrb.Spatial2DView(origin="policy/input", name="policy input"),
                               rrb.Spatial2DView(origin="policy/reconstruction", name="reconstruction")),
                row_shares=[2, 1]),
            rrb.Vertical(
                rrb.Spatial3DView(origin="world", name="scene"),
                rrb.TimeSeriesView(origin="metrics", name="metrics"),
                rrb.TimeSeriesView(contents=["action/**", "feedback/h"], name="actions and corrections"),
                rrb.TextLogView(origin="feedback/events", name="corrections")),
            column_shares=[1, 1]),
        collapse_panels=True)


class SeriesBuffer:
    """Rows of time series and text logs, sent to rerun as columns: far fewer log calls."""

    def __init__(self, recording: rr.RecordingStream):
        self.recording = recording
        self.rows: dict[str, tuple[list[int], list[float], list]] = {}

    def add(self, entity: str, step: int, time: float, value) -> None:
        steps, times, values = self.rows.setdefault(entity, ([], [], []))
        steps.append(step)
        times.append(time)
        values.append(value)

    def flush(self) -> None:
        for entity, (steps, times, values) in self.rows.items():
            if not steps:
                continue
            if isinstance(values[0], str):
                columns = rr.TextLog.columns(text=values, level=["INFO"] * len(values))
            else:
                columns = rr.Scalars.columns(scalars=np.array(values, dtype=np.float64))
            self.recording.send_columns(
                entity, indexes=[rr.TimeColumn("step", sequence=steps), rr.TimeColumn("sim_time", duration=times)],
                columns=columns)
            steps.clear()
            times.clear()
            values.clear()


class SessionRecorder:
    """Logs every step of a teaching session on the `step` and `sim_time` timelines."""

    def __init__(self, target: RerunTarget, env: ArmEnv, config: RecorderConfig = RecorderConfig(),
                 application_id: str = "dcoach"):
        self.config = config
        self.env = env
        self.recording = rr.RecordingStream(application_id)
        blueprint = default_blueprint()
        if target.kind == "save":
            target.path.parent.mkdir(parents=True, exist_ok=True)
            self.recording.save(target.path, default_blueprint=blueprint)
        elif target.kind == "spawn":
            self.recording.spawn(default_blueprint=blueprint)
        else:
            url = self.recording.serve_grpc(default_blueprint=blueprint)
            rr.serve_web_viewer(connect_to=url, open_browser=False)
            print(f"rerun: open the web viewer at http://localhost:9090/?url={url}", flush=True)
        self.fixed_geoms, self.moving_geoms = geom_batches(env.sim.model)
        self.ee_path: deque[np.ndarray] = deque(maxlen=config.path_length)
        self.series = SeriesBuffer(self.recording)
        self._log_static()

    def _log(self, path: str, archetype, static: bool = False) -> None:
        self.recording.log(path, archetype, static=static)

    def _log_static(self) -> None:
        log_geoms(self.recording, "world/scene", self.fixed_geoms, self.env.sim.data, static=True)
        self._log("world", rr.ViewCoordinates.RIGHT_HAND_Z_UP, static=True)
        self._log("action", rr.SeriesLines(names=["x", "y"]), static=True)
        self._log("feedback/h", rr.SeriesLines(names=["h_x", "h_y"]), static=True)

    def on_step(self, event: StepEvent) -> None:
        """Log one step: images, 3D poses, action, correction and metrics."""
        config = self.config
        self.recording.set_time("step", sequence=event.step)
        self.recording.set_time("sim_time", duration=event.time)
        self._log("policy/input", rr.Image(event.observation).compress(jpeg_quality=config.jpeg_quality))
        if event.step % config.frame_every == 0:
            self._log("camera/full", rr.Image(self.env.sim.full_frame()).compress(jpeg_quality=config.jpeg_quality))
            self._log("camera/full/ee", rr.Points2D([event.info["ee_px"]], radii=4, colors=[[40, 90, 255]]))
            self._log("camera/full/object", rr.Points2D([event.info["object_px"]], radii=4, colors=[[230, 30, 30]]))
            if event.agent.config.uses_autoencoder:
                self._log("policy/reconstruction",
                          rr.Image(event.agent.reconstruct(event.observation)).compress(jpeg_quality=config.jpeg_quality))
        log_geoms(self.recording, "world/scene", self.moving_geoms, self.env.sim.data)
        target = self.env.workspace.action_to_point(np.clip(event.action, -1, 1))
        self._log("world/target", rr.Points3D([target], radii=0.006, colors=[[255, 200, 0]]))
        self.ee_path.append(self.env.sim.ee_position())
        self._log("world/ee_path", rr.LineStrips3D([np.array(self.ee_path)], radii=0.002, colors=[[40, 90, 255]]))

        add = self.series.add
        step, time = event.step, event.time
        add("action/x", step, time, float(event.action[0]))
        add("action/y", step, time, float(event.action[1]))
        add("feedback/h", step, time, event.h.astype(np.float64))
        if event.label is not None:
            add("action/label_x", step, time, float(event.label[0]))
            add("action/label_y", step, time, float(event.label[1]))
            add("feedback/events", step, time,
                f"step {step}: h = {event.h.tolist()}, label = {np.round(event.label, 3).tolist()}")
        add("metrics/cost", step, time, float(event.info["cost"]))
        if not np.isnan(event.agent.ae_error):
            add("metrics/ae_error", step, time, event.agent.ae_error)
        add("metrics/corrections", step, time, float(event.corrections))
        add("metrics/encoder_frozen", step, time, float(event.agent.encoder_frozen))
        if (step + 1) % self.config.flush_every == 0:
            self.series.flush()

    def close(self) -> None:
        """Flush and close the recording (the .rrd file is complete after this)."""
        self.series.flush()
        self.recording.flush()
        self.recording.disconnect()
