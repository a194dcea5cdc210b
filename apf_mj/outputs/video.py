"""EGL rendering of a run to H.264 (``video.mp4``), with trails and overlays; see docs/outputs.md.
"""

from __future__ import annotations

import math
import os
import re
import secrets
import time
from collections.abc import Callable
from pathlib import Path
from types import TracebackType

import imageio.v2 as imageio
import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

from apf_mj.io import OutputError
from apf_mj.outputs.record import RunRecord
from apf_mj.outputs.video_scan import ScanOverlay
from apf_mj.outputs.video_trails import (
    MAX_TRAIL_SEGMENTS,
    dashes,
    frame_rows,
    simplify_path,
    trail_indices,
)
from apf_mj.sim.scene import OBSTACLE_BOX
from apf_mj.sim.trace import TRACE_COLUMNS

__all__ = [
    "CAMERAS", "MAX_FPS", "MAX_TRAIL_SEGMENTS", "FrameRenderer", "check_video_request",
    "frame_rows", "parse_video_size", "render_video", "simplify_path", "temporary_sibling"
]

#: Camera names :func:`render_video` accepts (``--video-camera``).
CAMERAS: tuple[str, ...] = ("overview", "chase")

#: Highest frame rate :func:`check_video_request` accepts (``--video-fps``).
MAX_FPS: float = 120.0

# Overlay colours (RGBA) as they appear in the image, chosen to stand out on the checker floor.
_TRUE_RGBA = (0.05, 0.45, 1.0, 1.0)
_EST_RGBA = (0.9, 0.1, 0.8, 1.0)
_INFLUENCE_RGBA = (1.0, 0.5, 0.0, 1.0)
_GOAL_RGBA = (0.0, 0.75, 0.15, 1.0)
_SCAN_RGBA = (1.0, 0.9, 0.05, 1.0)  # the lidar's hits: on the red obstacles and the brown floor
_SCAN_RAY_RGBA = (0.75, 0.68, 0.2, 1.0)  # its rays, muted

_RING_SEGMENTS = 36  # of the circles the overview's framing samples
_RING_SAGITTA_PX = 0.5  # drawn circles: segments enough to stay within half a pixel of round
_TRAIL_Z_M = 0.004  # above the floor and the goal disc
_EST_Z_M = 0.005  # the estimate's dashes over the true path
_RING_Z_M = 0.003
_OVERVIEW_ELEVATION_DEG = -62.0
_OVERVIEW_AZIMUTH_DEG = 90.0  # looking along +y: x to the right, y up the image
_CHASE_ELEVATION_DEG = -28.0
_CHASE_DISTANCE_M = 0.75
_CHASE_LOOKAHEAD_M = 0.12
_CHASE_HEADING_TAU_S = 0.6  # low-pass of the chase camera's azimuth, so spins do not whip it
_ROBOT_TOP_M = 0.1
_MIN_HALF_EXTENT_M = 0.3
_CRF = 22  # x264 constant rate factor: visually clean, ~1-3 Mbit/s at 720p for these scenes

_COL = {name: i for i, name in enumerate(TRACE_COLUMNS)}
_SIZE_RE = re.compile(r"^\s*(\d+)\s*[xX]\s*(\d+)\s*$")


def parse_video_size(text: str) -> tuple[int, int]:
    """``"1280x720"`` as ``(1280, 720)``; raise :class:`OutputError` about ``video_size`` if
    not."""
    match = _SIZE_RE.match(text)
    if match is None:
        raise OutputError.about("video_size", "expected WIDTHxHEIGHT such as 1280x720, got "
                                "{got!r}", got=text)
    return int(match.group(1)), int(match.group(2))


def check_video_request(model: mujoco.MjModel, width: int, height: int, fps: float) -> None:
    """Raise :class:`OutputError` (one clear message, about ``video_size`` or ``video_fps``)
    unless the video can be rendered.

    The size must be positive and even (yuv420p halves the chroma planes) and fit the model's
    offscreen buffer (``<visual><global offwidth offheight>``); ``fps`` must be in
    (0, :data:`MAX_FPS`]. Called by the CLI before it simulates.
    """
    max_w, max_h = int(model.vis.global_.offwidth), int(model.vis.global_.offheight)
    got = f"{width}x{height}"
    if width <= 0 or height <= 0:
        raise OutputError.about("video_size", "expected a positive WIDTHxHEIGHT, got {got}",
                                got=got)
    if width > max_w or height > max_h:
        raise OutputError.about(
            "video_size", "expected at most {most} (the model's offscreen buffer), got {got}",
            most=f"{max_w}x{max_h}", got=got,
        )
    if width % 2 or height % 2:
        raise OutputError.about(
            "video_size", "expected an even width and height (H.264 yuv420p), got {got}", got=got
        )
    if not (isinstance(fps, (int, float)) and math.isfinite(fps) and 0 < fps <= MAX_FPS):
        raise OutputError.about("video_fps", "expected a frame rate in (0, {most:g}], got {got}",
                                most=MAX_FPS, got=fps)


def temporary_sibling(target: Path) -> Path:
    """A hidden, unused name next to ``target`` with its suffix, for a write-then-rename.

    The file is not created, so whoever writes it (ffmpeg, Pillow) creates it with the usual
    permissions; the random part keeps concurrent writers apart.
    """
    return target.with_name(f".{target.stem}.{os.getpid()}-{secrets.token_hex(4)}{target.suffix}")


def _geom_height(model: mujoco.MjModel, geom: int) -> float:
    """Full height of an obstacle's geom: a cylinder's size is (radius, half height), a box's
    (half x, half y, half height)."""
    box = int(model.geom_type[geom]) == int(mujoco.mjtGeom.mjGEOM_BOX)
    return float(2.0 * model.geom_size[geom, 2 if box else 1])


def _format_text(name: str, t_s: float, mode: str, v_mps: float, omega_radps: float) -> str:
    return f"{name}   t {t_s:.2f} s   {mode}\nv {v_mps:+.3f} m/s   omega {omega_radps:+.2f} rad/s"


class FrameRenderer:
    """Renders frames of a :class:`RunRecord`, one trace row at a time, with the overlays.

    Holds one :class:`mujoco.Renderer` and one :class:`mujoco.MjData` for its lifetime; use it
    as a context manager (or call :meth:`close`). The array :meth:`render` returns is reused by
    the next call: copy it to keep it.
    """

    def __init__(
        self,
        record: RunRecord,
        *,
        width: int,
        height: int,
        camera: str = "overview",
        trails: bool = True,
        text: bool = True,
        scans: bool = True,
    ) -> None:
        if camera not in CAMERAS:
            raise ValueError(f"camera: expected one of {', '.join(CAMERAS)}, got {camera!r}")
        trace = record.trace
        if trace.qpos is None or len(trace) == 0:
            raise ValueError("the record's trace has no qpos rows to replay")
        self.record = record
        self.width, self.height = int(width), int(height)
        self.camera_name = camera
        self.trails = trails
        self.text = text
        model = record.world.model
        self._model = model
        self._data = mujoco.MjData(model)
        self._data.qpos[:] = trace.qpos[0]
        if model.nmocap and trace.mocap_pos is not None:
            self._data.mocap_pos[:] = trace.mocap_pos[0]
        mujoco.mj_forward(model, self._data)  # every derived quantity once, lights included
        self._needs_com = bool(np.any(model.light_mode != 0) or np.any(model.cam_mode != 0))
        self._row: int | None = None
        self._renderer = mujoco.Renderer(model, self.height, self.width)
        self._out = np.empty((self.height, self.width, 3), dtype=np.uint8)

        d = trace.data
        self._true_xyz = np.column_stack(
            [d[:, _COL["x_m"]], d[:, _COL["y_m"]], np.full(len(d), _TRAIL_Z_M)]
        )
        self._est_xyz = np.column_stack(
            [d[:, _COL["est_x_m"]], d[:, _COL["est_y_m"]], np.full(len(d), _TRAIL_Z_M)]
        )
        self._arc_m = np.concatenate(
            [[0.0], np.cumsum(np.hypot(*np.diff(self._est_xyz[:, :2], axis=0).T))]
        )
        self._obstacle_xy = record.obstacle_xy  # (ticks, N, 2)
        self._influence = np.asarray(record.influence_radius_m, dtype=float)
        world = record.world
        kinds = np.asarray(world.obstacle_kind)
        #: static boxes (a scenario's boxes and walls): their outlines, which do not move
        self._boxes = {i: world.obstacle_footprint(i) for i in range(len(world.obstacle_xy))
                       if i < len(kinds) and kinds[i] == OBSTACLE_BOX}
        self._box_margin = record.influence_margin_m
        angles = np.linspace(0.0, 2.0 * math.pi, _RING_SEGMENTS + 1)
        self._ring = np.column_stack([np.cos(angles), np.sin(angles)])
        scale = self.height / 720.0
        self._trail_px = max(2.0, 3.5 * scale)
        self._ring_px = max(1.5, 2.5 * scale)
        self._mat = np.eye(3).ravel()
        # MuJoCo draws unlit lines once more in the additive pass of each shadow-casting light
        shadow = self._renderer.scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW]
        passes = 1 + (int(np.sum(model.light_castshadow & model.light_active)) if shadow else 0)
        self._colours = {
            name: np.array([*np.asarray(rgba[:3]) / passes, rgba[3]], dtype=np.float32)
            for name, rgba in (
                ("true", _TRUE_RGBA),
                ("est", _EST_RGBA),
                ("influence", _INFLUENCE_RGBA),
                ("goal", _GOAL_RGBA),
                ("scan", _SCAN_RGBA),
                ("scan_ray", _SCAN_RAY_RGBA),
            )
        }
        self._zero = np.zeros(3)

        self._camera = mujoco.MjvCamera()
        self._camera.type = mujoco.mjtCamera.mjCAMERA_FREE
        points = self._scene_points()
        if camera == "overview":
            self._fit_overview(points)
        else:
            self._chase_azimuth = self._smoothed_heading_deg()
        # trails: about a pixel of tolerance at the overview's scale, dashes of ~1/70 of the view
        fovy = math.radians(float(model.vis.global_.fovy))
        distance = self._camera.distance if camera == "overview" else _CHASE_DISTANCE_M
        # pixels per metre at the look-at point, and a third more for the near side of the view
        self._px_per_m = 1.3 * self.height / (2.0 * distance * math.tan(fovy / 2.0))
        self._rings: dict[int, np.ndarray] = {}
        span = float(np.ptp(points[:, :2], axis=0).max())
        self._true_rows = trail_indices(self._true_xyz[:, :2], max(span / 1500.0, 5e-4))
        starts, ends, self._dash_end_m = dashes(self._est_xyz[:, :2], max(span / 70.0, 0.005))
        z = np.full((len(starts), 1), _EST_Z_M)
        self._dash_from = np.hstack([starts, z])
        self._dash_to = np.hstack([ends, z])
        # each box's influence outline (its rectangle grown by the influence distance)
        self._box_lines: list[tuple[np.ndarray, np.ndarray]] = []
        for i, fp in self._boxes.items():
            margin = float(self._box_margin[i]) if i < len(self._box_margin) else 0.0
            if margin > 0:
                arc = self._unit_ring(margin)
                pts = np.array(fp.outline(margin, max(2, (len(arc) - 1) // 4)))
                pts = np.column_stack([pts, np.full(len(pts), _RING_Z_M)])
                self._box_lines.append((pts[:-1], pts[1:]))
        # with a lidar (and ``scans``): the latest scan's hits (dashes of ~5 px along the beams)
        # and a fan of its rays at the sensor's height, from the true pose at the scan's time
        site = world.handles.lidar_site
        z = float(self._data.site_xpos[site, 2]) if site >= 0 else _TRAIL_Z_M
        clear = world.handles.footprint_radius_m + abs(world.handles.footprint_offset_m) + 0.01
        self._scan = (ScanOverlay(trace, z, 5.0 / self._px_per_m, clear)
                      if scans and trace.scans else None)
        self._scan_px = max(2.5, 5.0 * scale)

        self._font: ImageFont.ImageFont | ImageFont.FreeTypeFont | None = None
        if text:
            self._font = ImageFont.load_default(size=max(9, round(self.height * 0.032)))
            probe = ImageDraw.Draw(Image.new("RGB", (1, 1)))
            widest = _format_text(record.name, 9999.99, "open_loop", -8.888, -88.88)
            box = probe.multiline_textbbox((0, 0), widest, font=self._font, spacing=2)
            pad = max(3, round(self.height * 0.012))
            self._text_pad = pad
            self._text_w = min(self.width, box[2] + 2 * pad)
            self._text_h = min(self.height, box[3] + 2 * pad)

    # --- public ---------------------------------------------------------------------------

    @property
    def rows(self) -> int:
        """Rows of the trace."""
        return len(self.record.trace)

    def camera(self, row: int) -> mujoco.MjvCamera:
        """A copy of the camera the frame of trace row ``row`` is seen from."""
        if self.camera_name == "chase":
            self._aim_chase(row)
        cam = mujoco.MjvCamera()
        for name in ("type", "lookat", "distance", "azimuth", "elevation"):
            setattr(cam, name, getattr(self._camera, name))
        return cam

    def frame_rows(self, fps: float, speed: float = 1.0) -> np.ndarray:
        """Trace rows of the frames of a video at ``fps``, ``speed`` times real time."""
        return frame_rows(self.record.trace.data[:, _COL["t_s"]], fps, speed)

    def render(self, row: int) -> np.ndarray:
        """The frame of trace row ``row`` (height, width, 3) uint8; reused by the next call."""
        self._set_state(row)
        renderer = self._renderer
        if self.camera_name == "chase":
            self._aim_chase(row)
        renderer.update_scene(self._data, self._camera)
        self._add_overlays(renderer.scene, row)
        frame = renderer.render(out=self._out)
        if self._font is not None:
            self._draw_text(frame, row)
        return frame

    def close(self) -> None:
        """Release the renderer's GL context."""
        self._renderer.close()

    def __enter__(self) -> FrameRenderer:
        return self

    def __exit__(
        self,
        exc_type: type[BaseException] | None,
        exc: BaseException | None,
        tb: TracebackType | None,
    ) -> None:
        self.close()

    # --- state ----------------------------------------------------------------------------

    def _set_state(self, row: int) -> None:
        if row == self._row:
            return
        model, data, trace = self._model, self._data, self.record.trace
        data.qpos[:] = trace.qpos[row]
        if model.nmocap and trace.mocap_pos is not None:
            data.mocap_pos[:] = trace.mocap_pos[row]
        mujoco.mj_kinematics(model, data)
        if self._needs_com:
            mujoco.mj_comPos(model, data)
        mujoco.mj_camlight(model, data)
        self._row = row

    # --- cameras --------------------------------------------------------------------------

    def _fit_overview(self, points: np.ndarray) -> None:
        """A fixed camera that holds the whole scenario, centred, as close as it can be.

        For a fixed orientation, a point lies in the view iff four linear inequalities in the
        camera position hold; the left/right pair involves only the position along the image's
        right and forward axes, the top/bottom pair only along up and forward, so the closest
        position has a closed form (both pairs tight, the farther of the two forward offsets).
        """
        az = math.radians(_OVERVIEW_AZIMUTH_DEG)
        el = math.radians(_OVERVIEW_ELEVATION_DEG)
        fwd = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
        up = np.array([-math.sin(el) * math.cos(az), -math.sin(el) * math.sin(az), math.cos(el)])
        right = np.cross(fwd, up)
        fovy = math.radians(float(self._model.vis.global_.fovy))
        ty = math.tan(fovy / 2.0) * 0.94  # 3% margin each side
        tx = ty * self.width / self.height
        pr, pu, pf = points @ right, points @ up, points @ fwd
        a, b = np.max(pr - tx * pf), np.max(-pr - tx * pf)
        c, d = np.max(pu - ty * pf), np.max(-pu - ty * pf)
        r, f_h = (a - b) / 2.0, -(a + b) / (2.0 * tx)
        u, f_v = (c - d) / 2.0, -(c + d) / (2.0 * ty)
        position = r * right + u * up + min(f_h, f_v) * fwd
        distance = -position[2] / fwd[2]  # to where the view axis meets the floor
        cam = self._camera
        cam.lookat[:] = position + distance * fwd
        cam.distance = distance
        cam.azimuth = _OVERVIEW_AZIMUTH_DEG
        cam.elevation = _OVERVIEW_ELEVATION_DEG

    def _scene_points(self) -> np.ndarray:
        """Points the overview must hold: paths, circles, obstacle tops, with a margin."""
        rec, h = self.record, self.record.world.handles
        foot = h.footprint_radius_m + 0.01
        xy = [self._true_xyz[:, :2], self._est_xyz[:, :2]]
        ring = self._ring
        if rec.goal_xy is not None:
            xy.append(np.asarray(rec.goal_xy) + ring * ((rec.goal_tolerance_m or 0.0) + 0.03))
        obstacle_xy = self._obstacle_xy.reshape(-1, 2)
        for i, radius in enumerate(self._influence):
            if i in self._boxes:
                continue
            centres = np.unique(self._obstacle_xy[:, i, :], axis=0)
            for centre in centres[:: max(1, len(centres) // 16)]:
                xy.append(centre + ring * (radius + 0.03))
        box_corners = [np.array(fp.outline()) for fp in self._boxes.values()]
        for i, fp in self._boxes.items():
            margin = float(self._box_margin[i]) if i < len(self._box_margin) else 0.0
            xy.append(np.array(fp.outline(margin + 0.03, 4)))
        # the robot's footprint around its path
        path = np.concatenate(xy[:2])
        flat = np.concatenate([path - foot, path + foot, *xy[2:]])
        lo, hi = flat.min(axis=0), flat.max(axis=0)
        centre = (lo + hi) / 2.0
        half = np.maximum((hi - lo) / 2.0, _MIN_HALF_EXTENT_M)
        lo, hi = centre - half, centre + half
        corners = np.array([[lo[0], lo[1]], [hi[0], lo[1]], [lo[0], hi[1]], [hi[0], hi[1]]])
        ground = np.column_stack([np.concatenate([flat, corners]), np.zeros(len(flat) + 4)])
        tops = [np.column_stack([corners, np.full(4, _ROBOT_TOP_M)])]
        heights = [_geom_height(self._model, g) for g in rec.world.obstacle_geoms]
        if heights:
            n = len(heights)
            per_tick = np.column_stack(
                [obstacle_xy, np.tile(np.asarray(heights), len(obstacle_xy) // n)]
            )
            tops.append(np.unique(per_tick, axis=0))
        for (i, _), corners in zip(self._boxes.items(), box_corners, strict=True):
            tops.append(np.column_stack([corners, np.full(len(corners), heights[i])]))
        return np.concatenate([ground, *tops])

    def _smoothed_heading_deg(self) -> np.ndarray:
        """Per row, the robot's heading low-passed (degrees), for the chase camera's azimuth."""
        d = self.record.trace.data
        heading = np.unwrap(d[:, _COL["heading_rad"]])
        t = d[:, _COL["t_s"]]
        out = np.empty_like(heading)
        value = heading[0]
        for i in range(len(heading)):
            dt = t[i] - t[i - 1] if i else 0.0
            value += (heading[i] - value) * (dt / (_CHASE_HEADING_TAU_S + dt))
            out[i] = value
        return np.degrees(out)

    def _aim_chase(self, row: int) -> None:
        cam = self._camera
        az = self._chase_azimuth[row]
        x, y = self._true_xyz[row, 0], self._true_xyz[row, 1]
        rad = math.radians(az)
        cam.lookat[:] = (
            x + _CHASE_LOOKAHEAD_M * math.cos(rad),
            y + _CHASE_LOOKAHEAD_M * math.sin(rad),
            0.05,
        )
        cam.distance = _CHASE_DISTANCE_M
        cam.azimuth = az
        cam.elevation = _CHASE_ELEVATION_DEG

    # --- overlays -------------------------------------------------------------------------

    def _add_overlays(self, scene: mujoco.MjvScene, row: int) -> None:
        rec = self.record
        if rec.goal_xy is not None and rec.goal_tolerance_m:
            self._add_ring(scene, rec.goal_xy, rec.goal_tolerance_m, self._colours["goal"])
        if len(self._influence):
            for i, (centre, radius) in enumerate(
                zip(self._obstacle_xy[row], self._influence, strict=True)
            ):
                if radius > 0 and i not in self._boxes:
                    self._add_ring(scene, centre, float(radius), self._colours["influence"])
        for starts, ends in self._box_lines:
            self._add_lines(scene, starts, ends, self._colours["influence"], self._ring_px)
        if self._scan is not None:
            starts, ends, ray_from, ray_to = self._scan.segments(row)
            self._add_lines(scene, ray_from, ray_to, self._colours["scan_ray"], 1.0)
            self._add_lines(scene, starts, ends, self._colours["scan"], self._scan_px)
        if self.trails and row > 0:
            rows = self._true_rows[: np.searchsorted(self._true_rows, row, side="right")]
            if rows[-1] != row:
                rows = np.append(rows, row)
            pts = self._true_xyz[rows]
            self._add_lines(scene, pts[:-1], pts[1:], self._colours["true"], self._trail_px)
            n = int(np.searchsorted(self._dash_end_m, self._arc_m[row], side="right"))
            self._add_lines(
                scene,
                self._dash_from[:n],
                self._dash_to[:n],
                self._colours["est"],
                self._trail_px,
            )

    def _add_ring(
        self,
        scene: mujoco.MjvScene,
        centre: np.ndarray | tuple[float, float],
        radius: float,
        rgba: np.ndarray,
    ) -> None:
        ring = self._unit_ring(radius)
        pts = np.column_stack([np.asarray(centre) + radius * ring, np.full(len(ring), _RING_Z_M)])
        self._add_lines(scene, pts[:-1], pts[1:], rgba, self._ring_px)

    def _unit_ring(self, radius_m: float) -> np.ndarray:
        """A closed unit circle with as few segments as a circle of ``radius_m`` needs here."""
        r_px = max(radius_m * self._px_per_m, 1.0)
        n = math.ceil(math.pi / math.acos(max(1.0 - _RING_SAGITTA_PX / r_px, -1.0)))
        n = min(max(n, 12), 72)
        ring = self._rings.get(n)
        if ring is None:
            angles = np.linspace(0.0, 2.0 * math.pi, n + 1)
            ring = self._rings[n] = np.column_stack([np.cos(angles), np.sin(angles)])
        return ring

    def _add_lines(
        self,
        scene: mujoco.MjvScene,
        starts: np.ndarray,
        ends: np.ndarray,
        rgba: np.ndarray,
        width_px: float,
    ) -> None:
        """Line segments ``starts[i]``-``ends[i]``, as far as the scene has room."""
        line = mujoco.mjtGeom.mjGEOM_LINE
        decor = mujoco.mjtCatBit.mjCAT_DECOR
        init, connect = mujoco.mjv_initGeom, mujoco.mjv_connector
        zero, mat = self._zero, self._mat
        count = min(len(starts), scene.maxgeom - scene.ngeom)
        for a, b in zip(starts[:count], ends[:count], strict=True):
            geom = scene.geoms[scene.ngeom]
            init(geom, line, zero, zero, mat, rgba)
            connect(geom, line, width_px, a, b)
            geom.category = decor
            scene.ngeom += 1

    # --- text -----------------------------------------------------------------------------

    def _text_lines(self, row: int) -> str:
        d = self.record.trace.data[row]
        code = d[_COL["mode"]]
        modes = self.record.trace.modes
        mode = modes[int(code)] if math.isfinite(code) and 0 <= code < len(modes) else "?"
        return _format_text(
            self.record.name,
            d[_COL["t_s"]],
            mode,
            d[_COL["v_cmd_mps"]],
            d[_COL["omega_cmd_radps"]],
        )

    def _draw_text(self, frame: np.ndarray, row: int) -> None:
        """The text box, drawn on a crop of the corner only (cheap at any frame size)."""
        h, w, pad = self._text_h, self._text_w, self._text_pad
        corner = frame[:h, :w]
        corner //= 3  # darken what is behind the text
        image = Image.fromarray(corner)
        ImageDraw.Draw(image).multiline_text(
            (pad, pad), self._text_lines(row), fill=(255, 255, 255), font=self._font, spacing=2
        )
        corner[:] = np.asarray(image)


def render_video(
    path: str | os.PathLike[str],
    record: RunRecord,
    *,
    width: int = 1280,
    height: int = 720,
    fps: float = 30,
    camera: str = "overview",
    trails: bool = True,
    progress: Callable[[int, int], None] | None = None,
) -> dict:
    """Write the video of ``record`` to ``path`` (mp4, H.264 yuv420p) and describe it.

    One frame per ``1/fps`` s of simulated time, each showing the trace row nearest its time
    (``floor(duration * fps) + 1`` frames). ``camera`` is ``"overview"`` (fixed, framing the
    whole scenario) or ``"chase"`` (behind and above the robot). ``progress(done, total)`` is
    called after each frame. The file is written under a temporary name and renamed when
    complete. Returns ``{"frames", "fps", "width", "height", "seconds", "camera",
    "wall_time_s"}``, ``seconds`` being the video's length. Validate the request first with
    :func:`check_video_request` (raises :class:`OutputError`).
    """
    check_video_request(record.world.model, width, height, fps)
    target = Path(path)
    start = time.perf_counter()
    tmp = temporary_sibling(target)
    try:
        with FrameRenderer(
            record, width=width, height=height, camera=camera, trails=trails
        ) as frames:
            rows = frames.frame_rows(fps)
            total = len(rows)
            writer = imageio.get_writer(
                tmp,
                format="FFMPEG",
                mode="I",
                fps=fps,
                codec="libx264",
                pixelformat="yuv420p",
                quality=None,
                macro_block_size=2,  # any even size; yuv420p needs no more
                ffmpeg_log_level="error",
                output_params=["-preset", "veryfast", "-crf", str(_CRF), "-movflags", "+faststart"],
            )
            try:
                for done, row in enumerate(rows, start=1):
                    writer.append_data(frames.render(int(row)))
                    if progress is not None:
                        progress(done, total)
            finally:
                writer.close()
        os.replace(tmp, target)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise
    return {
        "frames": total,
        "fps": fps,
        "width": width,
        "height": height,
        "seconds": total / fps,
        "camera": camera,
        "wall_time_s": time.perf_counter() - start,
    }
