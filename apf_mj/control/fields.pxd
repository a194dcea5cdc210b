# Types for Cython (the code is fields.py).
cimport cython

cpdef bint is_finite(double x) noexcept

cdef class ObstacleArrays:
    cdef public object xs, ys, rs, hxs, hys, cos_yaw, sin_yaw
    cdef double[:] _xs, _ys, _rs, _hxs, _hys, _cs, _ss
    cdef long long[:] _near
    cdef signed char[:] _mobile
    cdef Py_ssize_t _near_n
    cdef double _near_x, _near_y, _near_reach
    cdef object _seen
    @cython.locals(i=Py_ssize_t)
    cpdef follow(self, obstacles)
    cdef _set_box(self, Py_ssize_t i, o)
    cpdef move(self, Py_ssize_t index, double x_m, double y_m)

@cython.locals(dx=double, dy=double, d=double, lx=double, ly=double, qx=double, qy=double,
               nx=double, ny=double)
cpdef (double, double, double, double, double) shape_surface(
    double cx, double cy, double r, double hx, double hy, double c, double s, double x,
    double y) noexcept

cdef (double, double, double, double, double) surface(
    ObstacleArrays m, Py_ssize_t i, double x, double y) noexcept

@cython.locals(best=double, bx=double, by=double, k=int, sx=double, sy=double, px=double,
               py=double, d=double, ux=double, uy=double, depth=double, ax=double, ay=double,
               gap=double, overlap=double, dx=double, dy=double)
cpdef (double, double, double) rectangle_surface(
    ObstacleArrays m, Py_ssize_t i, double x, double y, double c, double s, double hl,
    double hw) noexcept

@cython.locals(i=Py_ssize_t, k=Py_ssize_t)
cdef Py_ssize_t near(ObstacleArrays m, double x, double y, double reach_m)

@cython.locals(sx=double, sy=double, pot=double, inv_reach=double, inv_min=double,
               n=Py_ssize_t, k=Py_ssize_t, i=Py_ssize_t, use_near=bint, dist=double, b=double,
               mag=double, ux=double, uy=double, e=double, cx=double, cy=double, rect=bint,
               ch=double, sh=double)
cpdef (double, double, double) obstacle_sum(
    double x, double y, ObstacleArrays m, int law, double gain, double reach_m,
    double gx, double gy, bint has_goal, bint vortex, double shrink_m=*,
    double half_length_m=*, double half_width_m=*, double heading_rad=*)
