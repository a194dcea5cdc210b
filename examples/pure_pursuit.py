"""Pure pursuit with repulsion: a controller of one's own for apf-mj (see the README)."""

import math
from dataclasses import dataclass

import apf_mj


@dataclass(frozen=True)
class PursuitParams:
    cruise_mps: float = 0.1          # forward speed in free space
    lookahead_m: float = 0.25        # pure pursuit's look-ahead distance
    influence_m: float = 0.2         # obstacles closer than this (surface to footprint) push
    push_gain: float = 0.2           # strength of that push
    max_yaw_rate_radps: float = 1.5
    stop_fraction: float = 0.5       # stop within this fraction of the goal's tolerance


class PurePursuit(apf_mj.Controller):
    """Pure pursuit of the target, its aim bent away from nearby obstacles."""

    Params = PursuitParams

    def reset(self, task: apf_mj.Task) -> None:
        super().reset(task)
        self.stop_radius_m = self.params.stop_fraction * task.goal.tolerance_m
        self.footprint_m = task.robot.footprint_radius_m
        self.arrived = False

    def step(self, obs: apf_mj.Observation) -> apf_mj.Command:
        p, (x, y, heading), target = self.params, obs.pose_est, obs.target
        dx, dy = target.x_m - x, target.y_m - y
        dist = math.hypot(dx, dy)
        if target.is_goal and (self.arrived or dist < self.stop_radius_m):
            events = () if self.arrived else ("goal reached",)
            self.arrived = True
            return apf_mj.Command(v_mps=0.0, omega_radps=0.0, mode="arrived", events=events,
                                  done=True)
        aim_x, aim_y, pushed = dx / dist, dy / dist, False
        for o in obs.obstacles:  # each obstacle within influence_m pushes the aim away and
            qx, qy = o.closest_point(x, y)  # round it (on the side the robot is on: no trap)
            ox, oy = x - qx, y - qy  # from its nearest point (a post's rim, a wall's face)
            d = max(math.hypot(ox, oy), 1e-6)
            gap = max(d - self.footprint_m, 1e-3)
            if gap < p.influence_m:
                push = p.push_gain * (1.0 / gap - 1.0 / p.influence_m) / d
                side = -1.0 if dx * oy - dy * ox >= 0.0 else 1.0
                aim_x += push * (ox - side * oy)
                aim_y += push * (oy + side * ox)
                pushed = True
        alpha = math.remainder(math.atan2(aim_y, aim_x) - heading, 2.0 * math.pi)
        v = p.cruise_mps * max(0.0, math.cos(alpha)) * min(1.0, dist / p.lookahead_m)
        omega = 2.0 * math.sin(alpha) / p.lookahead_m * max(v, 0.05)  # curvature times speed
        omega = max(-p.max_yaw_rate_radps, min(p.max_yaw_rate_radps, omega))
        return apf_mj.Command(v_mps=v, omega_radps=omega, mode="avoid" if pushed else "pursue",
                              force_xy=(aim_x, aim_y))
