# Declarations for Cython (the code is metrics.py).
from apf_mj.control.fields cimport ObstacleArrays

cpdef double footprint_clearance(double x_m, double y_m, double footprint_radius_m,
                                 ObstacleArrays m)

cdef class ContactMonitor:
    cdef object _robot, _obstacle_index, _touching, _now, _last_contact_s
    cdef double _separation_s
    cdef public int collisions
    cdef public object first_collision_time_s
    cpdef bint check(self, data, double time_s)

cdef class ExactClearance:
    cdef object _model, _robot, _rbound, _gxpos
    cdef list _obstacles
    cdef public double best_m
    cpdef update(self, data, ObstacleArrays truth, double x_m, double y_m,
                 double footprint_radius_m)
