# Declarations for Cython (the code is dwa.py).
from apf_mj.control.controllers.stop cimport GoalStop
from apf_mj.control.fields cimport ObstacleArrays
from apf_mj.control.interface cimport Command, Controller
from apf_mj.control.perception cimport SensedMap


cdef class DwaController(Controller):
    cdef double _alpha, _beta, _gamma, _horizon, _accel_time, _margin_radii, _cap_radii
    cdef double _stall_time, _v_key, _w_key, _wheel_mps, _half_track, _v_max, _w_max
    cdef double _a_v, _a_w, _offset, _r_eff, _cap, _care, _lever, _dt, _reach
    cdef double _v, _w, _side, _still, _turned
    cdef double _vobs, _fx, _fy, _c0, _floor
    cdef Py_ssize_t _nv, _nw, _np, _near_from, _ncand
    cdef int _recovery
    cdef bint _reverse
    cdef GoalStop _stop
    cdef ObstacleArrays _map
    cdef SensedMap _sensed
    cdef object _seen, _samples, _vx_buf, _vy_buf, _cand_d_buf, _cand_i_buf
    cdef double[:] _vx, _vy, _cand_d, _sv, _sw, _sh, _sd, _svel
    cdef long long[:] _cand_i
    cdef Command _recover(self, double x, double y, double th, double tx, double ty, int kind,
                          tuple events)
    cdef _follow(self, tuple obstacles)
    cdef Py_ssize_t _candidates(self, double fx, double fy, double s_max)
    cdef double _arc(self, double x, double y, double ch, double sh, double v, double w,
                     double thr, double best)
    cdef bint _admissible(self, double x, double y, double th, double v, double w)
    cdef bint _clear_ahead(self, double x, double y, double th)
    cdef bint _search(self, double x, double y, double th, double tx, double ty)
