# Types for Cython (the code is lidar.py).
cimport cython
from apf_mj.control cimport fields
from apf_mj.control.fields cimport ObstacleArrays

cdef class Lidar:
    cdef public object spec, angles_rad
    cdef public Py_ssize_t period_ticks, beams_cast, scans
    cdef object _model, _rng, _cos, _sin, _vec, _noise, _uniform, _xmat, _xpos
    cdef object _geom, _want, _beam, _got, _dist, _groups, _mount
    cdef int _site, _base
    cdef bint _full
    cdef double _a0, _step
    cdef Py_ssize_t _used

    @cython.locals(i=Py_ssize_t, n=Py_ssize_t, m=Py_ssize_t, lo=double, hi=double,
                   xm=double[:], want=int[:], shortcut=bint)
    cpdef object scan(self, data, double t_s, ObstacleArrays truth=*)
    @cython.locals(i=Py_ssize_t, j=Py_ssize_t, n=Py_ssize_t, r=double, xm=double[:],
                   want=int[:], ox=double[:], oy=double[:], px=double, py=double, yaw=double,
                   dx=double, dy=double, d=double, half=double, b=double, step=double)
    cdef bint _want_near(self, ObstacleArrays truth, double hi) except -1
    @cython.locals(k=Py_ssize_t, n=Py_ssize_t, want=int[:], step=double)
    cdef void _want_turn(self, double b, double half)
    @cython.locals(k=Py_ssize_t, k1=Py_ssize_t, n=Py_ssize_t, w=Py_ssize_t, want=int[:],
                   step=double, a0=double, c=double)
    cdef void _want_fov(self, double b, double half)
    @cython.locals(i=Py_ssize_t, n=Py_ssize_t, m=Py_ssize_t, xm=double[:], want=int[:],
                   ca=double[:], sa=double[:], vec=double[:], beam=int[:])
    cdef Py_ssize_t _cast(self, data, double hi) except -1
    @cython.locals(i=Py_ssize_t, k=Py_ssize_t, n=Py_ssize_t, r=double, s0=double, s1=double,
                   drop=double, dist=double[:], out=double[:], noise=double[:],
                   keep=double[:], cast=double[:], beam=int[:])
    cdef object _ranges(self, Py_ssize_t m, double lo, double hi)

@cython.locals(lo=double, hi=double, c=double, s=double, hx=double, hy=double, a=double)
cdef tuple _box_span(ObstacleArrays m, Py_ssize_t j, double px, double py, double centre)
