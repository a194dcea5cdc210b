# cython: annotation_typing=False
"""The one place where simulated time advances: :class:`Simulation`, stepped a tick at a time.

``reset()`` places the robot at its start and gives the first :class:`~apf_mj.Observation`;
``step(command)`` applies a controller's :class:`~apf_mj.Command` for one control tick and
gives a :class:`Step` (the next observation, whether the run is over and why). A tick is made
of parts, one concern each: the sensors (:class:`~apf_mj.sim.sensors.suite.Sensors`), the
odometry (Eq. 9), the route, the command adapter (:class:`~apf_mj.sim.command.CommandAdapter`),
the monitors (:mod:`apf_mj.sim.monitors`) and the trace recorder
(:class:`~apf_mj.sim.recorder.TraceRecorder`). Ground truth is read only to judge and record the
run. Compiled by Cython where the extension is built (types in ``simulation.pxd``); see
docs/architecture.md.
"""

from __future__ import annotations

import dataclasses
import math
import time
from collections.abc import Sequence
from typing import TYPE_CHECKING, Any

import mujoco
from cython.cimports.libc.math import hypot

from apf_mj.control.factory import build_controller
from apf_mj.control.fields import ObstacleArrays
from apf_mj.control.interface import MapObstacle, Observation, Pose, RobotInfo, Task
from apf_mj.control.record import controller_path
from apf_mj.sim import actuators, metrics
from apf_mj.sim.command import CommandAdapter, CommandFault
from apf_mj.sim.config import fine_margin_m, loop_config, route_targets
from apf_mj.sim.metrics import ContactMonitor, run_measures
from apf_mj.sim.monitors import ClearanceMonitor, FloorMonitor, StuckMonitor, WarningMonitor
from apf_mj.sim.odometry import Odometry
from apf_mj.sim.recorder import TraceRecorder
from apf_mj.sim.scene import WorldCache, configure, map_obstacles, set_start_pose
from apf_mj.sim.sensors.suite import Sensors
from apf_mj.sim.start import check_controller_sensors, check_start
from apf_mj.sim.summary import summarise

if TYPE_CHECKING:
    from apf_mj.control.interface import Command
    from apf_mj.experiments.scenario import Scenario
    from apf_mj.sim.config import LoopConfig
    from apf_mj.sim.monitors import Monitor
    from apf_mj.sim.scene import World
    from apf_mj.sim.summary import Summary
    from apf_mj.sim.trace import Trace

__all__ = ["Simulation", "Step", "robot_info"]


class Step:
    """What :meth:`Simulation.step` gives: the next ``observation`` (None once ``done``),
    ``done``, and ``failure`` (None, or the summary's ``{"code", "text"}``)."""

    def __init__(self, observation, done, failure):
        self.observation = observation
        self.done = done
        self.failure = failure

    def __repr__(self):
        return f"Step(observation={self.observation!r}, done={self.done}, failure={self.failure})"


def _step(observation, done, failure):
    """A :class:`Step` made without its constructor's argument handling (every tick)."""
    step = Step.__new__(Step)
    step.observation = observation
    step.done = done
    step.failure = failure
    return step


def robot_info(world):
    """The robot's geometry and limits as a controller is told them."""
    h = world.handles
    # the track it turns with: a skid-steer's effective track (the wheels' spacing otherwise)
    return RobotInfo(h.wheel_radius_m, h.effective_half_track_m, h.footprint_radius_m,
                     h.footprint_offset_m, h.control_point_offset_m, h.top_wheel_radps,
                     h.motor.counts_per_rev, h.footprint_half_length_m,
                     h.footprint_half_width_m)


def _pose(x, y, heading):
    """A :class:`Pose` built without the keyword handling of its constructor (every tick)."""
    return tuple.__new__(Pose, (x, y, heading))


def _moved(obstacle_index, x, y, vx, vy, radius):
    """The :class:`MapObstacle` of a walker where it is now."""
    return tuple.__new__(MapObstacle, (x, y, radius, vx, vy, True, obstacle_index, "circle",
                                       0.0, 0.0, 0.0))


class Simulation:
    """One run of a scenario, stepped from outside (see the module).

    ``Simulation(scenario)`` compiles the scenario's world (through ``cache``, a
    :class:`~apf_mj.sim.scene.WorldCache`, when given) and holds ``controller`` (None: the
    scenario's own, built from its ``[controller]`` table) for
    :func:`~apf_mj.sim.driver.run_simulation` and :meth:`summary`. ``monitors`` are stop
    rules of one's own (:class:`~apf_mj.sim.monitors.Monitor`). :meth:`from_world` builds one
    from a compiled world and a :class:`~apf_mj.sim.config.LoopConfig` instead.
    """

    def __init__(self, scenario: Scenario, controller: Any = None,
                 cache: WorldCache | None = None, monitors: Sequence[Monitor] = ()) -> None:
        cache = cache if cache is not None else WorldCache()
        world = cache.get(scenario.robot_model, scenario.obstacles,
                          (scenario.goal.x_m, scenario.goal.y_m), scenario.goal.tolerance_m)
        check_start(scenario, world)
        built = build_controller(scenario) if controller is None else controller
        check_controller_sensors(scenario, built)
        self._setup(world, loop_config(scenario), scenario, built, controller is not None,
                    monitors, None)

    @staticmethod
    def from_world(world: World, config: LoopConfig, controller: Any = None,
                   data: mujoco.MjData | None = None,
                   monitors: Sequence[Monitor] = ()) -> Simulation:
        """A simulation of ``world`` with the settings ``config`` (no scenario: no summary);
        ``data`` (an ``MjData`` of the world's model) is stepped in place when given."""
        sim = Simulation.__new__(Simulation)
        sim._setup(world, config, None, controller, controller is not None, monitors, data)
        return sim

    def _setup(self, world, config, scenario, controller, given, monitors, data):
        self.world = world
        self.model = world.model
        self.config = config
        self.scenario = scenario
        self.controller = controller
        self.controller_given = given
        self.controller_exception = None
        self.monitors = tuple(monitors)
        self._data = data
        self.data = None
        self.task = None
        self.done = True
        self.failure = None
        self.row = 0
        self._result = None

    # --- the run ---

    def reset(self, seed: int | None = None) -> Observation | None:
        """Start the run anew (with ``seed``, when given, in place of the scenario's) and return
        the first observation."""
        self._wall_start = time.perf_counter()
        if seed is not None and int(seed) != self.config.seed:
            self.config = dataclasses.replace(self.config, seed=int(seed))
            if self.scenario is not None:
                self.scenario = dataclasses.replace(self.scenario, seed=int(seed))
        config = self.config
        world = self.world
        configure(world, config.friction, config.physics_dt_s)
        data = self._data if self._data is not None else mujoco.MjData(self.model)
        self.data = data
        set_start_pose(world, data, *config.start)
        self.nsub = config.substeps
        self.dt_phys = config.physics_dt_s
        self.ctrl_dt = self.nsub * self.dt_phys
        self.n_ticks = int(math.floor(config.duration_s / self.ctrl_dt + 1e-9))
        self._route(config, world)
        self._parts(config, world, data)
        self.row = 0
        self.done = False
        self.failure = None
        self.arrived = False
        self.arrived_at = 0.0
        self._result = None
        obs = self._observe()
        if obs is None:
            self._finish()
        return obs

    def _route(self, config, world):
        """The targets, the walkers and the map the controller is told."""
        self.targets = route_targets(config)
        self.target_i = 0
        self.last_target = len(self.targets) - 1
        self._aim(self.targets[0])
        self.goal_x = self.targets[-1].x_m
        self.goal_y = self.targets[-1].y_m
        movers = []
        for index, walker in config.moving:
            mocap = world.obstacle_mocap[index]
            if mocap < 0:
                raise ValueError(f"obstacle {index} moves but is not a mocap body of the world")
            movers.append((index, mocap, walker))
        self.movers = movers
        base_map = list(map_obstacles(world, config.map_radii_m))
        for index, _mocap, walker in movers:
            sx, sy, svx, svy = walker.state(0.0)
            base_map[index] = base_map[index]._replace(x_m=sx, y_m=sy, vx_mps=svx, vy_mps=svy,
                                                       moving=True)
        self.base_map = base_map
        self.map_radius = [o.radius_m for o in base_map]
        self.known = config.known_map
        self.obstacles_now = tuple(base_map) if self.known else ()
        self.ahead = {}  # walkers' states at the next tick, from the last physics step
        self.task = Task(self.targets[-1], self.targets, robot_info(world), self.ctrl_dt,
                         float(config.duration_s), self.obstacles_now, int(config.seed),
                         "known" if self.known else "sensed", int(config.encoder_bits))

    def _parts(self, config, world, data):
        """The tick's parts: sensors, odometry, command adapter, monitors, recorder."""
        h = world.handles
        self.h = h
        self.qpos_adr = h.qpos_adr
        self.left_dof = h.left_dof
        self.right_dof = h.right_dof
        self.left_actuator = h.left_actuator
        self.right_actuator = h.right_actuator
        self.qpos = data.qpos
        self.qvel = data.qvel
        self.ctrl = data.ctrl
        self.mocap = data.mocap_pos
        self.truth_obstacles = ObstacleArrays(map_obstacles(world))  # as built (posts), boxes
        self.sensors = Sensors(self.model, h, config, self.ctrl_dt, config.sensor_delay_ticks)
        x, y, yaw = self._true_pose()
        self.sensors.start(data, yaw)
        self.odometry = Odometry(h.wheel_radius_m, h.effective_track_m, config.heading_source,
                                 config.encoder_bits, h.motor.counts_per_rev)
        self.odometry.reset(*config.start, self.sensors.left_counts, self.sensors.right_counts,
                            self.sensors.gyro_radps)
        self.adapter = CommandAdapter(h.wheel_radius_m, h.effective_half_track_m, h.top_wheel_radps,
                                      h.servo.unit_radps, h.servo.limit_units)
        self.unit_radps = h.servo.unit_radps
        self.unit_rpm = h.servo.unit_rpm
        self.contacts = ContactMonitor(self.model, h.robot_geoms, world.obstacle_geoms)
        self.clearance = ClearanceMonitor(self.model, data, h.robot_geoms, world.obstacle_geoms,
                                          self.truth_obstacles, h.footprint_radius_m,
                                          h.footprint_offset_m)
        self.floor = FloorMonitor()
        self.goal_tolerance = config.goal_tolerance_m if config.goal_xy is not None else -1.0
        self.must_stop = config.goal_must_stop
        self.stuck = StuckMonitor(config.stuck_timeout_s, self.goal_x, self.goal_y,
                                  self.goal_tolerance)
        self.stuck.reset(config.start[0], config.start[1], 0.0)
        self.warnings = WarningMonitor(data)
        self.mj_step = mujoco.mj_step
        self.settle_s = config.settle_s
        self.fine_margin = fine_margin_m(world, [w for _, _, w in self.movers], self.ctrl_dt)
        self.recorder = TraceRecorder(self.n_ticks + 1, self.model.nq, self.model.nmocap)
        self.tick_events = ()
        self.clear = math.inf

    def _true_pose(self):
        a = self.qpos_adr
        q = self.qpos
        return q[a], q[a + 1], metrics.yaw_from_quat(q[a + 3], q[a + 4], q[a + 5], q[a + 6])

    def _observe(self):
        """This tick's observation (None when the robot has left the floor: the run ends)."""
        row = self.row
        t = row * self.ctrl_dt
        if self.movers:
            self._move_walkers(t)
        x, y, yaw = self._true_pose()
        self.failure = self.floor.check(x, y, self.qpos[self.qpos_adr + 2])
        if self.failure is not None:
            return None
        self.x = x
        self.y = y
        self.yaw = yaw
        sensors = self.sensors
        if row:
            sensors.read(self.data, row, yaw, t, self.truth_obstacles)
            self.odometry.update(sensors.left_counts, sensors.right_counts, sensors.gyro_radps,
                                 self.ctrl_dt)
        odometry = self.odometry
        self._advance_route(odometry.x_m, odometry.y_m)
        obs = Observation.__new__(Observation)  # the fields are set here, without __init__
        obs.t_s = t
        obs.pose_est = _pose(odometry.x_m, odometry.y_m, odometry.heading_rad)
        obs.encoder_counts = (sensors.left_counts, sensors.right_counts)
        obs.gyro_radps = sensors.gyro_radps
        obs.target = self.target
        obs.obstacles = self.obstacles_now
        obs.scan = sensors.take_scan(self.data, row, t, self.truth_obstacles)
        if obs.scan is not None:
            self.recorder.scans.append(obs.scan)
        return obs

    def _move_walkers(self, t):
        current = list(self.base_map)
        for index, _mocap, walker in self.movers:
            state = self.ahead.pop(index, None)  # computed for the physics last tick
            ox, oy, ovx, ovy = state if state is not None else walker.state(t)
            self.truth_obstacles.move(index, ox, oy)
            current[index] = _moved(index, ox, oy, ovx, ovy, self.map_radius[index])
        if self.known:
            self.obstacles_now = tuple(current)

    def _aim(self, target):
        """Steer for ``target`` (its coordinates kept as numbers for the route's test)."""
        self.target = target
        self.target_x = target.x_m
        self.target_y = target.y_m
        self.target_tolerance = target.tolerance_m

    def _advance_route(self, ex, ey):
        """Past each waypoint the odometry says is reached, on to the next target."""
        events = ()
        while self.target_i < self.last_target and hypot(
                self.target_x - ex, self.target_y - ey) < self.target_tolerance:
            events += (f"waypoint {self.target_i} reached",)
            self.target_i += 1
            self._aim(self.targets[self.target_i])
        self.tick_events = events

    def step(self, command: Command) -> Step:
        """Apply ``command`` for one control tick; the :class:`Step` that follows."""
        if self.done:
            raise RuntimeError("the run is over: reset() starts it anew")
        try:
            self.adapter.apply(command)
        except CommandFault as fault:
            self.controller_failed(str(fault))
            return _step(None, True, self.failure)
        adapter = self.adapter
        self.ctrl[self.left_actuator] = adapter.units_left * self.unit_radps
        self.ctrl[self.right_actuator] = adapter.units_right * self.unit_radps
        t = self.row * self.ctrl_dt
        if self.tick_events or adapter.events:
            for text in self.tick_events + adapter.events:
                self.recorder.event(t, text)
        self.clear = self.clearance.tick(self.data, self.x, self.y, self.yaw, self.row)
        self._record(t)
        if self._judge(t):
            self._act(t)
            if self.failure is None:
                self.failure = self.warnings.check(self.row)
        if self.failure is not None or self.done:
            self._finish()
            return _step(None, True, self.failure)
        self.row += 1
        obs = self._observe()
        if obs is None:
            self._finish()
            return _step(None, True, self.failure)
        return _step(obs, False, None)

    def _record(self, t):
        """This tick's trace row, written column by name."""
        r = self.recorder
        adapter = self.adapter
        sensors = self.sensors
        odometry = self.odometry
        r.begin(self.row)
        r.put(r.t_s, t)
        r.put(r.x_m, self.x)
        r.put(r.y_m, self.y)
        r.put(r.heading_rad, self.yaw)
        r.put(r.est_x_m, odometry.x_m)
        r.put(r.est_y_m, odometry.y_m)
        r.put(r.est_heading_rad, odometry.heading_rad)
        r.put(r.v_cmd_mps, adapter.v_mps)
        r.put(r.omega_cmd_radps, adapter.omega_radps)
        r.put(r.left_cmd_rpm, adapter.units_left * self.unit_rpm)
        r.put(r.right_cmd_rpm, adapter.units_right * self.unit_rpm)
        r.put(r.left_rpm, actuators.present_rpm(self.qvel[self.left_dof], self.unit_radps,
                                                self.unit_rpm))
        r.put(r.right_rpm, actuators.present_rpm(self.qvel[self.right_dof], self.unit_radps,
                                                 self.unit_rpm))
        r.put(r.left_counts, sensors.left_counts)
        r.put(r.right_counts, sensors.right_counts)
        r.put(r.gyro_radps, sensors.gyro_radps)
        r.put(r.force_x, adapter.force_x)
        r.put(r.force_y, adapter.force_y)
        r.put(r.goal_distance_m, hypot(self.goal_x - self.x, self.goal_y - self.y))
        r.put(r.clearance_m, self.clear)
        r.put(r.mode, adapter.mode_code)
        r.state(self.qpos, self.mocap)

    def _judge(self, t):
        """After the tick's row: arrival, the stop rules, the goal by the truth, the end of
        time. True: step on."""
        if self.adapter.done and not self.arrived:
            self.arrived = True
            self.arrived_at = t
        self.failure = self.stuck.check(self.x, self.y, t, self.arrived)
        for monitor in self.monitors:
            if self.failure is None:
                self.failure = monitor.check(self)
        if self.failure is not None:
            return False
        if self.stuck.at_rest:  # still within the tolerance: reached, done said or not
            self.recorder.event(t, "at rest within the goal's tolerance")
            self.done = True
            return False
        if not self.must_stop and self.target_i == self.last_target and hypot(
                self.goal_x - self.x, self.goal_y - self.y) <= self.goal_tolerance:
            self.recorder.event(t, "within the goal's tolerance (goal.must_stop = false)")
            self.done = True
            return False
        wl = self.qvel[self.left_dof]
        wr = self.qvel[self.right_dof]
        if self.arrived and ((abs(wl) < 0.01 and abs(wr) < 0.01)
                             or t - self.arrived_at >= self.settle_s):
            self.done = True
        elif self.row == self.n_ticks:
            self.done = True
        return not self.done

    def _act(self, t):
        """The physics over one tick: a step at a time near an obstacle, else all at once."""
        if self.clear >= self.fine_margin:
            for index, mocap, walker in self.movers:
                state = walker.state(t + self.ctrl_dt)  # far from the robot: a whole tick
                self.mocap[mocap, 0] = state[0]
                self.mocap[mocap, 1] = state[1]
                self.ahead[index] = state
            self.mj_step(self.model, self.data, self.nsub)
            return
        for k in range(self.nsub):
            t_k = t + (k + 1) * self.dt_phys
            for index, mocap, walker in self.movers:
                state = walker.state(t_k)
                self.mocap[mocap, 0] = state[0]
                self.mocap[mocap, 1] = state[1]
                if k == self.nsub - 1:
                    self.ahead[index] = state
            self.mj_step(self.model, self.data)
            if self.contacts.check(self.data, t_k):
                self.recorder.event(float(self.data.time), "collision")
            x, y, yaw = self._true_pose()
            self.clearance.physics_step(self.data, x, y, yaw)

    # --- ends from outside ---

    def controller_failed(self, what: str, code: str = "controller_error",
                          traceback: str | None = None) -> None:
        """End the run with ``code``: ``controller_error`` (the controller ``what``, e.g.
        "raised ...", at this tick) or ``controller_timeout`` (from the watchdog).
        ``traceback``, the last frames of a controller's exception, is kept in the failure."""
        tick = self.recorder.count
        self._end(code, f"the controller {what} at tick {tick} (t = {tick * self.ctrl_dt:.2f} s)",
                  traceback)

    def interrupt(self) -> None:
        """End the run as ``interrupted`` (Ctrl-C or SIGTERM)."""
        self._end("interrupted", "the run was interrupted (Ctrl-C or SIGTERM)")

    def _end(self, code, text, traceback=None):
        if self._result is not None:
            return
        self.failure = {"code": code, "text": text}
        if traceback:
            self.failure["traceback"] = traceback
        self._finish()

    def _finish(self):
        if self._result is not None:
            return
        self.done = True
        if self.failure is None and self.warnings.warned():
            self.failure = self.warnings.failure()
        trace = self.recorder.trace(self.adapter.mode_names())
        measures = run_measures(self.h, self.data, trace.data, self.odometry.pose,
                                self.clearance.min_clearance_m, self.contacts,
                                self.arrived_at if self.arrived else None, self.failure,
                                time.perf_counter() - self._wall_start)
        footprint = self.clearance.min_footprint_m
        measures["min_footprint_clearance_m"] = None if math.isinf(footprint) else footprint
        self._result = (trace, measures)

    # --- what the run shows ---

    @property
    def t_s(self) -> float:
        """Simulated time of the current tick (s)."""
        return self.row * self.ctrl_dt

    @property
    def truth(self) -> Pose:
        """The robot's true pose now, for judging and drawing only (never a controller's)."""
        x, y, yaw = self._true_pose()
        return Pose(x, y, yaw)

    @property
    def trace(self) -> Trace:
        """The trace of the ticks so far (:class:`~apf_mj.sim.trace.Trace`)."""
        if self._result is not None:
            return self._result[0]
        return self.recorder.trace(self.adapter.mode_names())

    @property
    def measures(self) -> dict:
        """The ground-truth measures of the finished run (a dict; see ``run_measures``)."""
        if self._result is None:
            raise RuntimeError("the run is not over: step it until done")
        return self._result[1]

    def summary(self) -> Summary:
        """The finished run's :class:`~apf_mj.sim.summary.Summary` (needs a scenario)."""
        if self.scenario is None:
            raise RuntimeError("a Simulation made from_world has no scenario to summarise")
        return summarise(self.scenario, self.world, self.trace, self.measures,
                         self.controller_name(),
                         self.controller if self.controller_given else None)

    def controller_name(self) -> str | None:
        """What ran: the scenario's kind, or the class of a controller given from Python."""
        if not self.controller_given:
            return self.scenario.controller.kind if self.scenario is not None else None
        return controller_path(self.controller)
