# Declarations for Cython (the code is fields.py).
cdef class ObstacleArrays:
    cdef public object xs, ys, rs, hxs, hys, cos_yaw, sin_yaw
    cdef double[:] _xs, _ys, _rs, _hxs, _hys, _cs, _ss
    cdef long long[:] _near
    cdef signed char[:] _mobile
    cdef Py_ssize_t _near_n
    cdef double _near_x, _near_y, _near_reach
    cdef object _seen
    cpdef follow(self, obstacles)
    cpdef move(self, Py_ssize_t index, double x_m, double y_m)

cpdef (double, double, double, double, double) shape_surface(
    double cx, double cy, double r, double hx, double hy, double c, double s, double x,
    double y) noexcept

cdef (double, double, double, double, double) surface(
    ObstacleArrays m, Py_ssize_t i, double x, double y) noexcept

cdef Py_ssize_t near(ObstacleArrays m, double x, double y, double reach_m)

cpdef (double, double, double) obstacle_sum(
    double x, double y, ObstacleArrays m, int law, double gain, double reach_m,
    double gx, double gy, bint has_goal, bint vortex, double shrink_m=*)
