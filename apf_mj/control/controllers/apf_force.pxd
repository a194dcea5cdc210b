# Types for Cython (the code is apf_force.py).
cimport cython
from apf_mj.control cimport fields
from apf_mj.control.controllers.stop cimport GoalStop
from apf_mj.control.fields cimport ObstacleArrays
from apf_mj.control.interface cimport Command, Controller, Observation
from apf_mj.control.perception cimport SensedMap


cdef class ApfForceController(Controller):
    cdef double _k_att, _k_rep, _safe, _max_speed, _speed_gain, _heading_gain, _max_yaw
    cdef double _stall_window, _stall_progress, _escape_progress, _escape_timeout, _ctrl_dt
    cdef double _stall_speed_to_progress, _escape_t0, _escape_dg0
    cdef GoalStop _stop
    cdef ObstacleArrays _map
    cdef SensedMap _sensed
    cdef object _history
    cdef double[:] _ring
    cdef Py_ssize_t _head, _count
    cdef str _mode
    @cython.locals(x=double, y=double, heading=double, gx=double, gy=double, dgx=double,
                   dgy=double, dg=double, fx=double, fy=double, f=double, e=double,
                   speed=double, c=double, v=double, omega=double, k_att=double, t=double,
                   progress=double, v_att=double, threshold=double, head=Py_ssize_t,
                   n=Py_ssize_t, count=Py_ssize_t, history=double[:], stop=GoalStop)
    cpdef step(self, Observation obs)
    @cython.locals(m=ObstacleArrays, rx=double, ry=double, vx=double, vy=double)
    cdef tuple _field(self, double x, double y, double gx, double gy, bint escape)
