"""Co-simulation recording for the rerun viewer (rerun-sdk 0.41; the only module importing rerun).

:class:`CosimRecorder` is an observer of :func:`torquedrag.cosim.master.run_cosim`: time series on
the ``sim_time`` timeline (entity paths in :data:`SCALARS`), the well in 3D with the string coloured
by contact force, axial-force and torque profiles along MD, schedule/rig states and text events,
with a default blueprint. Display units (kN, kN.m) are converted here, at the edge.
"""
from __future__ import annotations

import math
import os
import shutil
import socket
import subprocess
import sys
import time
from pathlib import Path
from typing import Mapping

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from ..errors import InputError, OutputError
from ..fileio import _reason, commit, incomplete_path, make_folder
from .recording_data import nice_ceil, well_geometry
from .rrd_file import FLUSH_TIMEOUT_S, RrdFile

TIMELINE = "sim_time"

#: series name -> (entity path, legend label, factor SI -> display unit, colour RGB)
SCALARS: dict[str, tuple[str, str, float, tuple[int, int, int]]] = {
    "hookload_N": ("surface/hookload", "hookload [kN]", 1e-3, (31, 119, 180)),
    "surface_torque_Nm": ("surface/torque", "surface torque [kN.m]", 1e-3, (214, 39, 40)),
    "surface_axial_force_N": ("string/surface_axial_force", "axial force at surface [kN]", 1e-3, (120, 120, 200)),
    "bit_depth_m": ("string/bit_depth", "bit depth [m MD]", 1.0, (44, 160, 44)),
    "max_contact_force_N_per_m": ("string/max_contact_force", "max contact force [kN/m]", 1e-3, (148, 103, 189)),
    "string_lock_up": ("string/lock_up", "TorqueDrag lock_up [0/1]", 1.0, (200, 0, 0)),
    "block_velocity_m_per_s": ("rig/block_velocity", "block velocity [m/s]", 1.0, (255, 127, 14)),
    "block_velocity_command_m_per_s": ("rig/block_velocity_command", "command [m/s]", 1.0, (170, 170, 170)),
    "block_position_m": ("rig/block_position", "block position [m] (+ up)", 1.0, (188, 189, 34)),
    "rpm": ("rig/rpm", "top drive [rpm]", 1.0, (23, 190, 207)),
    "rpm_command": ("rig/rpm_command", "command [rpm]", 1.0, (170, 170, 170)),
    # the elastic string (torquedrag.dynamics.elastic): the bit's own speed, stretch, bit loads
    "bit_rpm": ("rig/bit_rpm", "bit [rpm]", 1.0, (214, 39, 40)),
    "string_stretch_m": ("string/stretch", "stretch [m]", 1.0, (140, 86, 75)),
    "weight_on_bit_N": ("string/weight_on_bit", "WOB [kN]", 1e-3, (127, 127, 127)),
    "stick_slip_severity": ("string/stick_slip_severity", "stick-slip severity [1]", 1.0, (227, 119, 194)),
    "drawworks_force_N": ("rig/drawworks_force", "drawworks force at hook [kN]", 1e-3, (255, 187, 120)),
    "drawworks_power_W": ("rig/drawworks_power", "drawworks power [kW]", 1e-3, (255, 187, 120)),
    "drawworks_stalled": ("rig/drawworks_stalled", "drawworks stalled [0/1]", 1.0, (200, 0, 0)),
    "top_drive_torque_Nm": ("rig/top_drive_torque", "top drive motor torque [kN.m]", 1e-3, (255, 152, 150)),
    "top_drive_power_W": ("rig/top_drive_power", "top drive power [kW]", 1e-3, (255, 152, 150)),
    "top_drive_stalled": ("rig/top_drive_stalled", "top drive stalled [0/1]", 1.0, (200, 0, 0)),
}
#: rig limits drawn as constant series next to the loads: (FMU, parameter, entity, label, factor, colour)
LIMITS = (
    ("Drawworks", "max_line_pull_N", "rig/line_pull_limit", "line-pull limit [kN]", 1e-3, (255, 200, 0)),
    ("TopDrive", "max_torque_Nm", "rig/top_drive_torque_limit", "top drive limit [kN.m]", 1e-3, (255, 200, 0)),
)
EVENTS = "events"
#: TorqueDrag ``operation`` output codes -> short state labels (codes: torquedrag.dynamics.stepper.OPERATION_CODES)
STRING_MOTION = {0: "static", 1: "pulling out", 2: "running in", 3: "rotating", 4: "rotating + pulling out",
                 5: "rotating + running in"}
PROFILE_VIEWS = {   # profile -> (entity root, title, Profiles attribute, factor, unit, colour)
    "axial_force": ("profiles/axial_force", "Axial force, tension +", "axial_force_N", 1e-3, "kN", (31, 119, 180)),
    "torque": ("profiles/torque", "Torque", "torque_Nm", 1e-3, "kN.m", (214, 39, 40)),
}
#: smallest value range of a profile view [display unit] (a zero profile still gets a readable axis)
PROFILE_MIN_SPAN = {"axial_force": 100.0, "torque": 10.0}
#: 2D profile plot box, in view units: value axis across, MD down (as on a well log)
_BOX_W, _BOX_H = 600.0, 1000.0
_LEVELS = {"INFO": rr.TextLogLevel.INFO, "WARN": rr.TextLogLevel.WARN, "ERROR": rr.TextLogLevel.ERROR}


def _rgb(c) -> list[int]:
    return [int(c[0]), int(c[1]), int(c[2])]


def contact_colors(values, vmax: float) -> np.ndarray:
    """RGB uint8 (n, 3) on a blue -> green -> yellow -> red scale, 0 .. ``vmax`` (clipped above)."""
    x = np.clip(np.asarray(values, dtype=float) / max(vmax, 1e-12), 0.0, 1.0)
    anchors = np.array([0.0, 0.33, 0.66, 1.0])
    cols = np.array([[40, 70, 200], [40, 180, 90], [240, 210, 40], [220, 30, 30]], dtype=float)
    return np.stack([np.interp(x, anchors, cols[:, i]) for i in range(3)], axis=1).astype(np.uint8)


def _ticks(lo: float, hi: float, n: int = 5) -> np.ndarray:
    step = nice_ceil((hi - lo) / n)
    start = math.ceil(lo / step - 1e-9) * step
    return np.arange(start, hi + 1e-9 * step, step)


def blueprint(*, start_time_s: float | None = None, end_time_s: float | None = None, show_line_pull_limit: bool = True,
              show_torque_limit: bool = True, contact_scale_N_per_m: float | None = None,
              well_points_m=None) -> rrb.Blueprint:
    """Default layout: time series left, the 3D well and events in the middle, MD profiles right.

    The time axes fit the data (or span ``start_time_s .. end_time_s`` when both are given); the
    time cursor follows the latest data, so a finished recording opens at its end state.
    """
    if start_time_s is not None and end_time_s is not None:
        x_axis = rrb.TimeAxis(view_range=rr.TimeRange(start=rrb.TimeRangeBoundary.absolute(seconds=start_time_s),
                                                      end=rrb.TimeRangeBoundary.absolute(seconds=end_time_s)))
    else:
        x_axis = None

    def series(name, paths, legend=True):
        return rrb.TimeSeriesView(name=name, origin="/", contents=list(paths), axis_x=x_axis,
                                  plot_legend=rrb.PlotLegend(rrb.Corner2D.RightBottom, visible=legend))

    left = rrb.Vertical(
        series("Hookload [kN]", ["surface/hookload"] + (["rig/line_pull_limit"] if show_line_pull_limit else []),
               legend=show_line_pull_limit),
        series("Surface torque [kN.m]", ["surface/torque"] + (["rig/top_drive_torque_limit"]
                                                              if show_torque_limit else []), legend=show_torque_limit),
        series("Block velocity [m/s] (+ up)", ["rig/block_velocity", "rig/block_velocity_command"]),
        series("Top drive and bit speed [rpm]", ["rig/rpm", "rig/rpm_command", "rig/bit_rpm"]),
        series("Bit depth [m MD]", ["string/bit_depth"], legend=False),
        row_shares=[1.5, 1.1, 1.0, 0.9, 0.8],
    )
    eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital)
    if well_points_m is not None:
        # look at the well from the side, perpendicular to its mean plane, TVD down
        pts = np.asarray(well_points_m, dtype=float)
        lo, hi = pts.min(axis=0), pts.max(axis=0)
        centre = 0.5 * (lo + hi)
        size = float(max(np.max(hi - lo), 1.0))
        horiz = pts[-1, :2] - pts[0, :2]
        side = np.array([-horiz[1], horiz[0]]) if np.linalg.norm(horiz) > 1e-6 * size else np.array([0.0, 1.0])
        side = side / np.linalg.norm(side)
        pos = centre + np.array([side[0], side[1], -0.25]) * 0.95 * size
        eye = rrb.EyeControls3D(kind=rrb.Eye3DKind.Orbital, position=pos.tolist(), look_target=centre.tolist(),
                                eye_up=[0.0, 0.0, -1.0])
    scale = ("" if contact_scale_N_per_m is None
             else f" 0 (blue) .. {contact_scale_N_per_m / 1e3:g} kN/m (red)")
    middle = rrb.Vertical(
        rrb.Spatial3DView(name=f"Well 3D, contact force{scale}", origin="/well",
                          line_grid=rrb.LineGrid3D(visible=False),
                          eye_controls=eye),
        rrb.StateTimelineView(name="Schedule / rig / string motion", origin="/state", time_view=x_axis),
        rrb.TextLogView(name="Events", origin="/" + EVENTS,
                        columns=rrb.TextLogColumns(timeline_columns=[TIMELINE],
                                                   text_log_columns=["loglevel", "body"])),
        row_shares=[1.5, 0.8, 1.0],
    )
    bounds = rrb.VisualBounds2D(x_range=[-150.0, _BOX_W + 40.0], y_range=[-45.0, _BOX_H + 50.0])
    right = rrb.Vertical(
        *[rrb.Spatial2DView(name=f"{title} [{unit}] vs MD", origin="/" + root, visual_bounds=bounds)
          for root, title, _, _, unit, _ in PROFILE_VIEWS.values()],
    )
    return rrb.Blueprint(
        rrb.Horizontal(left, middle, right, column_shares=[1.3, 1.0, 0.75]),
        rrb.BlueprintPanel(state="collapsed"),
        rrb.SelectionPanel(state="collapsed"),
        rrb.TimePanel(state="collapsed", timeline=TIMELINE, play_state="following"),
        collapse_panels=False,
    )


def _limit_relevant(limit_display: float | None, load_max_SI: float | None) -> bool:
    """Plot a rig limit next to a load only if it is within 1.5x of the expected load (else it squashes the plot)."""
    if limit_display is None:
        return False
    if load_max_SI is None:
        return True
    return limit_display <= 1.5 * load_max_SI * 1e-3


def _check_rrd(path: Path) -> None:
    """OSError unless ``path`` reads back as a whole rerun stream, footer included: a stream cut short
    (full disk while the encoder finished) must not be renamed into place as if complete. Reads the
    footer and manifest only (fast)."""
    import errno
    import warnings

    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        try:
            rr.chunk.RrdReader(str(path)).recordings()
        except Exception as e:   # rerun's reader raises its own error types
            raise OSError(errno.EIO, f"the written stream does not read back ({type(e).__name__}: {e}); "
                                     "full disk?") from None
    if any("footer" in str(w.message) for w in caught):
        raise OSError(errno.EIO, "the written stream has no footer: it was cut short (full disk?)")


def _rerun_executable() -> str:
    cand = Path(sys.executable).parent / "rerun"
    if cand.is_file():
        return str(cand)
    found = shutil.which("rerun")
    if not found:
        raise InputError("--spawn", "rerun", None, "the rerun viewer executable was not found (pip install rerun-sdk)")
    return found


def _port_open(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.settimeout(0.2)
        return s.connect_ex(("127.0.0.1", port)) == 0


def spawn_viewer(port: int = 9876, timeout_s: float = 15.0) -> str:
    """Start a rerun viewer listening on 127.0.0.1 only (unless one already listens there); its gRPC URL."""
    if not _port_open(port):
        subprocess.Popen([_rerun_executable(), "--bind", "127.0.0.1", "--port", str(port)],
                         stdin=subprocess.DEVNULL, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL,
                         start_new_session=True)
        t_end = time.monotonic() + timeout_s
        while not _port_open(port):
            if time.monotonic() > t_end:
                raise InputError("--spawn", "viewer port", port, f"the rerun viewer did not open 127.0.0.1:{port} "
                                 f"within {timeout_s:g} s (is a display available? use --rrd FILE instead)")
            time.sleep(0.1)
    return f"rerun+http://127.0.0.1:{port}/proxy"


class CosimRecorder:
    """Streams a co-simulation to a ``.rrd`` file and/or a viewer on 127.0.0.1 (observer of run_cosim).

    rrd_path: file to write. While the run goes on the stream grows in ``FILE.incomplete.rrd`` (written by
    torquedrag from a pipe rerun encodes into, :class:`~torquedrag.viz.rrd_file.RrdFile`; flushed as it
    goes, readable at any time); :meth:`finish` (end of schedule, lock-up, FMU failure, SIGINT/SIGTERM)
    ends the stream, checks it reads back and renames it to ``FILE.rrd`` (fsync + rename). A write error
    (full disk) is an OutputError at the next flush and removes the part. A run killed outright leaves
    ``FILE.incomplete.rrd``: readable up to its last flush, marked incomplete by its name.
    spawn: start a local viewer (bound to 127.0.0.1) and stream to it. ``string_points``: most
    points drawn for the string in 3D. Scalars are batched and sent every ``flush_every`` rows.
    """

    wants_profiles = True

    def __init__(self, *, rrd_path: str | os.PathLike | None = None, spawn: bool = False,
                 application_id: str = "torquedrag_cosim", recording_id: str | None = None,
                 viewer_port: int = 9876, string_points: int = 400, flush_every: int = 50):
        if rrd_path is None and not spawn:
            raise InputError("CosimRecorder", "rrd_path", None, "give an .rrd path and/or spawn=True")
        self.rrd_path = Path(rrd_path) if rrd_path is not None else None
        self.spawn = bool(spawn)
        self._viewer_lost = False
        self.viewer_port = int(viewer_port)
        self.string_points = max(10, int(string_points))
        self.flush_every = max(1, int(flush_every))
        self.rec = rr.RecordingStream(application_id, recording_id=recording_id)
        self.rec.set_log_time_enabled(False)   # sim_time is the only timeline
        self.rec.set_log_tick_enabled(False)
        self._buf_t: list[float] = []
        self._buf: dict[str, list[float]] = {}
        self._limits: dict[str, float] = {}
        self._scale: dict[str, tuple[float, float]] = {}
        self._contact_max = 1.0
        self._info = None
        self._bp_args: dict = {}
        self._state: dict[str, str] = {}
        self._closed = False
        self._stream_path: Path | None = None
        self._file: RrdFile | None = None
        #: rename the finished stream to ``rrd_path`` (False: leave it checked as ``FILE.incomplete.rrd``
        #: for the caller to rename, as the recording process's host does)
        self.commit_on_finish = True

    # ----------------------------------------------------------------- observer interface
    def start(self, info) -> None:
        self._info = info
        # the well as drawn: computed by the host when it sends the info to a recording process
        well = getattr(info, "well", None) or well_geometry(info.scenario.axis)
        for fmu, par, entity, _, factor, _ in LIMITS:
            v = info.parameters.get(fmu, {}).get(par)
            if v is not None:
                self._limits[entity] = float(v) * factor
        env = getattr(info, "envelope", None) or {}
        self._contact_max = nice_ceil(1.1 * env.get("contact_force_N_per_m_max", 1000.0))
        load_max = env.get("axial_force_N_max")
        self._bp_args = dict(
                       show_line_pull_limit=_limit_relevant(self._limits.get("rig/line_pull_limit"), load_max),
                       show_torque_limit=_limit_relevant(self._limits.get("rig/top_drive_torque_limit"),
                                                         env.get("torque_Nm_max")),
                       contact_scale_N_per_m=self._contact_max,
                       well_points_m=well["view_points_m"])
        bp = blueprint(**self._bp_args)
        sinks = []
        viewer = rr.GrpcSink(spawn_viewer(self.viewer_port)) if self.spawn else None   # before any file exists
        if self.rrd_path is not None:
            make_folder(self.rrd_path, "--rrd")
            self._stream_path = incomplete_path(self.rrd_path)
            self._file = RrdFile(self.rec, self._stream_path, "--rrd")
            sinks.append(self._file.sink)
        if viewer is not None:
            sinks.append(viewer)
        try:
            self.rec.set_sinks(*sinks, default_blueprint=bp)
        except Exception:
            if self._file is not None:
                self._file.abort()
            raise
        rec = self.rec
        for name, (path, label, _, col) in SCALARS.items():
            if name in info.series_names:
                width = 1.0 if "command" in name else 2.0
                rec.log(path, rr.SeriesLines(names=label, colors=[_rgb(col)], widths=[width]), static=True)
        for _, _, entity, label, _, col in LIMITS:
            if entity in self._limits:
                rec.log(entity, rr.SeriesLines(names=label, colors=[_rgb(col)], widths=[1.0]), static=True)
        self._log_well(well)
        for key, (root, _, attr, factor, unit, col) in PROFILE_VIEWS.items():
            lo = min(0.0, env.get(f"{attr}_min", 0.0) * factor)
            hi = max(env.get(f"{attr}_max", 1.0) * factor, lo + 1e-9)
            self._set_scale(key, lo, hi, info.start_time_s)
        rec.log("state/schedule", rr.StateConfiguration(
            values=[s.label or f"step {i + 1}" for i, s in enumerate(info.spec.schedule)]), static=True)
        rec.log("state/rig", rr.StateConfiguration(values=["moving", "stopped", "stalled", "LOCK-UP", "FAILED"],
                                                   colors=[0x4CAF50FF, 0x9E9E9EFF, 0xFF9800FF, 0xE53935FF,
                                                           0x000000FF]), static=True)
        sc = info.scenario
        text = (f"co-simulation of '{sc.name}': {len(info.spec.schedule)} schedule steps, dt {info.spec.dt_s:g} s, "
                f"{info.start_time_s:g} .. {info.end_time_s:g} s")
        rec.set_time(TIMELINE, duration=info.start_time_s)
        rec.log(EVENTS, rr.TextLog(text, level=rr.TextLogLevel.INFO))
        self._flush()

    def step(self, t_s: float, values: Mapping[str, float]) -> None:
        self._buf_t.append(float(t_s))
        for name in values:
            if name in SCALARS:
                self._buf.setdefault(name, []).append(float(values[name]))
        self._rig_state(t_s, values)
        code = values.get("operation_code")
        if code is not None and self._state.get("motion") != code:
            self._state["motion"] = code
            self.rec.set_time(TIMELINE, duration=float(t_s))
            self.rec.log("state/string_motion", rr.StateChange(state=STRING_MOTION.get(int(code), str(code))))
        if len(self._buf_t) >= self.flush_every:
            self._flush_scalars()

    def profile(self, t_s: float, result) -> None:
        """Profiles along MD and the string in 3D at time ``t_s`` (a TDResult with profiles)."""
        p = result.profiles
        if p is None:
            return
        rec = self.rec
        rec.set_time(TIMELINE, duration=float(t_s))
        md = np.asarray(p.md_m)
        total = self._info.scenario.axis.total_md_m if self._info is not None else float(md[-1])
        for key, (root, title, attr, factor, unit, col) in PROFILE_VIEWS.items():
            v = np.asarray(getattr(p, attr)) * factor
            lo, hi = self._scale[key]
            if v.min() < lo - 1e-9 or v.max() > hi + 1e-9:
                self._set_scale(key, min(lo, float(v.min())), max(hi, float(v.max())), t_s)
                lo, hi = self._scale[key]
            x = (v - lo) / (hi - lo) * _BOX_W
            y = md / total * _BOX_H
            rec.log(f"{root}/curve", rr.LineStrips2D([np.column_stack([x, y])], colors=[_rgb(col)], radii=-2.0,
                                                     draw_order=10.0))
            yb = y[-1]
            rec.log(f"{root}/bit", rr.LineStrips2D([[[0.0, yb], [_BOX_W, yb]]], colors=[[44, 160, 44]], radii=-1.0,
                                                   labels=[f"bit {md[-1]:.0f} m"], show_labels=True, draw_order=5.0))
        # the string in the hole, coloured by contact force
        pos = np.asarray(p.position_m)
        stride = max(1, int(math.ceil(len(pos) / self.string_points)))
        idx = np.unique(np.r_[np.arange(0, len(pos), stride), len(pos) - 1])
        fc = np.asarray(p.contact_force_N_per_m)[idx]
        rec.log("well/string", rr.Points3D(pos[idx], colors=contact_colors(fc, self._contact_max), radii=-4.0))
        rec.log("well/bit", rr.Points3D(pos[-1:], colors=[[20, 20, 20]], radii=-6.0,
                                        labels=[f"bit {md[-1]:.1f} m MD"], show_labels=True))

    def event(self, t_s: float, level: str, text: str) -> None:
        self.rec.set_time(TIMELINE, duration=float(t_s))
        self.rec.log(EVENTS, rr.TextLog(text, level=_LEVELS.get(level, rr.TextLogLevel.INFO)))
        if level == "INFO" and text.startswith("schedule step"):
            k = int(text.split()[2].split("/")[0]) - 1
            s = self._info.spec.schedule[k] if self._info is not None else None
            self.rec.log("state/schedule", rr.StateChange(state=(s.label or f"step {k + 1}") if s else text))
        if level == "ERROR":
            self._set_state(t_s, "FAILED")
        elif "LOCK-UP" in text:
            self._set_state(t_s, "LOCK-UP")
        self._flush()

    def finish(self, result) -> None:
        self._flush_scalars()
        s = result.summary
        if self._info is not None and len(result.time_s) > 1:
            # the run is over: time axes over exactly what ran (a lock-up may have cut it short)
            self.rec.send_blueprint(blueprint(start_time_s=float(result.time_s[0]),
                                              end_time_s=float(result.time_s[-1]), **self._bp_args))
        self.rec.set_time(TIMELINE, duration=float(s["final_time_s"]) if len(result.time_s) else 0.0)
        self.rec.log(EVENTS, rr.TextLog(
            f"summary: {s['status']}, max hookload {s['max_hookload_N'] / 1e3:.1f} kN, max surface torque "
            f"{s['max_surface_torque_Nm'] / 1e3:.2f} kN.m, bit {s['bit_depth_start_m']:.2f} -> "
            f"{s['bit_depth_end_m']:.2f} m", level=rr.TextLogLevel.INFO))
        self.close(complete=True)

    def close(self, complete: bool = False) -> None:
        """Flush and close the sinks; with ``complete`` (the run ended: :meth:`finish`) rename the stream
        to ``rrd_path``, else leave it as ``FILE.incomplete.rrd``."""
        if self._closed:
            return
        self._flush_scalars()
        self._flush()
        self._closed = True
        if self._file is None:   # a viewer only
            try:
                self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
                self.rec.disconnect()
            except Exception:
                pass
            return
        tmp = self._stream_path
        try:
            self._file.finish(other_sinks=self.spawn)
        except OutputError:
            raise self._failure(self._file.failure) from None
        if not complete:
            import warnings

            warnings.warn(f"the recording was left incomplete as {tmp}", stacklevel=2)
            return
        try:
            _check_rrd(tmp)
            if self.commit_on_finish:
                commit(tmp, self.rrd_path)
        except OSError as e:
            tmp.unlink(missing_ok=True)
            raise self._failure(e.strerror or str(e)) from None

    # ----------------------------------------------------------------- internals
    def _failure(self, reason: str) -> OutputError:
        kept = "the previous file is kept" if self.rrd_path is not None and self.rrd_path.exists() else \
            "no file was written"
        return OutputError("--rrd", self.rrd_path if self.rrd_path is not None else "viewer",
                           f"cannot write it ({reason}); {kept}")

    def _flush(self) -> None:
        """Hand what was logged to the sinks (waits at most FLUSH_TIMEOUT_S); a failed file write (full
        disk, ...) becomes an OutputError and the partial stream is removed (no truncated recording is
        left behind)."""
        if self._closed:
            return
        try:
            self.rec.flush(timeout_sec=FLUSH_TIMEOUT_S)
            reason = None
        except Exception as e:   # rerun's errors (a flush that timed out, a failed viewer connection)
            reason = f"rerun: {e}"
            # a flush that timed out: rerun took nothing for FLUSH_TIMEOUT_S (a viewer that accepted the connection
            # and does not read holds up every sink, the file's too); each later flush would wait as long again,
            # so the recording fails now instead of crawling on at one flush every FLUSH_TIMEOUT_S
            timed_out = "timed out" in str(e).lower()
            if timed_out:
                reason = f"rerun: {e} within {FLUSH_TIMEOUT_S:g} s (a viewer that does not read?)"
            if self.spawn and self._file is not None and self._file.error is None and not timed_out:
                # the viewer's connection (closed or killed viewer): the file's pipe has no error, so the
                # recording goes on; the file is read back at the end
                if not self._viewer_lost:
                    self._viewer_lost = True
                    import warnings

                    warnings.warn(f"the viewer's stream failed ({e}); recording to the file goes on", stacklevel=2)
                reason = None
        if self._file is not None and self._file.error is not None:
            reason = _reason(self._file.error)
        if reason is None:
            return
        self._closed = True
        if self._file is not None:
            self._file.abort()
        raise self._failure(reason) from None

    def _flush_scalars(self) -> None:
        if not self._buf_t:
            return
        ts = np.array(self._buf_t)
        idx = [rr.TimeColumn(TIMELINE, duration=ts)]
        for name, vals in self._buf.items():
            path, _, factor, _ = SCALARS[name]
            self.rec.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=np.array(vals) * factor))
        for entity, value in self._limits.items():
            self.rec.send_columns(entity, indexes=idx, columns=rr.Scalars.columns(scalars=np.full(len(ts), value)))
        self._buf_t = []
        self._buf = {}
        self._flush()

    def _set_state(self, t_s: float, state: str) -> None:
        if self._state.get("rig") != state:
            self._state["rig"] = state
            self.rec.set_time(TIMELINE, duration=float(t_s))
            self.rec.log("state/rig", rr.StateChange(state=state))

    def _rig_state(self, t_s: float, values: Mapping[str, float]) -> None:
        if self._state.get("rig") in ("LOCK-UP", "FAILED"):
            return
        if values.get("drawworks_stalled", 0.0) or values.get("top_drive_stalled", 0.0):
            st = "stalled"
        elif abs(values.get("block_velocity_m_per_s", 0.0)) > 1e-3 or abs(values.get("rpm", 0.0)) > 0.5:
            st = "moving"
        else:
            st = "stopped"
        self._set_state(t_s, st)

    def _set_scale(self, key: str, lo: float, hi: float, t_s: float) -> None:
        """Nice value range of a profile view and its axes (re-logged when the range grows)."""
        root, title, attr, factor, unit, col = PROFILE_VIEWS[key]
        hi = max(hi, lo + PROFILE_MIN_SPAN.get(key, 1.0))
        span = nice_ceil(max(hi - lo, 1e-9) * 1.05)
        step = nice_ceil(span / 5)
        lo_n = math.floor(lo / step + 1e-9) * step if lo < 0 else 0.0
        hi_n = lo_n + math.ceil((hi - lo_n) * 1.05 / step - 1e-9) * step
        self._scale[key] = (lo_n, hi_n)
        rec = self.rec
        rec.set_time(TIMELINE, duration=float(t_s))
        total = self._info.scenario.axis.total_md_m if self._info is not None else 1.0
        grid, labels_pos, labels = [], [], []
        for v in _ticks(lo_n, hi_n):
            x = (v - lo_n) / (hi_n - lo_n) * _BOX_W
            grid.append([[x, 0.0], [x, _BOX_H]])
            labels_pos.append([x, -22.0])
            labels.append(f"{v:g}")
        for d in _ticks(0.0, total, 6):
            y = d / total * _BOX_H
            grid.append([[0.0, y], [_BOX_W, y]])
            labels_pos.append([-12.0, y])
            labels.append(f"{d:.0f} m")
        rec.log(f"{root}/axes/grid", rr.LineStrips2D(grid, colors=[[90, 90, 90]], radii=-0.5, draw_order=0.0))
        rec.log(f"{root}/axes/frame", rr.LineStrips2D(
            [[[0, 0], [_BOX_W, 0], [_BOX_W, _BOX_H], [0, _BOX_H], [0, 0]]], colors=[[200, 200, 200]], radii=-1.0,
            draw_order=1.0))
        rec.log(f"{root}/axes/ticks", rr.Points2D(labels_pos, labels=labels, show_labels=True, radii=-0.1,
                                                  colors=[[220, 220, 220]]))
        if lo_n < 0 < hi_n:
            x0 = -lo_n / (hi_n - lo_n) * _BOX_W
            rec.log(f"{root}/axes/zero", rr.LineStrips2D([[[x0, 0.0], [x0, _BOX_H]]], colors=[[230, 230, 230]],
                                                         radii=-1.0, draw_order=2.0))
        else:
            rec.log(f"{root}/axes/zero", rr.Clear(recursive=False))

    def _log_well(self, well: Mapping) -> None:
        """Static well trajectory (recording_data.well_geometry), rig marker and view coordinates."""
        xyz, marks = well["trajectory_m"], well["marks_md_m"]
        rec = self.rec
        rec.log("well", rr.ViewCoordinates.FRD, static=True)   # x north, y east, z down (TVD)
        rec.log("well/trajectory", rr.LineStrips3D([xyz], colors=[[160, 160, 160]], radii=-1.5), static=True)
        if len(marks):
            rec.log("well/md_marks", rr.Points3D(well["marks_m"], radii=-2.5,
                                                 colors=[[200, 200, 200]], labels=[f"{m:.0f} m" for m in marks],
                                                 show_labels=True), static=True)
        rec.log("well/rig", rr.Points3D([xyz[0]], radii=-6.0, colors=[[255, 255, 255]], labels=["rig (MD 0)"],
                                        show_labels=True), static=True)
