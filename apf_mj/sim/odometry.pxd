# Types for Cython (the code is odometry.py).
cimport cython
from apf_mj.sim.sensors cimport encoders

cdef class Odometry:
    cdef public double x_m, y_m, heading_rad
    cdef public str heading_source
    cdef double _metres_per_count, _separation_m
    cdef int _bits
    cdef long long _last_left, _last_right
    cdef bint _use_gyro
    @cython.locals(bits=int, dd_l=double, dd_r=double, dtheta=double, ds=double, mid=double)
    cpdef (double, double) update(self, long long left_counts, long long right_counts,
                                  double gyro_rate_radps, double dt_s)
