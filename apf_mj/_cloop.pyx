# cython: language_level=3, boundscheck=False, wraparound=False, initializedcheck=False
# cython: cdivision=True, nonecheck=False
"""The closed loop of :func:`apf_mj.sim.run_loop`, compiled (see :mod:`apf_mj.compiled`).

Every line here is the C form of a Python line of the interpreted loop, in the same order and
with the same operations, so that a run gives the same bits either way:

* ``py_hypot``, ``py_remainder`` and ``py_atan2`` are CPython's ``math.hypot`` (its vector
  norm, in the variant of the Python version built for), ``math.remainder`` and
  ``math.atan2`` (its special cases, then libm);
  ``sin``, ``cos``, ``fmod``, ``pow`` and ``floor`` are libm's, as CPython's are;
* Python's ``round`` is ``rint`` (ties to even), ``x ** 2`` is ``pow(x, 2.0)``, integer ``%``
  keeps Python's sign rule;
* the module is compiled with ``-ffp-contract=off``: no fused multiply-adds the interpreter would
  not do.

MuJoCo is stepped through ``mj_step`` itself, called by address, on the ``mjModel``/``mjData``
of the Python bindings. The struct layouts come from the MuJoCo headers this module was built
with; :data:`MJ_VERSION_HEADER` lets the caller refuse a MuJoCo of another version.
"""

from cpython.exc cimport PyErr_CheckSignals
from libc.math cimport (
    INFINITY,
    NAN,
    atan2,
    copysign,
    cos,
    fabs,
    floor,
    fma,
    fmod,
    frexp,
    hypot,
    isfinite,
    isinf,
    isnan,
    ldexp,
    pow,
    rint,
    sin,
    sqrt,
)
from libc.stdint cimport int64_t, uintptr_t


cdef extern from "mujoco/mujoco.h":
    int mjVERSION_HEADER_ "mjVERSION_HEADER"
    int mjNWARNING_ "mjNWARNING"
    ctypedef struct mjModel:
        pass
    ctypedef struct mjContact:
        int geom[2]
    ctypedef struct mjWarningStat:
        int number
    ctypedef struct mjData:
        double time
        int ncon
        double* qpos
        double* qvel
        double* ctrl
        double* mocap_pos
        mjContact* contact
        mjWarningStat* warning


ctypedef void (*mj_step_fn)(const mjModel*, mjData*) noexcept nogil

#: ``mjVERSION_HEADER`` of the MuJoCo headers this module was compiled against.
MJ_VERSION_HEADER = mjVERSION_HEADER_

cdef double PI = 3.141592653589793
cdef double TAU = 2.0 * 3.141592653589793
cdef double DBL_MIN_ = 2.2250738585072014e-308

# statuses of ClosedLoop.run
STATUS_DONE = 0
STATUS_LEFT_FLOOR = 1
STATUS_STUCK = 2
STATUS_WARNING = 3
STATUS_NAN_ANGLE = 4
STATUS_FULL = 5

# policy kinds
KIND_APF = 0
KIND_DISTANCE_VECTOR = 1
KIND_CONSTANT = 2
KIND_PYTHON = 3

# event codes (the texts are the Python side's)
EVENT_STALL = 0
EVENT_ESCAPE_ENDED = 1
EVENT_GOAL = 2
EVENT_WAYPOINT = 3
EVENT_COLLISION = 4
EVENT_TEXT = 5

cdef enum:
    DRIVE = 1
    ESCAPE = 2
    ARRIVED = 3


# --- CPython's math, bit for bit ------------------------------------------------------------

cdef extern from "Python.h":
    int PY_VERSION_HEX


cdef inline double _vector_norm2(double a, double b, double mx) noexcept nogil:
    # CPython's vector_norm for two coordinates (0 <= a, b <= mx, finite): scaled by a power of
    # two, squared and summed without loss, then a square root with one differential
    # correction. Python 3.12 on splits the squares with fma and keeps two error sums; 3.10
    # and 3.11 split the coordinates (Veltkamp-Dekker) and keep three. They round alike but
    # for the last bit, now and then: this follows the interpreter it was built for.
    cdef double x, h, scale, csum = 1.0, frac1 = 0.0, frac2 = 0.0, frac3 = 0.0, hi, lo, s, t
    cdef double old, v
    cdef int max_e, i
    cdef double coords[2]
    if mx == 0.0:
        return mx
    frexp(mx, &max_e)
    if max_e < -1023:
        return DBL_MIN_ * _vector_norm2(a / DBL_MIN_, b / DBL_MIN_, mx / DBL_MIN_)
    scale = ldexp(1.0, -max_e)
    coords[0] = a
    coords[1] = b
    if PY_VERSION_HEX >= 0x030C0000:
        for i in range(2):
            x = coords[i] * scale
            hi = x * x
            lo = fma(x, x, -hi)
            s = csum + hi
            frac2 += (csum - s) + hi
            csum = s
            frac1 += lo
        h = sqrt(csum - 1.0 + (frac1 + frac2))
        hi = -h * h
        lo = fma(-h, h, -hi)
        s = csum + hi
        frac2 += (csum - s) + hi
        csum = s
        frac1 += lo
        x = csum - 1.0 + (frac1 + frac2)
        h += x / (2.0 * h)
        return h / scale
    for i in range(2):
        x = coords[i] * scale
        t = x * 134217729.0  # 2**27 + 1
        hi = t - (t - x)
        lo = x - hi
        v = hi * hi
        old = csum
        csum += v
        frac1 += (old - csum) + v
        v = 2.0 * hi * lo
        old = csum
        csum += v
        frac2 += (old - csum) + v
        frac3 += lo * lo
    h = sqrt(csum - 1.0 + (frac1 + frac2 + frac3))
    t = h * 134217729.0
    hi = t - (t - h)
    lo = h - hi
    v = -hi * hi
    old = csum
    csum += v
    frac1 += (old - csum) + v
    v = -2.0 * hi * lo
    old = csum
    csum += v
    frac2 += (old - csum) + v
    v = -lo * lo
    old = csum
    csum += v
    frac3 += (old - csum) + v
    x = csum - 1.0 + (frac1 + frac2 + frac3)
    return (h + x / (2.0 * h)) / scale


cdef inline double py_hypot(double a, double b) noexcept nogil:
    """CPython's ``math.hypot(a, b)``."""
    cdef double x = fabs(a), y = fabs(b), mx = 0.0
    cdef bint found_nan = isnan(x) or isnan(y)
    if x > mx:
        mx = x
    if y > mx:
        mx = y
    if isinf(mx):
        return mx
    if found_nan:
        return NAN
    return _vector_norm2(x, y, mx)


cdef inline double py_remainder(double x, double y) noexcept nogil:
    """CPython's ``math.remainder(x, y)`` (IEEE 754 remainder, exact)."""
    cdef double absx, absy, c, m, r
    if isfinite(x) and isfinite(y):
        if y == 0.0:
            return NAN
        absx = fabs(x)
        absy = fabs(y)
        m = fmod(absx, absy)
        c = absy - m
        if m < c:
            r = m
        elif m > c:
            r = -c
        else:
            r = m - 2.0 * fmod(0.5 * (absx - m), absy)
        return copysign(1.0, x) * r
    if isnan(x):
        return x
    if isnan(y):
        return y
    if isinf(x):
        return NAN
    return x


cdef inline double py_atan2(double y, double x) noexcept nogil:
    """CPython's ``math.atan2(y, x)``: its special cases, then libm."""
    if isnan(x) or isnan(y):
        return NAN
    if isinf(y):
        if isinf(x):
            if copysign(1.0, x) == 1.0:
                return copysign(0.25 * PI, y)
            return copysign(0.75 * PI, y)
        return copysign(0.5 * PI, y)
    if isinf(x) or y == 0.0:
        if copysign(1.0, x) == 1.0:
            return copysign(0.0, y)
        return copysign(PI, y)
    return atan2(y, x)


cdef inline double wrap_angle(double a) noexcept nogil:
    cdef double w = py_remainder(a, TAU)
    return PI if w == -PI else w


cdef inline double _number(object value) except? -1.0:
    # a policy's output as the trace's float: None is NaN, as numpy makes it
    if value is None:
        return NAN
    return <double> value


cdef inline int64_t py_mod(int64_t a, int64_t m) noexcept nogil:
    # Python's a % m for m > 0
    cdef int64_t r = a % m
    if r < 0:
        r += m
    return r


def probe_math(double[::1] a, double[::1] b, double[:, ::1] out) -> None:
    """``out[i] = hypot, remainder(a, 2 pi), atan2, libm hypot`` of ``(a[i], b[i])``: for the
    check that this module's arithmetic is the interpreter's."""
    cdef Py_ssize_t i
    for i in range(a.shape[0]):
        out[i, 0] = py_hypot(a[i], b[i])
        out[i, 1] = py_remainder(a[i], TAU)
        out[i, 2] = py_atan2(a[i], b[i])
        out[i, 3] = hypot(a[i], b[i])
        out[i, 4] = wrap_angle(a[i])


# --- the loop ---------------------------------------------------------------------------------

cdef class ClosedLoop:
    """One run's closed loop; built and read by :mod:`apf_mj.compiled`."""

    # MuJoCo
    cdef const mjModel* m
    cdef mjData* d
    cdef mj_step_fn step
    cdef int nq, nmocap, ngeom
    cdef public object keep  # the Python objects the pointers point into

    # indices
    cdef int qa, lq, rq, ld, rd, la, ra

    # timing
    cdef public int nsub, n_ticks, row
    cdef double ctrl_dt, dt_phys

    # sensors and odometry
    cdef int64_t off_l, off_r, half_reg, full_reg, last_l, last_r
    cdef double per_rad, metres_per_count, separation, bias
    cdef bint use_gyro, noiseless
    cdef double[::1] noise
    cdef int noise_index
    cdef public double odom_x, odom_y, odom_heading, rate0, yaw_prev

    # servo and Eq. 7
    cdef double unit_radps, unit_rpm, wheel_r, half_b, max_wheel
    cdef int64_t limit_units

    # policy
    cdef int kind
    cdef object policy, move_obstacle, set_obstacles, obstacles_now  # KIND_PYTHON's
    cdef double const_left, const_right
    cdef public double gx, gy  # the controller's current target
    cdef double final_gx, final_gy, stop_radius
    cdef public double active_stop
    cdef public int mode
    cdef double[::1] ocx, ocy, oro  # the field's obstacles
    cdef int n_obs
    # apf_force
    cdef double k_att, k_rep, safe, max_speed, speed_gain, heading_gain, max_yaw
    cdef double stall_progress, escape_progress, escape_timeout, stall_to_progress
    cdef double[::1] history
    cdef public int history_len, head, count
    cdef public double escape_t0, escape_dg0
    # distance_vector
    cdef double v_max, omega_max, k_r, eta, rho0, cp_offset
    # route
    cdef bint routed
    cdef double[::1] wpx, wpy, wptol
    cdef public int n_wp, wp_index

    # ground truth: the goal, the clearance, the contacts
    cdef double tgx, tgy, footprint, foot_off, fine_margin
    cdef double[::1] kx, ky, kr
    cdef int n_clear
    cdef bint clear_vector
    cdef public double min_clear
    cdef unsigned char[::1] robot_geom
    cdef int64_t[::1] obstacle_of_geom
    cdef unsigned char[::1] touching, touching_now
    cdef double[::1] last_contact
    cdef double separation_s
    cdef public int collisions
    cdef public double first_collision_s  # NaN: none

    # movers
    cdef int n_movers
    cdef int64_t[::1] mv_index, mv_mocap, mv_start, mv_count, mv_mode
    cdef double[::1] mv_speed, mv_t0, mv_length, path_x, path_y, path_cum

    # ends
    cdef double settle_s, stuck_after, still_x, still_y, still_t
    cdef public double arrived_at  # NaN: not arrived
    cdef public double stuck_x, stuck_y

    # outputs
    cdef double[:, ::1] trace
    cdef double[:, ::1] qpos_out
    cdef double[:, ::1] mocap_out
    cdef public int capacity
    cdef public list events

    def __init__(self, dict c):
        self.keep = (c["model"], c["data"])
        self.m = <const mjModel*> <uintptr_t> c["model_address"]
        self.d = <mjData*> <uintptr_t> c["data_address"]
        self.step = <mj_step_fn> <uintptr_t> c["mj_step_address"]
        self.nq = c["nq"]
        self.nmocap = c["nmocap"]
        self.ngeom = c["ngeom"]
        self.qa, self.lq, self.rq = c["qa"], c["lq"], c["rq"]
        self.ld, self.rd, self.la, self.ra = c["ld"], c["rd"], c["la"], c["ra"]
        self.nsub = c["nsub"]
        self.n_ticks = c["n_ticks"]
        self.row = 0
        self.ctrl_dt = c["ctrl_dt"]
        self.dt_phys = c["dt_phys"]
        self.off_l, self.off_r = c["off_l"], c["off_r"]
        self.half_reg, self.full_reg = c["half_reg"], c["full_reg"]
        self.last_l, self.last_r = c["last_l"], c["last_r"]
        self.per_rad = c["per_rad"]
        self.metres_per_count = c["metres_per_count"]
        self.separation = c["separation"]
        self.use_gyro = c["use_gyro"]
        self.bias = c["bias"]
        self.noiseless = c["noiseless"]
        self.noise = c["noise"]
        self.noise_index = c["noise_index"]
        self.odom_x, self.odom_y, self.odom_heading = c["odom"]
        self.rate0 = c["rate0"]
        self.yaw_prev = 0.0
        self.unit_radps, self.unit_rpm = c["unit_radps"], c["unit_rpm"]
        self.limit_units = c["limit_units"]
        self.wheel_r, self.half_b, self.max_wheel = c["wheel_r"], c["half_b"], c["max_wheel"]
        self.kind = c["kind"]
        self.policy = c.get("policy")
        self.move_obstacle = c.get("move_obstacle")
        self.set_obstacles = c.get("set_obstacles")
        self.obstacles_now = c.get("obstacles_now")
        self.const_left, self.const_right = c["const_left"], c["const_right"]
        self.gx, self.gy = c["goal"]
        self.final_gx, self.final_gy = c["final_goal"]
        self.stop_radius = c["stop_radius"]
        self.active_stop = c["active_stop"]
        self.mode = c["mode"]
        self.ocx, self.ocy, self.oro = c["ocx"], c["ocy"], c["oro"]
        self.n_obs = self.ocx.shape[0]
        self.k_att, self.k_rep, self.safe = c["k_att"], c["k_rep"], c["safe"]
        self.max_speed, self.speed_gain = c["max_speed"], c["speed_gain"]
        self.heading_gain, self.max_yaw = c["heading_gain"], c["max_yaw"]
        self.stall_progress, self.escape_progress = c["stall_progress"], c["escape_progress"]
        self.escape_timeout, self.stall_to_progress = c["escape_timeout"], c["stall_to_progress"]
        self.history = c["history"]
        self.history_len, self.head, self.count = c["history_len"], c["head"], c["count"]
        self.escape_t0, self.escape_dg0 = c["escape_t0"], c["escape_dg0"]
        self.v_max, self.omega_max, self.k_r = c["v_max"], c["omega_max"], c["k_r"]
        self.eta, self.rho0, self.cp_offset = c["eta"], c["rho0"], c["cp_offset"]
        self.routed = c["routed"]
        self.wpx, self.wpy, self.wptol = c["wpx"], c["wpy"], c["wptol"]
        self.n_wp = self.wpx.shape[0]
        self.wp_index = c["wp_index"]
        self.tgx, self.tgy = c["trace_goal"]
        self.footprint, self.foot_off = c["footprint"], c["foot_off"]
        self.fine_margin = c["fine_margin"]
        self.kx, self.ky, self.kr = c["kx"], c["ky"], c["kr"]
        self.n_clear = self.kx.shape[0]
        self.clear_vector = c["clear_vector"]
        self.min_clear = INFINITY
        self.robot_geom = c["robot_geom"]
        self.obstacle_of_geom = c["obstacle_of_geom"]
        self.touching = c["touching"]
        self.touching_now = c["touching_now"]
        self.last_contact = c["last_contact"]
        self.separation_s = c["separation_s"]
        self.collisions = 0
        self.first_collision_s = NAN
        self.n_movers = c["mv_index"].shape[0]
        self.mv_index, self.mv_mocap = c["mv_index"], c["mv_mocap"]
        self.mv_start, self.mv_count, self.mv_mode = c["mv_start"], c["mv_count"], c["mv_mode"]
        self.mv_speed, self.mv_t0, self.mv_length = c["mv_speed"], c["mv_t0"], c["mv_length"]
        self.path_x, self.path_y, self.path_cum = c["path_x"], c["path_y"], c["path_cum"]
        self.settle_s, self.stuck_after = c["settle_s"], c["stuck_after"]
        self.still_x, self.still_y, self.still_t = c["start_x"], c["start_y"], 0.0
        self.arrived_at = NAN
        self.stuck_x = self.stuck_y = NAN
        self.grow(c["trace"], c["qpos_out"], c["mocap_out"])
        self.events = []

    def grow(self, trace, qpos_out, mocap_out) -> None:
        """Write the rows into these arrays from now on (larger copies of the last ones)."""
        self.trace = trace
        self.qpos_out = qpos_out
        self.mocap_out = mocap_out
        self.capacity = self.trace.shape[0]

    # --- moving obstacles (motion.PathWalker.position) ---

    cdef inline void _walker(self, int k, double t, double* px, double* py) noexcept:
        cdef double s = t - self.mv_t0[k]
        cdef double length = self.mv_length[k], period, seg, f
        cdef int64_t start = self.mv_start[k], n = self.mv_count[k], lo, hi, mid, i
        if not s > 0.0:
            s = 0.0
        s = s * self.mv_speed[k]
        if length <= 0.0:
            s = 0.0
        elif self.mv_mode[k] == 0:  # stop: min(s, length)
            if length < s:
                s = length
        elif self.mv_mode[k] == 1:  # loop
            s = fmod(s, length)
        else:  # reverse
            period = 2.0 * length
            s = fmod(s, period)
            if not s <= length:
                s = period - s
        # bisect_right(cum, s) - 1
        lo = 0
        hi = n
        while lo < hi:
            mid = (lo + hi) // 2
            if s < self.path_cum[start + mid]:
                hi = mid
            else:
                lo = mid + 1
        i = lo - 1
        if i >= n - 1:
            px[0] = self.path_x[start + n - 1]
            py[0] = self.path_y[start + n - 1]
            return
        seg = self.path_cum[start + i + 1] - self.path_cum[start + i]
        f = (s - self.path_cum[start + i]) / seg if seg > 0.0 else 0.0
        px[0] = self.path_x[start + i] + f * (self.path_x[start + i + 1] - self.path_x[start + i])
        py[0] = self.path_y[start + i] + f * (self.path_y[start + i + 1] - self.path_y[start + i])

    # --- the fields (fields._rep_force_loop, _vortex_force_loop, _firas_loop) ---

    cdef inline void _fallback(self, double cx, double cy, double* ux, double* uy) noexcept:
        cdef double ex = cx - self.gx, ey = cy - self.gy
        cdef double e = py_hypot(ex, ey)
        if e > 0.0:
            ux[0] = ex / e
            uy[0] = ey / e
        else:
            ux[0] = 1.0
            uy[0] = 0.0

    cdef void _rep_force(self, double x, double y, double* fx_out, double* fy_out) noexcept:
        cdef double fx = 0.0, fy = 0.0, inv_safe = 1.0 / self.safe
        cdef double dx, dy, d, dist, inv, mag, ux, uy
        cdef int i
        for i in range(self.n_obs):
            dx = x - self.ocx[i]
            dy = y - self.ocy[i]
            d = py_hypot(dx, dy)
            dist = d - self.oro[i]
            if dist > self.safe:
                continue
            if dist < 1e-3:
                dist = 1e-3
            inv = 1.0 / dist
            mag = self.k_rep * (inv - inv_safe) * inv * inv
            if d > 0.0:
                fx += mag * dx / d
                fy += mag * dy / d
            else:
                self._fallback(self.ocx[i], self.ocy[i], &ux, &uy)
                fx += mag * ux
                fy += mag * uy
        fx_out[0] = fx
        fy_out[0] = fy

    cdef void _vortex(self, double x, double y, double* fx_out, double* fy_out) noexcept:
        cdef double fx = 0.0, fy = 0.0, inv_safe = 1.0 / self.safe
        cdef double dx, dy, d, dist, inv, mag, ux, uy, cx, cy
        cdef double gx = self.gx, gy = self.gy
        cdef int i
        for i in range(self.n_obs):
            cx = self.ocx[i]
            cy = self.ocy[i]
            dx = x - cx
            dy = y - cy
            d = py_hypot(dx, dy)
            dist = d - self.oro[i]
            if dist > self.safe:
                continue
            if dist < 1e-3:
                dist = 1e-3
            inv = 1.0 / dist
            mag = self.k_rep * (inv - inv_safe) * inv * inv
            if d > 0.0:
                ux = dx / d
                uy = dy / d
            else:
                self._fallback(cx, cy, &ux, &uy)
            if (gx - cx) * dy - (gy - cy) * dx <= -1e-9:
                fx -= mag * uy
                fy += mag * ux
            else:
                fx += mag * uy
                fy -= mag * ux
        fx_out[0] = fx
        fy_out[0] = fy

    cdef void _firas(self, double x, double y, double* fx_out, double* fy_out) noexcept:
        cdef double sx = 0.0, sy = 0.0, inv_rho0 = 1.0 / self.rho0
        cdef double dx, dy, c, rho, b, u, ux, uy
        cdef int i
        for i in range(self.n_obs):
            dx = x - self.ocx[i]
            dy = y - self.ocy[i]
            c = py_hypot(dx, dy)
            rho = c - self.oro[i]
            if rho > self.rho0:
                continue
            if rho < 1e-3:
                rho = 1e-3
            b = 1.0 / rho - inv_rho0
            u = 0.5 * self.eta * b * b
            if c > 0.0:
                sx += u * dx / c
                sy += u * dy / c
            else:
                self._fallback(self.ocx[i], self.ocy[i], &ux, &uy)
                sx += u * ux
                sy += u * uy
        fx_out[0] = sx
        fy_out[0] = sy

    # --- the controllers (controllers.ApfForceController / DistanceVectorController .step) ---

    cdef void _set_goal(self, double gx, double gy, bint stop) noexcept:
        self.gx = gx
        self.gy = gy
        self.active_stop = self.stop_radius if stop else -1.0
        self.head = 0
        self.count = 0
        self.mode = DRIVE
        self.escape_t0 = 0.0
        self.escape_dg0 = 0.0

    cdef void _apf(self, double t, double x, double y, double heading, double* out,
                   double ev_t) except *:
        # out: v, omega, fx, fy
        cdef double dgx = self.gx - x, dgy = self.gy - y
        cdef double dg = py_hypot(dgx, dgy)
        cdef double k_att = self.k_att, rx, ry, vx, vy, fx, fy, f, e, speed, c, v, omega
        cdef double progress, v_att, expected, threshold
        cdef int mode = self.mode, n
        if mode == ARRIVED or dg < self.active_stop:
            self._rep_force(x, y, &rx, &ry)
            if mode != ARRIVED:
                self.mode = ARRIVED
                self.events.append((ev_t, EVENT_GOAL, 0))
            out[0] = 0.0
            out[1] = 0.0
            out[2] = k_att * dgx + rx
            out[3] = k_att * dgy + ry
            return
        if mode == DRIVE:
            n = self.history_len
            self.history[self.head] = dg
            self.head += 1
            if self.head == n:
                self.head = 0
            self.count += 1
            if self.count >= n:
                progress = self.history[self.head] - dg
                v_att = self.speed_gain * k_att * dg
                if v_att > self.max_speed:
                    v_att = self.max_speed
                expected = self.stall_to_progress * v_att
                threshold = self.stall_progress if self.stall_progress < expected else expected
                if progress < threshold:
                    mode = self.mode = ESCAPE
                    self.escape_t0 = t
                    self.escape_dg0 = dg
                    self.events.append((ev_t, EVENT_STALL, 0))
        elif dg <= self.escape_dg0 - self.escape_progress or \
                t - self.escape_t0 >= self.escape_timeout:
            mode = self.mode = DRIVE
            self.events.append((ev_t, EVENT_ESCAPE_ENDED, 0))
            self.history[0] = dg
            self.head = 1 % self.history_len
            self.count = 1
        self._rep_force(x, y, &rx, &ry)
        if mode == ESCAPE:
            self._vortex(x, y, &vx, &vy)
            rx += vx
            ry += vy
        fx = k_att * dgx + rx
        fy = k_att * dgy + ry
        f = py_hypot(fx, fy)
        if f > 1e-12:
            e = py_remainder(py_atan2(fy, fx) - heading, TAU)
            if e <= -PI:
                e += TAU
        else:
            e = 0.0
        speed = self.speed_gain * f
        if speed > self.max_speed:
            speed = self.max_speed
        c = cos(e)
        v = speed * c if c > 0.0 else 0.0
        omega = self.heading_gain * e
        if omega > self.max_yaw:
            omega = self.max_yaw
        elif omega < -self.max_yaw:
            omega = -self.max_yaw
        out[0] = v
        out[1] = omega
        out[2] = fx
        out[3] = fy

    cdef void _distance_vector(self, double t, double x, double y, double heading,
                               double* out, double ev_t) except *:
        cdef double dgx = self.gx - x, dgy = self.gy - y
        cdef double dg = py_hypot(dgx, dgy)
        cdef double d = self.cp_offset, rx, ry, resx, resy, res, v, omega
        cdef double px = x + d * cos(heading)
        cdef double py = y + d * sin(heading)
        self._firas(px, py, &rx, &ry)
        resx = dgx + rx
        resy = dgy + ry
        out[2] = resx
        out[3] = resy
        if self.mode == ARRIVED or dg < self.active_stop:
            if self.mode != ARRIVED:
                self.mode = ARRIVED
                self.events.append((ev_t, EVENT_GOAL, 0))
            out[0] = 0.0
            out[1] = 0.0
            return
        res = py_hypot(resx, resy)
        v = self.v_max if res > self.k_r else self.v_max * res / self.k_r
        if res > 1e-12:
            omega = self.omega_max * sin(py_atan2(resy, resx) - heading)
        else:
            omega = 0.0
        self.mode = DRIVE
        out[0] = v
        out[1] = omega

    cdef void _call_policy(self, double t, double x, double y, double heading,
                           double* out) except *:
        # a policy in Python, called as sim.run_loop calls it
        result = self.policy(t, x, y, heading)
        out[0] = <double> result.left_radps  # the servo takes floats (TypeError on None)
        out[1] = <double> result.right_radps
        out[2] = _number(result.v_mps)
        out[3] = _number(result.omega_radps)
        out[4] = _number(result.force_x)
        out[5] = _number(result.force_y)
        out[6] = _number(result.mode)
        for text in result.events:
            self.events.append((t, EVENT_TEXT, text))
        out[7] = 1.0 if result.done else 0.0

    cdef void _decide(self, double t, double x, double y, double heading, double* out) except *:
        # out: left, right, v, omega, fx, fy, mode code, done (runner.ControllerPolicy.__call__)
        cdef double inner[4]
        cdef double right, left, bw, fastest, scale, v, omega
        cdef int i
        if self.kind == 3:
            self._call_policy(t, x, y, heading, out)
            return
        out[7] = 0.0
        if self.kind == 2:
            out[0] = self.const_left
            out[1] = self.const_right
            out[2] = 0.5 * self.wheel_r * (self.const_right + self.const_left)
            out[3] = 0.5 * self.wheel_r * (self.const_right - self.const_left) / self.half_b
            out[4] = NAN
            out[5] = NAN
            out[6] = 0.0
            return
        if self.routed and self.wp_index < self.n_wp:
            i = self.wp_index
            while i < self.n_wp:
                if not py_hypot(self.wpx[i] - x, self.wpy[i] - y) < self.wptol[i]:
                    break
                self.events.append((t, EVENT_WAYPOINT, i))
                i += 1
            if i != self.wp_index:
                self.wp_index = i
                if i < self.n_wp:
                    self._set_goal(self.wpx[i], self.wpy[i], False)
                else:
                    self._set_goal(self.final_gx, self.final_gy, True)
        if self.kind == 0:
            self._apf(t, x, y, heading, inner, t)
        else:
            self._distance_vector(t, x, y, heading, inner, t)
        v = inner[0]
        omega = inner[1]
        bw = self.half_b * omega
        right = (v + bw) / self.wheel_r
        left = (v - bw) / self.wheel_r
        if fabs(right) > self.max_wheel or fabs(left) > self.max_wheel:
            # kinematics.wheel_speeds
            right = (v + self.half_b * omega) / self.wheel_r
            left = (v - self.half_b * omega) / self.wheel_r
            fastest = fabs(left) if fabs(left) >= fabs(right) else fabs(right)
            if fastest > self.max_wheel:
                scale = self.max_wheel / fastest
                left *= scale
                right *= scale
                if fabs(right) >= fabs(left):
                    right = copysign(self.max_wheel, right)
                else:
                    left = copysign(self.max_wheel, left)
        out[0] = left
        out[1] = right
        out[2] = v
        out[3] = omega
        out[4] = inner[2]
        out[5] = inner[3]
        out[6] = self.mode
        out[7] = 1.0 if self.mode == ARRIVED else 0.0

    # --- sensors, servo, metrics ---

    cdef inline int64_t _units(self, double radps) noexcept:
        # actuators.VelocityServo.units
        cdef double scaled
        cdef int64_t units
        if not isfinite(radps):
            return 0
        scaled = radps / self.unit_radps
        units = <int64_t> floor(fabs(scaled) + 0.5)
        if units > self.limit_units:
            units = self.limit_units
        return -units if scaled < 0.0 else units

    cdef inline double _clearance(self, double x, double y) noexcept:
        cdef double best = INFINITY, gap
        cdef int i
        if self.clear_vector:
            # numpy's vectorised form: libm hypot, then the minimum
            for i in range(self.n_clear):
                gap = hypot(self.kx[i] - x, self.ky[i] - y) - self.kr[i]
                if gap < best or isnan(gap):
                    best = gap
            return best - self.footprint
        for i in range(self.n_clear):
            gap = py_hypot(x - self.kx[i], y - self.ky[i]) - self.kr[i]
            if gap < best:
                best = gap
        return best - self.footprint

    cdef bint _contacts(self, double time_s) except -1:
        # metrics.ContactMonitor.check
        cdef mjData* d = self.d
        cdef int i, g1, g2, n = self.touching.shape[0], j
        cdef int64_t o1, o2
        cdef unsigned char[::1] touching_now = self.touching_now
        cdef int new_count = 0
        for j in range(n):
            touching_now[j] = 0
        for i in range(d.ncon):
            g1 = d.contact[i].geom[0]
            g2 = d.contact[i].geom[1]
            if g1 < 0:
                g1 += self.ngeom
            if g2 < 0:
                g2 += self.ngeom
            o1 = self.obstacle_of_geom[g1]
            o2 = self.obstacle_of_geom[g2]
            if o1 >= 0 and self.robot_geom[g2]:
                touching_now[o1] = 1
            if o2 >= 0 and self.robot_geom[g1]:
                touching_now[o2] = 1
        for j in range(n):
            if touching_now[j] and not self.touching[j] and \
                    (time_s - self.last_contact[j]) > self.separation_s:
                new_count += 1
        for j in range(n):
            if touching_now[j]:
                self.last_contact[j] = time_s
            self.touching[j] = touching_now[j]
        if new_count:
            self.collisions += new_count
            if isnan(self.first_collision_s):
                self.first_collision_s = time_s
            return True
        return False

    cdef inline bint _warned(self) noexcept:
        cdef int i
        for i in range(mjNWARNING_):
            if self.d.warning[i].number:
                return True
        return False

    def run(self) -> int:
        """Run from :attr:`row` to the end; returns a status (``STATUS_*``). The rows done are
        :attr:`row`; a ``KeyboardInterrupt`` leaves them consistent. ``STATUS_FULL``: the
        output arrays are full, :meth:`grow` them and run again to go on."""
        cdef mjData* d = self.d
        cdef double* qpos = d.qpos
        cdef double* qvel = d.qvel
        cdef double* ctrl = d.ctrl
        cdef double* mocap = d.mocap_pos
        cdef double out[8]
        cdef double t, x, y, z, qw, qx, qy, qz, yaw, rate, ex, ey, eth, clear, wl, wr, ox, oy
        cdef double dd_l, dd_r, dtheta, ds, mid, ql, qr
        cdef int64_t cl, cr, units_l, units_r
        cdef int row, k, j, mv, nq = self.nq, nm = self.nmocap
        cdef bint arrived
        cdef double[:, ::1] tr = self.trace
        for row in range(self.row, self.n_ticks + 1):
            t = row * self.ctrl_dt
            for mv in range(self.n_movers):
                self._walker(mv, t, &ox, &oy)
                j = self.mv_index[mv]
                self.kx[j] = ox
                self.ky[j] = oy
                if self.kind < 2:
                    self.ocx[j] = ox
                    self.ocy[j] = oy
                elif self.kind == 3:
                    # as sim.run_loop tells a policy: each mover, or all centres at once
                    if self.move_obstacle is not None:
                        self.move_obstacle(j, ox, oy)
                    elif self.set_obstacles is not None:
                        self.obstacles_now[j, 0] = ox
                        self.obstacles_now[j, 1] = oy
            if self.kind == 3 and self.n_movers and self.move_obstacle is None \
                    and self.set_obstacles is not None:
                self.set_obstacles(self.obstacles_now)
            # --- ground truth of this instant ---
            x = qpos[self.qa]
            y = qpos[self.qa + 1]
            z = qpos[self.qa + 2]
            if not (fabs(z) < 1.0 and isfinite(x + y)):
                self.row = row
                return STATUS_LEFT_FLOOR
            qw = qpos[self.qa + 3]
            qx = qpos[self.qa + 4]
            qy = qpos[self.qa + 5]
            qz = qpos[self.qa + 6]
            yaw = py_atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
            # --- sense ---
            ql = qpos[self.lq] * self.per_rad
            qr = qpos[self.rq] * self.per_rad
            if not (isfinite(ql) and isfinite(qr)):
                self.row = row
                return STATUS_NAN_ANGLE
            cl = py_mod(<int64_t> floor(ql) + self.off_l + self.half_reg, self.full_reg) \
                - self.half_reg
            cr = py_mod(<int64_t> floor(qr) + self.off_r + self.half_reg, self.full_reg) \
                - self.half_reg
            if row:
                rate = wrap_angle(yaw - self.yaw_prev) / self.ctrl_dt
                if self.noiseless:
                    rate = rate + self.bias
                else:
                    rate = rate + self.bias + self.noise[self.noise_index]
                    self.noise_index += 1
                # odometry.Odometry.update
                dd_l = <double> (py_mod(cl - self.last_l + self.half_reg, self.full_reg)
                                 - self.half_reg) * self.metres_per_count
                dd_r = <double> (py_mod(cr - self.last_r + self.half_reg, self.full_reg)
                                 - self.half_reg) * self.metres_per_count
                self.last_l = cl
                self.last_r = cr
                if self.use_gyro:
                    dtheta = rate * self.ctrl_dt
                else:
                    dtheta = (dd_r - dd_l) / self.separation
                ds = 0.5 * (dd_r + dd_l)
                mid = self.odom_heading + 0.5 * dtheta
                self.odom_x += ds * cos(mid)
                self.odom_y += ds * sin(mid)
                self.odom_heading += dtheta
            else:
                rate = self.rate0
            self.yaw_prev = yaw
            ex = self.odom_x
            ey = self.odom_y
            eth = self.odom_heading
            # --- decide ---
            self._decide(t, ex, ey, eth, out)
            units_l = self._units(out[0])
            units_r = self._units(out[1])
            ctrl[self.la] = units_l * self.unit_radps
            ctrl[self.ra] = units_r * self.unit_radps
            # --- measure ---
            if self.foot_off:
                clear = self._clearance(x + self.foot_off * cos(yaw),
                                        y + self.foot_off * sin(yaw))
            else:
                clear = self._clearance(x, y)
            if clear < self.min_clear:
                self.min_clear = clear
            wl = qvel[self.ld]
            wr = qvel[self.rd]
            tr[row, 0] = t
            tr[row, 1] = x
            tr[row, 2] = y
            tr[row, 3] = yaw
            tr[row, 4] = ex
            tr[row, 5] = ey
            tr[row, 6] = eth
            tr[row, 7] = out[2]
            tr[row, 8] = out[3]
            tr[row, 9] = units_l * self.unit_rpm
            tr[row, 10] = units_r * self.unit_rpm
            tr[row, 11] = rint(wl / self.unit_radps) * self.unit_rpm
            tr[row, 12] = rint(wr / self.unit_radps) * self.unit_rpm
            tr[row, 13] = <double> cl
            tr[row, 14] = <double> cr
            tr[row, 15] = rate
            tr[row, 16] = out[4]
            tr[row, 17] = out[5]
            tr[row, 18] = py_hypot(self.tgx - x, self.tgy - y)
            tr[row, 19] = clear
            tr[row, 20] = out[6]
            for j in range(nq):
                self.qpos_out[row, j] = qpos[j]
            for j in range(3 * nm):
                self.mocap_out[row, j] = mocap[j]
            self.row = row + 1
            arrived = not isnan(self.arrived_at)
            if out[7] != 0.0 and not arrived:
                self.arrived_at = t
                arrived = True
            if pow(x - self.still_x, 2.0) + pow(y - self.still_y, 2.0) > 1e-4:
                self.still_x = x
                self.still_y = y
                self.still_t = t
            elif not arrived and t - self.still_t >= self.stuck_after:
                self.stuck_x = x
                self.stuck_y = y
                return STATUS_STUCK
            if arrived and ((fabs(wl) < 0.01 and fabs(wr) < 0.01)
                            or t - self.arrived_at >= self.settle_s):
                return STATUS_DONE
            if row == self.n_ticks:
                return STATUS_DONE
            # --- act ---
            if clear < self.fine_margin:
                for k in range(self.nsub):
                    for mv in range(self.n_movers):
                        self._walker(mv, t + (k + 1) * self.dt_phys, &ox, &oy)
                        j = self.mv_mocap[mv]
                        mocap[3 * j] = ox
                        mocap[3 * j + 1] = oy
                    self.step(self.m, d)
                    if self._contacts(t + (k + 1) * self.dt_phys):
                        self.events.append((d.time, EVENT_COLLISION, 0))
            else:
                for mv in range(self.n_movers):
                    self._walker(mv, t + self.ctrl_dt, &ox, &oy)
                    j = self.mv_mocap[mv]
                    mocap[3 * j] = ox
                    mocap[3 * j + 1] = oy
                for k in range(self.nsub):
                    self.step(self.m, d)
            if row % 10 == 0 and self._warned():
                return STATUS_WARNING
            if row % 256 == 255:
                # a pending KeyboardInterrupt (or SIGTERM's) is raised here, between two ticks
                PyErr_CheckSignals()
            if row + 1 >= self.capacity:
                return STATUS_FULL
        return STATUS_DONE


def replay(uintptr_t model_address, uintptr_t data_address, uintptr_t mj_step_address,
           double[:, ::1] ctrl, int left, int right, int nsub) -> None:
    """Raw stepping in C, for the benchmarks: per row of ``ctrl`` (rad/s), set the two wheel
    actuators and call ``mj_step`` ``nsub`` times; nothing else."""
    cdef const mjModel* m = <const mjModel*> model_address
    cdef mjData* d = <mjData*> data_address
    cdef mj_step_fn step = <mj_step_fn> mj_step_address
    cdef Py_ssize_t i
    cdef int k
    for i in range(ctrl.shape[0]):
        d.ctrl[left] = ctrl[i, 0]
        d.ctrl[right] = ctrl[i, 1]
        for k in range(nsub):
            step(m, d)
