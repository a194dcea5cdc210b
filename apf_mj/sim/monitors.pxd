# Types for Cython (the code is monitors.py).
cimport cython
from apf_mj.control cimport fields
from apf_mj.control.fields cimport ObstacleArrays
from apf_mj.sim cimport metrics
from apf_mj.sim.metrics cimport ExactClearance

cdef class FloorMonitor:
    cpdef object check(self, double x, double y, double z)

cdef class StuckMonitor:
    cdef public double timeout_s, still_x, still_y, still_t, goal_x, goal_y, tolerance_m
    cdef public bint at_rest
    cpdef reset(self, double x, double y, double t)
    @cython.locals(error=double)
    cpdef object check(self, double x, double y, double t, bint arrived)

cdef class WarningMonitor:
    cdef int[:] counts
    cdef object data
    cpdef object check(self, Py_ssize_t row)
    @cython.locals(i=Py_ssize_t)
    cpdef bint warned(self)

cdef class ClearanceMonitor:
    cdef public ExactClearance exact
    cdef public ObstacleArrays truth
    cdef public double radius_m, offset_m, min_footprint_m
    @cython.locals(fpx=double, fpy=double, clear=double)
    cpdef double tick(self, object data, double x, double y, double yaw, Py_ssize_t row)
    @cython.locals(fpx=double, fpy=double)
    cpdef physics_step(self, object data, double x, double y, double yaw)
