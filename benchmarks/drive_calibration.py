"""Print the open-loop calibration figures quoted in the README (straight, spin, circle, slip).

    .venv/bin/python benchmarks/drive_calibration.py

Eq. 7's references use the wheel radius and half track of the compiled robot model.
"""

from __future__ import annotations

import math

import numpy as np

from apf_mj.sim.actuators import NO_LOAD_SPEED_RPM, RPM_TO_RADPS
from apf_mj.tools.drive import drive

ROBOT = "ddmr_xl430"


def main() -> None:
    res = drive(ROBOT, 30.0, 30.0, 6.0)
    R, B = res.world.handles.wheel_radius_m, res.world.handles.half_track_m
    tr = res.loop.trace
    m = tr["t_s"] > 1
    v = np.polyfit(tr["t_s"][m], tr["x_m"][m], 1)[0]
    ref = res.summary["commanded_rpm"][0] * RPM_TO_RADPS * R
    print(
        f"straight 30 rpm: {v:.5f} m/s vs rpm*2pi/60*r = {ref:.5f} ({(v / ref - 1) * 100:+.2f} %)"
    )

    res = drive(ROBOT, -30.0, 30.0, 6.0)
    tr = res.loop.trace
    m = tr["t_s"] > 1
    w = np.polyfit(tr["t_s"][m], np.unwrap(tr["heading_rad"])[m], 1)[0]
    ref = res.summary["commanded_rpm"][1] * RPM_TO_RADPS * R / B
    drift = np.hypot(tr["x_m"], tr["y_m"]).max()
    print(
        f"spin -30/30 rpm: {w:.4f} rad/s vs Eq. 7 {ref:.4f} ({(w / ref - 1) * 100:+.2f} %), "
        f"centre wanders {drift * 1e3:.2f} mm"
    )

    res = drive(ROBOT, 20.0, 40.0, 20.0)
    tr = res.loop.trace
    m = tr["t_s"] > 1
    x, y = tr["x_m"][m], tr["y_m"][m]
    cx, cy, c = np.linalg.lstsq(np.c_[2 * x, 2 * y, np.ones_like(x)], x**2 + y**2, rcond=None)[0]
    radius = math.sqrt(c + cx**2 + cy**2)
    wl, wr = res.summary["commanded_rpm"]
    ref = B * (wr + wl) / (wr - wl)
    print(
        f"circle 20/40 rpm: radius {radius:.4f} m vs Eq. 7 {ref:.4f} m "
        f"({(radius / ref - 1) * 100:+.2f} %)"
    )

    duration = 1.0 / (NO_LOAD_SPEED_RPM * RPM_TO_RADPS * R)
    for mu in (1.0, 0.3, 0.1):
        s = drive(
            ROBOT, 60.7, 60.7, duration, friction=mu, heading_source="encoders"
        ).summary
        print(
            f"hard start, 1 m straight, friction {mu}: encoder odometry error "
            f"{s['odometry_error_m'] * 1e3:.2f} mm, slip ratio {s['slip_ratio']:.4f}"
        )
    for src in ("encoders", "gyro"):
        s = drive(ROBOT, 60.7, 20.0, 4.0, friction=0.1, heading_source=src).summary
        print(
            f"hard turn on friction 0.1, heading from {src}: heading error "
            f"{s['heading_error_rad']:+.4f} rad, "
            f"position error {s['odometry_error_m'] * 1e3:.1f} mm"
        )


if __name__ == "__main__":
    main()
