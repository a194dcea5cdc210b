"""``apf_robust``: a potential field with the literature's fixes for the known failures of the
papers' laws, each switchable (``docs/laws.md``, "The robust field", has the forms and
sources).

- ``bounded_attraction``: Khatib's quadratic-then-conic attraction (1986), so a far goal does not
  swamp the repulsion.
- ``footprint_distances``: obstacle distances from the robot's footprint, not a point: its
  circle, or (``footprint``) its rectangle turned along the attraction.
- ``goal_safe_repulsion``: Ge and Cui's repulsion (2000), which vanishes at the goal (GNRON).
- ``guide = "wavefront"``: with a known map the attraction follows a numerical navigation
  function (Barraquand, Langlois and Latombe, 1992), which has no local minima; ``escape``: a
  vortex turns repulsion that opposes the attraction sideways (a tie-break for symmetric
  cases), and a progress monitor switches to a full vortex when progress stalls.
- ``predict_movers``: a moving obstacle repels from where it will be at the closest approach
  (Ge and Cui's dynamic potential in spirit); ``slow_near_obstacles``: speed falls as clearance
  shrinks.
- ``shield_s``: a command that would bring the footprint too near an obstacle a moment ahead
  gives way to a turn in place, straight on or a slow back-up; ``blind_memory_s``: hits behind a
  partial lidar's view keep repelling for a while.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass

from apf_mj.control.controllers.stop import EVENT_GOAL_REACHED, GoalStop
from apf_mj.control.fields import KHATIB, ObstacleArrays, khatib_distance, obstacle_sum
from apf_mj.control.interface import Command, Controller, Observation, RobotInfo, Task
from apf_mj.control.keys import key
from apf_mj.control.navfield import GridFrame, NavigationField, grid_frame
from apf_mj.control.perception import ScanMemory, thin_points
from apf_mj.control.tracker import ScanTracker

__all__ = ["ApfRobustParams", "ApfRobustController", "GUIDES", "FOOTPRINTS",
           "EVENT_GOAL_REACHED"]

#: Accepted values of ``guide``.
GUIDES: tuple[str, ...] = ("wavefront", "direct")
#: Accepted values of ``footprint``.
FOOTPRINTS: tuple[str, ...] = ("auto", "circle", "rectangle")
#: ``footprint = "auto"`` takes the rectangle where the footprint's centre is at most this many
#: footprint radii from the axle.
AUTO_RECTANGLE_OFFSET_RADII = 0.1
EVENT_STALL = "stall detected"
EVENT_ESCAPE_ENDED = "escape ended"
_TAU = 2.0 * math.pi
#: A heading error beyond this (rad) is behind the robot: the turn keeps its direction.
_BEHIND = 0.75 * math.pi


@dataclass(frozen=True)
class ApfRobustParams:
    """``[controller]`` keys when ``kind = "apf_robust"``; lengths left unset scale with the
    robot's footprint radius and speeds with its top speed, so one set fits both robots."""

    guide: str = key("wavefront", "What the attraction points along: \"wavefront\" (with a "
                     "known map, the descent of a navigation function over the static "
                     "obstacles) or \"direct\" (straight at the target).", choices=GUIDES)
    bounded_attraction: bool = key(True, "Attraction grows with distance only up to "
                                   "conic_distance_m, then stays constant (Khatib).")
    footprint_distances: bool = key(True, "Measure obstacle distances from the footprint "
                                    "(its circle or rectangle: footprint) rather than from "
                                    "the robot's origin.")
    footprint: str = key("auto", "The footprint outline the distances are measured from, "
                         "with footprint_distances: \"circle\" (round the whole robot), "
                         "\"rectangle\" (the robot's outline, turned along the attraction: a "
                         "gap the circle would call blocked may be passable, and the wavefront "
                         "grows the obstacles by its half width only) or \"auto\" (the "
                         "rectangle for a robot that turns about its footprint's centre, within "
                         "a tenth of the footprint radius, and whose model gives it, the circle "
                         "otherwise).",
                         choices=FOOTPRINTS)
    goal_safe_repulsion: bool = key(True, "Scale repulsion by (goal distance / influence)^n, "
                                    "saturated at 1, and add its goal-ward term (Ge and Cui).")
    escape: bool = key(True, "Vortex tie-break where repulsion opposes the attraction, and a "
                       "progress monitor that switches on a full vortex when stalled.")
    predict_movers: bool = key(True, "Repel moving obstacles from where they will be at the "
                               "closest approach (within prediction_s).")
    slow_near_obstacles: bool = key(True, "Scale the speed down as the clearance falls "
                                    "below slow_clearance_m.")
    k_att: float = key(1.0, "Attractive gain.", gt=0)
    k_rep: float = key(0.5, "Repulsive gain (in units of k_att times m^3).", gt=0)
    goal_power: float = key(2.0, "Ge and Cui's exponent n of the goal distance.", gt=0)
    influence_m: float | None = key(None, "Obstacles farther than this exert no repulsion "
                                    "(unset: 0.6 footprint radius, at least 0.1 m).", gt=0)
    conic_distance_m: float | None = key(None, "Beyond this distance the attraction stops "
                                         "growing (unset: 2 footprint radii).", gt=0)
    lookahead_m: float | None = key(None, "How far ahead along the wavefront's descent the "
                                    "attraction points (unset: 1.5 footprint radii).", gt=0)
    path_clearance_m: float | None = key(None, "Clearance the wavefront prefers to keep from "
                                         "obstacles (unset: 1 footprint radius).", gt=0)
    grid_cell_m: float | None = key(None, "Cell size of the wavefront's grid (unset: a third "
                                    "of the footprint radius, within 0.02-0.15 m).", gt=0)
    max_speed_mps: float | None = key(None, "Top commanded speed (unset: 0.9 of the robot's "
                                      "top speed).", gt=0)
    max_yaw_rate_radps: float | None = key(None, "Top commanded yaw rate (unset: 0.4 of the "
                                           "robot's spin rate).", gt=0)
    heading_gain_per_s: float = key(2.5, "Yaw rate per radian of heading error.", gt=0)
    slow_clearance_m: float | None = key(None, "Full speed above this clearance (unset: 1 "
                                         "footprint radius).", gt=0)
    min_speed_fraction: float = key(0.25, "Speed fraction kept at zero clearance (and the "
                                    "speed of the shield's back-up).", ge=0, le=1)
    accel_time_s: float = key(2.0, "Time from rest to top speed: the commanded speed rises at "
                              "most max_speed / accel_time_s per second (wheels that slip less "
                              "on a slippery floor); it falls as fast as needed.", gt=0)
    lateral_accel_mps2: float | None = key(None, "Largest centripetal acceleration v omega "
                                           "in a turn (unset: half the top speed per "
                                           "second).", gt=0)
    approach_time_s: float = key(1.5, "Near the target the speed is at most distance / "
                                 "approach_time_s.", gt=0)
    prediction_s: float = key(3.0, "Longest look ahead for a moving obstacle.", ge=0)
    brake_decel_mps2: float | None = key(None, "Deceleration of Ge and Cui's braking distance "
                                         "v^2 / 2a, by which a mover closing in at v repels "
                                         "earlier (unset: top speed per second).", gt=0)
    stop_fraction: float = key(0.5, "Stop once the estimated goal distance is below "
                               "stop_fraction * goal.tolerance_m.", gt=0, le=1)
    stall_window_s: float = key(4.0, "Window over which progress is measured.", gt=0)
    stall_progress_fraction: float = key(0.1, "Progress below this fraction of what the "
                                         "speed limit allows over the window is a stall.",
                                         gt=0, le=1)
    escape_time_s: float = key(6.0, "How long a full-vortex escape lasts.", gt=0)
    track_movers: bool = key(True, "With a sensed map: tell moving obstacles apart in the scans "
                             "(clusters that move) and treat them as movers, predicted.")
    memory_s: float = key(20.0, "With a sensed map and the wavefront guide: scan hits are "
                          "remembered this long (a cell each) and the plan is made over them.",
                          gt=0)
    replan_s: float = key(1.0, "With a sensed map: the plan is remade at most this often, when "
                          "the remembered hits have changed.", gt=0)
    smooth_omega: bool = key(False, "Low-pass the commanded yaw rate (first order, time "
                             "constant omega_smoothing_s): less chatter, but a lag that makes "
                             "the robot weave and slows it on BARN's held-out worlds, hence "
                             "off by default (docs/laws.md).")
    omega_smoothing_s: float | None = key(None, "Time constant of smooth_omega's low-pass "
                                          "(unset: the scan period as measured with a sensed "
                                          "map, none with a known map).", gt=0)
    shield_s: float = key(0.2, "The safety shield's look ahead: a command that would bring the "
                          "footprint (the circle, or the rectangle along the heading) within "
                          "shield_clearance_m of the static map or the scan points this long "
                          "ahead, and nearer than now, gives way to the first that does not of: "
                          "a turn in place at its rate, straight on at its speed, a turn in "
                          "place either way (at least half the top yaw rate), a slow back-up; "
                          "else a stop. Movers are left to their prediction. 0: no shield.",
                          ge=0)
    shield_clearance_m: float | None = key(None, "The clearance the shield keeps (unset: a "
                                           "tenth of the footprint radius; at most half "
                                           "influence_m, the farthest the potential tells).",
                                           gt=0)
    blind_memory_s: float = key(3.0, "With a sensed map: hits are remembered this long where "
                                "the lidar cannot see them (behind a field of view short of "
                                "a turn, or nearer than its least range), and repel as if in "
                                "view; 0: what is out of view repels no more.", ge=0)
    sensed_spacing_m: float = key(0.05, "With a sensed map, scan hits thinned to at least "
                                  "this far apart become point obstacles.", ge=0, le=1)

    def for_robot(self, robot: RobotInfo) -> ApfRobustParams:
        """These keys with each one left unset resolved for ``robot`` (a
        :class:`~apf_mj.control.interface.RobotInfo`), as :meth:`ApfRobustController.reset`
        takes them; ``omega_smoothing_s``, measured during the run, stays unset."""
        r = robot.footprint_radius_m
        v = robot.max_speed_mps
        return dataclasses.replace(
            self,
            influence_m=self.influence_m or max(0.1, 0.6 * r),
            conic_distance_m=self.conic_distance_m or 2.0 * r,
            lookahead_m=self.lookahead_m or 1.5 * r,
            path_clearance_m=self.path_clearance_m or r,
            grid_cell_m=self.grid_cell_m or min(0.15, max(0.02, r / 3.0)),
            max_speed_mps=self.max_speed_mps or 0.9 * v,
            max_yaw_rate_radps=self.max_yaw_rate_radps or 0.4 * robot.max_yaw_rate_radps,
            slow_clearance_m=self.slow_clearance_m or r,
            lateral_accel_mps2=self.lateral_accel_mps2 or 0.5 * v,
            shield_clearance_m=self.shield_clearance_m or 0.1 * r,
            brake_decel_mps2=self.brake_decel_mps2 or v * 1.0)


class ApfRobustController(Controller):
    """The robust potential field (``apf_robust``; see the module notes)."""

    Params = ApfRobustParams

    def __init__(self, params: ApfRobustParams | None = None) -> None:
        super().__init__(params)
        p = self.params
        self._stop = GoalStop(p.stop_fraction)
        self._map = ObstacleArrays()
        self._static = ObstacleArrays()
        self._movers: tuple = ()
        self._mover_arrays: dict = {}
        self._known = None
        self._statics: tuple | None = None
        self._field: NavigationField | None = None
        self._field_index = -1

    def reset(self, task: Task) -> None:
        """Start a run: sizes from the robot, the static map, no field yet."""
        super().reset(task)
        p = self.params
        robot = task.robot
        r = robot.footprint_radius_m
        self._radius = r if p.footprint_distances else 0.0
        rect = p.footprint_distances and (p.footprint == "rectangle" or (
            p.footprint == "auto" and robot.has_footprint_rectangle
            and abs(robot.footprint_offset_m) <= AUTO_RECTANGLE_OFFSET_RADII * r))
        self._half_length, self._half_width = robot.footprint_half_extents_m if rect else (0.0, 0.0)
        if rect:
            self._radius = 0.0
        # the farthest the footprint reaches from its centre
        self._reach = max(r, math.hypot(self._half_length, self._half_width))
        self._grow = self._half_width if rect else r  # the wavefront's obstacle growth
        self._offset = robot.footprint_offset_m if p.footprint_distances else 0.0
        q = p.for_robot(robot)  # every length and speed left unset, for this robot
        self._influence = q.influence_m
        self._conic = q.conic_distance_m
        self._lookahead = q.lookahead_m
        self._prefer = q.path_clearance_m
        self._cell = q.grid_cell_m
        self._v_max = q.max_speed_mps
        self._w_max = q.max_yaw_rate_radps
        self._slow = q.slow_clearance_m
        self._dt = task.ctrl_dt_s
        self._stop.reset(task)
        self._static = ObstacleArrays([o for o in task.obstacles if not o.moving])
        self._decel = q.brake_decel_mps2
        self._a_lat = q.lateral_accel_mps2
        # the potential tells clearances up to the influence only: at most half of it
        self._shield_clearance = min(q.shield_clearance_m, 0.5 * self._influence)
        self._movers = ()
        self._mover_arrays = {}
        self._known = None
        self._statics = None
        self._has_static = len(self._static) > 0
        self._field = None
        self._field_index = -1
        self._memory = ScanMemory(self._cell, p.memory_s)
        self._blind = (ScanMemory(max(0.02, p.sensed_spacing_m), p.blind_memory_s)
                       if p.blind_memory_s > 0.0 else None)
        self._tracker = ScanTracker(join_m=max(0.1, 0.5 * r))
        self._points: tuple = ()
        self._tracked: tuple = ()
        self._scan_t = 0.0
        self._frame_now: GridFrame | None = None
        self._planned_t = -math.inf
        self._v_cmd = 0.0
        self._w_cmd = 0.0
        self._scan_period = 0.0
        self._scans = 0
        self._reset_progress()

    def _reset_progress(self) -> None:
        n = max(2, int(math.ceil(self.params.stall_window_s / self._dt)))
        self._ring = [math.inf] * n
        self._head = 0
        self._mode = "drive"
        self._escape_until = -1.0

    def _guide(self, obs: Observation, x: float, y: float, cx: float, cy: float
               ) -> tuple[float, float, float]:
        """``(aim_x, aim_y, distance)``: the point the attraction pulls the base origin
        ``(x, y)`` towards and the distance left to the target along the guide (the wavefront's
        grid is the footprint centre's ``(cx, cy)`` free space)."""
        target = obs.target
        gx, gy = target.x_m, target.y_m
        direct = (gx, gy, math.hypot(gx - x, gy - y))
        if self.params.guide != "wavefront":
            return direct
        grow = self._grow
        if self.task.map == "sensed":  # a plan over the hits remembered
            if self._field_index != target.index:
                self._field_index = target.index
                self._frame_now = self._frame(obs)
                self._planned_t = -math.inf
            if self._memory.changed and obs.t_s - self._planned_t >= self.params.replan_s:
                self._planned_t = obs.t_s
                hits = ObstacleArrays(self._memory.points(obs.t_s))
                self._field = NavigationField(hits, self._frame_now, (gx, gy), grow,
                                              self._prefer)
        elif not self._has_static:
            return direct
        elif self._field_index != target.index:
            self._field_index = target.index
            self._field = NavigationField(self._static, self._frame(obs), (gx, gy), grow,
                                          self._prefer)
        if direct[2] <= self._lookahead:
            return direct
        aim = self._field.carrot(cx, cy, self._lookahead) if self._field is not None else None
        return direct if aim is None else aim

    def _frame(self, obs: Observation) -> GridFrame:
        """The wavefront's grid: round the pose, the route and the static obstacles near them
        (within the route's span), with room to go round the outermost."""
        pose = obs.pose_est
        pts = [(pose.x_m, pose.y_m)] + [(t.x_m, t.y_m) for t in self.task.route]
        span = max(math.hypot(a[0] - b[0], a[1] - b[1]) for a in pts for b in pts)
        lo_x = min(p[0] for p in pts) - span
        hi_x = max(p[0] for p in pts) + span
        lo_y = min(p[1] for p in pts) - span
        hi_y = max(p[1] for p in pts) + span
        for o in self.task.obstacles:
            if not o.moving and lo_x <= o.x_m <= hi_x and lo_y <= o.y_m <= hi_y:
                reach = o.radius_m if o.shape != "box" else math.hypot(o.half_x_m, o.half_y_m)
                pts += [(o.x_m - reach, o.y_m - reach), (o.x_m + reach, o.y_m + reach)]
        margin = max(1.0, 4.0 * self.task.robot.footprint_radius_m)
        return grid_frame(pts, margin, self._cell)

    def _sensed_map(self, obs: Observation) -> tuple:
        """A sensed map's obstacles this tick: the last scan's static hits as points (thinned)
        and the movers told from the scans, moved on since the scan."""
        p = self.params
        scan = obs.scan
        if scan is not None:
            if p.track_movers:
                static, self._tracked = self._tracker.update(scan, obs.pose_est)
            else:
                static = scan.hits_xy(obs.pose_est)
            self._points = thin_points(static, p.sensed_spacing_m)
            if self._blind is not None:  # what the lidar saw and cannot see now
                self._blind.add_points(static, scan.t_s)
                reach = (math.hypot(scan.mount_x_m - self._offset, scan.mount_y_m)
                         + self._reach + self._influence)
                self._points += self._blind.unseen(scan, obs.pose_est, reach)
            self._memory.add_points(static, scan.t_s)
            if self._scans and scan.t_s > self._scan_t:  # the scan period, as measured
                self._scan_period = scan.t_s - self._scan_t
            self._scans += 1
            self._scan_t = scan.t_s
        if not self._tracked:
            return self._points
        dt = obs.t_s - self._scan_t
        return self._points + tuple(m._replace(x_m=m.x_m + m.vx_mps * dt,
                                               y_m=m.y_m + m.vy_mps * dt)
                                    for m in self._tracked)

    def _split(self, known: tuple, cx: float, cy: float, heading: float) -> None:
        """Take this tick's map: the static obstacles (and scan points) into ``_map``, each
        mover, placed where it will be at its closest approach, into ``_movers`` with the
        braking distance of the speed at which it closes in."""
        if known is self._known:
            return
        self._known = known
        if not any(o.moving for o in known):
            self._map.follow(known)
            self._movers = ()
            return
        if self._statics is None or len(self._statics) != sum(not o.moving for o in known):
            self._statics = tuple(o for o in known if not o.moving)
        else:
            statics = [o for o in known if not o.moving]
            if any(a is not b for a, b in zip(statics, self._statics, strict=True)):
                self._statics = tuple(statics)
        self._map.follow(self._statics)
        p = self.params
        vx_r = self._v_cmd * math.cos(heading)
        vy_r = self._v_cmd * math.sin(heading)
        movers = []
        for o in known:
            if not o.moving:
                continue
            x, y = o.x_m, o.y_m
            wx, wy = o.vx_mps - vx_r, o.vy_mps - vy_r  # its velocity relative to the robot
            brake = 0.0
            if p.predict_movers:
                rx, ry = x - cx, y - cy
                w2 = wx * wx + wy * wy
                closing = -(rx * wx + ry * wy)
                if w2 > 1e-12 and closing > 0.0:
                    t = min(p.prediction_s, closing / w2)
                    x += o.vx_mps * t
                    y += o.vy_mps * t
                    rn = math.hypot(rx, ry)
                    v_in = closing / rn if rn > 0.0 else 0.0
                    brake = v_in * v_in / (2.0 * self._decel)
            arrays = self._mover_arrays.get(o.index)
            if arrays is None:
                arrays = self._mover_arrays[o.index] = ObstacleArrays([o])
            arrays.move(0, x, y)
            movers.append((arrays, brake))
        self._movers = tuple(movers)

    def _repulsion(self, cx: float, cy: float, heading: float, ax: float, ay: float,
                   vortex: bool) -> tuple[float, float, float]:
        """Repulsion (or its vortex) and potential of the static map and the movers."""
        k, infl, r = self.params.k_rep, self._influence, self._radius
        hl, hw = self._half_length, self._half_width
        sx, sy, pot = obstacle_sum(cx, cy, self._map, KHATIB, k, infl, ax, ay, True, vortex, r,
                                   hl, hw, heading)
        for arrays, brake in self._movers:
            mx, my, mp = obstacle_sum(cx, cy, arrays, KHATIB, k, infl, ax, ay, True, vortex,
                                      r + brake, hl, hw, heading)
            sx += mx
            sy += my
            pot += mp
        return sx, sy, pot

    def step(self, obs: Observation) -> Command:
        """One control tick from the estimated pose."""
        p = self.params
        stop = self._stop
        target = obs.target
        if stop.new_target(target):
            self._reset_progress()
        pose = obs.pose_est
        x, y, heading = pose.x_m, pose.y_m, pose.heading_rad
        gx, gy = target.x_m, target.y_m
        d_goal = math.hypot(gx - x, gy - y)
        if stop.arrives(d_goal):
            self._v_cmd = 0.0
            self._w_cmd = 0.0
            return stop.command((gx - x, gy - y))
        cx = x + self._offset * math.cos(heading)
        cy = y + self._offset * math.sin(heading)
        self._split(self._sensed_map(obs) if self.task.map == "sensed"
                    else obs.obstacles, cx, cy, heading)
        ax, ay, d_left = self._guide(obs, x, y, cx, cy)
        # attraction: towards the aim point, its magnitude k d up to the conic distance
        ux, uy = ax - x, ay - y
        norm = math.hypot(ux, uy)
        if norm > 0.0:
            ux /= norm
            uy /= norm
        mag = p.k_att * (min(d_left, self._conic) if p.bounded_attraction else d_left)
        fax, fay = mag * ux, mag * uy
        # repulsion at the footprint's centre, distances from its circle
        infl = self._influence
        along = math.atan2(uy, ux) if norm > 0.0 else heading  # the rectangle's way
        rx, ry, pot = self._repulsion(cx, cy, along, ax, ay, False)
        if p.goal_safe_repulsion:
            ratio = d_goal / infl
            if ratio < 1.0:
                n = p.goal_power
                scale = ratio**n
                g = n * pot * ratio ** (n - 1.0) / infl  # the goal-ward term of Ge and Cui
                rx = scale * rx + g * (gx - x) / max(d_goal, 1e-9)
                ry = scale * ry + g * (gy - y) / max(d_goal, 1e-9)
                pot *= scale
        events: tuple[str, ...] = ()
        mode = self._mode
        if p.escape:
            mode, events = self._monitor(obs.t_s, d_left)
            frep = math.hypot(rx, ry)
            opposed = 0.0 if frep == 0.0 or mag == 0.0 else -(rx * fax + ry * fay) / (frep * mag)
            weight = 1.0 if mode == "escape" else max(0.0, opposed)
            if weight > 0.0:
                vx, vy, _ = self._repulsion(cx, cy, along, ax, ay, True)
                rx += weight * vx
                ry += weight * vy
        fx, fy = fax + rx, fay + ry
        e = 0.0
        if math.hypot(fx, fy) > 1e-12:
            e = math.remainder(math.atan2(fy, fx) - heading, _TAU)
            if abs(e) > _BEHIND and e * self._w_cmd < 0.0:
                e -= math.copysign(_TAU, e)  # keep turning the way it turns: no flip at pi
        speed = self._v_max
        if p.slow_near_obstacles and pot > 0.0:
            clear = khatib_distance(pot, p.k_rep, infl)  # at most the nearest's clearance
            speed *= max(p.min_speed_fraction, min(1.0, clear / self._slow))
        speed = min(speed, d_goal / p.approach_time_s)
        c = math.cos(e)
        v = speed * c * c if c > 0.0 else 0.0
        omega = max(-self._w_max, min(self._w_max, p.heading_gain_per_s * e))
        tau = 0.0
        if p.smooth_omega:
            tau = p.omega_smoothing_s if p.omega_smoothing_s is not None else self._scan_period
        if tau > 0.0:  # a first-order low-pass: no turn faster than the scans can justify
            omega = self._w_cmd + (omega - self._w_cmd) * self._dt / (tau + self._dt)
        self._w_cmd = omega
        if abs(omega) > 1e-9:  # a turn's centripetal acceleration v omega stays below a_lat
            v = min(v, self._a_lat / abs(omega))
        # the speed rises at most at the ramp (from rest after a back-up); braking is not capped
        v = min(v, max(self._v_cmd, 0.0) + self._v_max / p.accel_time_s * self._dt)
        if p.shield_s > 0.0:
            v, omega = self._shielded(x, y, heading, v, omega)
            self._w_cmd = omega
        self._v_cmd = v
        return Command(v_mps=v, omega_radps=omega, mode=mode, force_xy=(fx, fy), events=events)

    def _clearance_after(self, x: float, y: float, heading: float, v: float, w: float) -> float:
        """The footprint's clearance (as the potential tells it) after ``shield_s`` of
        ``(v, w)`` from the base pose ``(x, y, heading)``."""
        t = self.params.shield_s
        mid = heading + 0.5 * w * t
        th = heading + w * t
        px = x + v * t * math.cos(mid) + self._offset * math.cos(th)
        py = y + v * t * math.sin(mid) + self._offset * math.sin(th)
        k, infl = self.params.k_rep, self._influence
        pot = obstacle_sum(px, py, self._map, KHATIB, k, infl, 0.0, 0.0, False, False,
                           self._radius, self._half_length, self._half_width, th)[2]
        return khatib_distance(pot, k, infl)

    def _shielded(self, x: float, y: float, heading: float, v: float, w: float
                  ) -> tuple[float, float]:
        """``(v, w)``, or the first of ``(0, w)``, ``(v, 0)``, a turn in place either way (at
        least half the top yaw rate) and a slow back-up that keeps the footprint
        ``shield_clearance_m`` clear of the static map (or no nearer than now) ``shield_s``
        ahead; ``(0, 0)`` if none does."""
        guard = self._shield_clearance
        now = self._clearance_after(x, y, heading, 0.0, 0.0)
        back = -self.params.min_speed_fraction * self._v_max
        turn = math.copysign(max(abs(w), 0.5 * self._w_max), w)
        tried = []
        for cv, cw in ((v, w), (0.0, w), (v, 0.0), (0.0, turn), (0.0, -turn), (back, 0.0)):
            if (cv == 0.0 and cw == 0.0) or (cv, cw) in tried:
                continue  # standing still is the last resort, not a way out; no retries
            tried.append((cv, cw))
            after = self._clearance_after(x, y, heading, cv, cw)
            if after >= guard or after >= now:
                return cv, cw
        return 0.0, 0.0

    def _monitor(self, t_s: float, d_left: float) -> tuple[str, tuple[str, ...]]:
        """The progress monitor: a stall (too little progress over the window) starts a full
        vortex for ``escape_time_s``."""
        p = self.params
        if self._mode == "escape":
            if t_s < self._escape_until:
                return "escape", ()
            self._reset_progress()
            return "drive", (EVENT_ESCAPE_ENDED,)
        ring = self._ring
        old = ring[self._head]
        ring[self._head] = d_left
        self._head = (self._head + 1) % len(ring)
        expected = p.stall_progress_fraction * min(self._v_max, d_left / p.approach_time_s)
        if math.isfinite(old) and old - d_left < expected * len(ring) * self._dt:
            self._mode = "escape"
            self._escape_until = t_s + p.escape_time_s
            return "escape", (EVENT_STALL,)
        return "drive", ()
