# Types for Cython (the code is metrics.py).
cimport cython
from apf_mj.control cimport fields
from apf_mj.control.fields cimport ObstacleArrays

cpdef double yaw_from_quat(double w, double x, double y, double z)

@cython.locals(best=double, gap=double, i=Py_ssize_t, k=Py_ssize_t, n=Py_ssize_t,
               use_near=bint)
cpdef double footprint_clearance(double x_m, double y_m, double footprint_radius_m,
                                 ObstacleArrays m)

cdef class ContactMonitor:
    cdef object _robot, _obstacle_index, _touching, _now, _last_contact_s
    cdef double _separation_s
    cdef public int collisions
    cdef public object first_collision_time_s
    @cython.locals(robot=int[:], index=int[:], touching=int[:], now=int[:], last=double[:],
                   n=Py_ssize_t, i=Py_ssize_t, k=Py_ssize_t, g1=int, g2=int, new=int,
                   ncon=Py_ssize_t, geom=int[:, :])
    cpdef bint check(self, data, double time_s)

cdef class ExactClearance:
    cdef object _model, _robot, _rbound, _gxpos
    cdef list _obstacles
    cdef public double best_m
    @cython.locals(i=Py_ssize_t, k=Py_ssize_t, g=Py_ssize_t, gap=double, d=double,
                   best=double, fresh=bint, gx=double[:, :], robot=cython.longlong[:],
                   rb=double[:])
    cpdef update(self, data, ObstacleArrays truth, double x_m, double y_m,
                 double footprint_radius_m)
