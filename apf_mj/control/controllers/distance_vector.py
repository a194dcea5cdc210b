# cython: annotation_typing=False, allow_none_for_extension_args=False
"""Paper A's controller: steer a point ahead of the axle by the resultant distance vector.

``d_res = d_g + d_rep`` (goal vector plus FIRAS vectors at P, ``d`` ahead of the axle);
``v = v_max`` outside the docking radius ``k_r`` and ``v_max |d_res| / k_r`` inside;
``omega = omega_max sin(atan2(d_res) - theta)`` (Eqs. 7-13). Derivation and the choice of where
the law is evaluated are in ``docs/laws.md``. Compiled by Cython where the extension is built
(types in ``distance_vector.pxd``).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Mapping
from dataclasses import dataclass
from types import MappingProxyType

from cython.cimports.libc.math import atan2, cos, hypot, sin

from apf_mj.control import fields
from apf_mj.control.controllers.apf_force import MIN_FORCE
from apf_mj.control.controllers.stop import GoalStop
from apf_mj.control.fields import FIRAS, ObstacleArrays, check_distance, check_gain, check_positive
from apf_mj.control.interface import Command, Controller, Observation, RobotInfo, Task
from apf_mj.control.keys import key
from apf_mj.control.perception import SensedMap
from apf_mj.control.scaling import PAPER_A_ROBOT, resolved_params

__all__ = ["DistanceVectorParams", "DistanceVectorController", "PAPER_A_DEFAULTS"]

#: Paper A's numbers on its own robot (:data:`~apf_mj.control.scaling.PAPER_A_ROBOT`,
#: ``castor_wmr``) for the keys left unset, each with what scales it on another robot
#: (:mod:`apf_mj.control.scaling`). ``k_r`` scales with the top speed: it is one second at
#: ``v_max`` (the time constant of the docking ``v = v_max |d_res| / k_r``).
PAPER_A_DEFAULTS: Mapping[str, tuple[float, str]] = MappingProxyType({
    "v_max_mps": (1.0, "speed"),
    "omega_max_radps": (0.628, "yaw_rate"),
    "docking_radius_m": (1.0, "speed"),
    "influence_m": (3.0, "length"),
    "sensed_spacing_m": (0.25, "length"),
})


@dataclass(frozen=True)
class DistanceVectorParams:
    """``[controller]`` keys when ``kind = "distance_vector"``: paper A's distance-vector field.

    The law (Eqs. 7-13, :class:`DistanceVectorController`): ``d_res = d_g +
    d_rep``, ``v = v_max`` outside the docking radius ``k_r`` of ``|d_res|`` and
    ``v_max |d_res| / k_r`` inside, ``omega = omega_max sin(heading error of d_res)``.

    Defaults are paper A's where it gives them (``v_max = 1 m/s``, ``rho_0 = 3 m``), on its robot
    (``castor_wmr``); on another robot the speeds, the yaw rate and the lengths left unset scale
    with it (:data:`PAPER_A_DEFAULTS`, :meth:`for_robot`), the gain ``eta`` does not. Its
    ``omega_max`` is garbled in the text ("5 1/s"); read as pi/5 = 0.628 rad/s, the only reading
    with a 5 that suits a 1 m/s robot (turning circle radius 1.6 m). ``k_r`` is not given;
    1 m (one second at v_max). ``eta`` is not given either; 250 m^3 makes a 0.5 m person's
    distance vector as long as a 14 m goal vector (half of paper A's 28 m run) at 1.5 m from
    its surface (``eta = 2 * 14 / (1/1.5 - 1/3)^2 = 252``): 1.5 m is about what a 1 m/s robot
    turning at pi/5 rad/s travels while it moves 1.2 m (person radius 0.5 m plus a 0.7 m
    footprint) sideways, so the turn is well under way by then.
    """

    v_max_mps: float | None = key(
        None, "Forward speed outside the docking area (unset: paper A's 1 m/s on its robot "
        "castor_wmr, 0.67 of its top speed; the same fraction of another robot's).", gt=0)
    omega_max_radps: float | None = key(
        None,
        "Largest yaw rate: omega = omega_max_radps * sin(heading error) (unset: 0.628 rad/s on "
        "castor_wmr, paper A's garbled '5 1/s' read as pi/5 rad/s, 0.21 of its top yaw rate; "
        "the same fraction of another robot's).",
        gt=0,
    )
    docking_radius_m: float | None = key(
        None,
        "k_r: once the resultant distance vector is shorter than this, the speed falls in "
        "proportion to its length (v = v_max_mps * |d_res| / k_r); not given in paper A (unset: "
        "1 m on castor_wmr, one second at the default v_max_mps; on another robot one second "
        "at its default v_max_mps, scaled by the top speed).",
        gt=0,
    )
    eta: float = key(
        250.0,
        "FIRAS gain in m^3: an obstacle's distance vector has length 1/2 eta (1/rho - 1/rho_0)^2 "
        "at surface distance rho; not given in paper A (chosen so that a 0.5 m person deflects "
        "a 1 m/s robot in time).",
        gt=0,
    )
    influence_m: float | None = key(
        None,
        "rho_0: obstacles farther than this from P, measured from their surface, have no effect "
        "(unset: paper A's 3 m on castor_wmr, 3.8 footprint radii; as many of another "
        "robot's).",
        gt=0.001,
    )
    stop_fraction: float = key(
        0.5,
        "Stop once the estimated goal distance is below stop_fraction * goal.tolerance_m.",
        gt=0,
        le=1,
    )
    sensed_spacing_m: float | None = key(
        None, "With a sensed map (controller.map = \"sensed\"): the lidar's hits become point "
        "obstacles, thinned to at least this far apart (each point's FIRAS vector adds up: "
        "closer points make a wall repel harder; unset: 0.25 m on castor_wmr, 0.32 footprint "
        "radius; as much of another robot's).", ge=0, le=5)
    control_point_offset_m: float | None = key(
        None,
        "d: how far ahead of the wheel axle the point P lies where obstacles are sensed; unset: "
        "the robot model's control_point site (0 for a robot without one).",
        ge=0,
        le=10,
    )

    def for_robot(self, robot: RobotInfo) -> DistanceVectorParams:
        """These keys with each one left unset resolved for ``robot`` (a
        :class:`~apf_mj.control.interface.RobotInfo`): paper A's number scaled from its robot
        (:data:`PAPER_A_DEFAULTS`), exactly paper A's on ``castor_wmr``; ``d`` the robot's
        ``control_point`` offset."""
        p = resolved_params(self, robot, PAPER_A_ROBOT, PAPER_A_DEFAULTS)
        if p.control_point_offset_m is None:
            p = dataclasses.replace(p, control_point_offset_m=robot.control_point_offset_m)
        return p


def _offset(d: float) -> float:
    d = float(d)
    if not (d >= 0.0 and d < float("inf")):
        raise ValueError(f"control_point_offset_m: expected a finite value >= 0, got {d!r}")
    return d


class DistanceVectorController(Controller):
    """Paper A's distance-vector controller (``distance_vector``)."""

    Params = DistanceVectorParams

    def __init__(self, params: DistanceVectorParams | None = None) -> None:
        super().__init__(params)
        p = self.params
        self._eta = check_gain("eta", p.eta)
        self._stop = GoalStop(p.stop_fraction)
        self._resolve(p)  # the keys set; those left unset are the robot's, at reset()
        self._map = ObstacleArrays()
        self._sensed = SensedMap(0.0 if p.sensed_spacing_m is None else p.sensed_spacing_m)

    def _resolve(self, p: DistanceVectorParams) -> None:
        """The keys that scale with the robot, from ``p``, each checked (an unset one stays 0
        until :meth:`reset`)."""
        self._v_max = 0.0 if p.v_max_mps is None else check_positive("v_max_mps", p.v_max_mps)
        self._omega_max = 0.0 if p.omega_max_radps is None else check_positive(
            "omega_max_radps", p.omega_max_radps)
        self._k_r = 0.0 if p.docking_radius_m is None else check_positive(
            "docking_radius_m", p.docking_radius_m)
        self._rho0 = 0.0 if p.influence_m is None else check_distance(
            "influence_m", p.influence_m)
        self._d = 0.0 if p.control_point_offset_m is None else _offset(p.control_point_offset_m)

    def reset(self, task: Task) -> None:
        """Start a run: the keys left unset for the robot (:meth:`DistanceVectorParams.
        for_robot`: P's offset the robot's ``control_point`` site), the map, the stop radius."""
        super().reset(task)
        p = self.params.for_robot(task.robot)
        self._resolve(p)
        self._map = ObstacleArrays(task.obstacles)
        self._sensed = SensedMap(p.sensed_spacing_m)
        self._sensed.reset(task.map == "sensed")
        self._stop.reset(task)

    @property
    def mode(self) -> str:
        """``"drive"`` or ``"arrived"``."""
        return "arrived" if self._stop.arrived else "drive"

    @property
    def control_point_offset_m(self) -> float:
        """``d``, the offset of P ahead of the base origin, metres."""
        return self._d

    def step(self, obs: Observation) -> Command:
        """One control tick from the estimated pose; ``force_xy`` is ``d_res`` (metres)."""
        target = obs.target
        stop = self._stop
        stop.new_target(target)
        pose = obs.pose_est
        self._map.follow(self._sensed.update(obs.obstacles, obs.scan, pose))
        x = pose.x_m
        y = pose.y_m
        heading = pose.heading_rad
        dgx = target.x_m - x
        dgy = target.y_m - y
        dg = hypot(dgx, dgy)
        d = self._d
        px = x + d * cos(heading)
        py = y + d * sin(heading)
        m = self._map
        resx, resy, _ = fields.obstacle_sum(px, py, m, FIRAS, self._eta, self._rho0,
                                            target.x_m, target.y_m, True, False)
        resx += dgx
        resy += dgy
        if stop.arrives(dg):
            return stop.command((resx, resy))
        res = hypot(resx, resy)
        v = self._v_max if res > self._k_r else self._v_max * res / self._k_r
        omega = self._omega_max * sin(atan2(resy, resx) - heading) if res > MIN_FORCE else 0.0
        return Command(v_mps=v, omega_radps=omega, mode="drive", force_xy=(resx, resy))
