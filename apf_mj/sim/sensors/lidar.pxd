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

    @cython.locals(i=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, n=Py_ssize_t, m=Py_ssize_t,
                   r=double, lo=double, hi=double, s0=double, s1=double, drop=double,
                   dist=double[:], out=double[:], noise=double[:], keep=double[:],
                   vec=double[:], xm=double[:], ca=double[:], sa=double[:], ox=double[:],
                   oy=double[:], px=double, py=double, yaw=double, dx=double, dy=double,
                   d=double, half=double, b=double, step=double, beam=int[:], want=int[:],
                   cast=double[:], got=double[:], all_beams=bint, full=bint, a0=double,
                   c=double, w=Py_ssize_t, k1=Py_ssize_t)
    cpdef object scan(self, data, double t_s, ObstacleArrays truth=*)

@cython.locals(lo=double, hi=double, c=double, s=double, hx=double, hy=double, a=double)
cdef tuple _box_span(ObstacleArrays m, Py_ssize_t j, double px, double py, double centre)
