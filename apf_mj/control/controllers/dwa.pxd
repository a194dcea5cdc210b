# Types for Cython (the code is dwa.py).
cimport cython
from apf_mj.control cimport fields
from apf_mj.control.controllers.stop cimport GoalStop
from apf_mj.control.fields cimport ObstacleArrays
from apf_mj.control.interface cimport Command, Controller, Observation
from apf_mj.control.perception cimport SensedMap

cdef int _DRIVE, _BLOCK, _STICK


cdef class DwaController(Controller):
    cdef double _alpha, _beta, _gamma, _horizon, _accel_time, _margin_radii, _cap_radii
    cdef double _stall_time, _v_key, _w_key, _wheel_mps, _half_track, _v_max, _w_max
    cdef double _a_v, _a_w, _offset, _r_eff, _cap, _care, _lever, _dt, _reach
    cdef double _v, _w, _side, _still, _turned, _backed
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

    @cython.locals(stop=GoalStop, x=double, y=double, th=double, tx=double, ty=double,
                   still=bint, v0=double, w0=double)
    cpdef step(self, Observation obs)
    @cython.locals(v=double, w=double, dv=double, dw=double, wl=double, e=double, turn=double,
                   floor=double, ch=double, sh=double, b=double, backing=bint,
                   wt=double)
    cdef Command _recover(self, double x, double y, double th, double tx, double ty, int kind,
                          tuple events)
    cdef Command _recovered(self, double v, double w, tuple events)
    @cython.locals(thr=double)
    cdef bint _turn_keeps(self, double x, double y, double ch, double sh, double w,
                          double floor)
    @cython.locals(v=double, faster=double, top=double, ch=double, sh=double)
    cdef double _back_up(self, double x, double y, double th, double floor, double dv)
    @cython.locals(n=Py_ssize_t, i=Py_ssize_t, seen=tuple)
    cdef _follow(self, tuple obstacles)
    @cython.locals(m=ObstacleArrays, n=Py_ssize_t, q=Py_ssize_t, i=Py_ssize_t, k=Py_ssize_t,
                   j=Py_ssize_t, use_near=bint, d=double, speed=double, limit=double,
                   vobs=double)
    cdef Py_ssize_t _candidates(self, double fx, double fy, double s_max)
    @cython.locals(m=ObstacleArrays, npts=Py_ssize_t, p=Py_ssize_t, q=Py_ssize_t, i=Py_ssize_t,
                   ncand=Py_ssize_t, off=double, r_eff=double, step_t=double, half=double,
                   chord=double, cd=double, sd=double, ux=double, uy=double, hx=double,
                   hy=double, bx=double, by=double, px=double, py=double, t=double,
                   disp=double, vobs=double, d=double, tmp=double)
    cdef double _arc(self, double x, double y, double ch, double sh, double v, double w,
                     double thr, double best)
    @cython.locals(need=double, thr=double)
    cdef bint _admissible(self, double x, double y, double th, double v, double w)
    @cython.locals(v=double, thr=double)
    cdef bint _clear_ahead(self, double x, double y, double th)
    @cython.locals(nv=Py_ssize_t, nw=Py_ssize_t, j=Py_ssize_t, k=Py_ssize_t, i=Py_ssize_t,
                   n=Py_ssize_t, pick=Py_ssize_t, dv=double, dw=double, v_lo=double,
                   v_hi=double, w_lo=double, w_hi=double, lo=double, hi=double, wl=double,
                   v=double, w=double, off=double, cap=double, floor=double, need=double,
                   thr=double, best=double, ex=double, ey=double, hx=double, hy=double,
                   sum_h=double, sum_d=double, sum_vel=double, g=double, g_best=double,
                   two_av=double, two_aw=double, lever=double, pi=double, tau=double,
                   half=double, chord=double, ch=double, sh=double, sn=double, cs=double,
                   tmp=double)
    cdef bint _search(self, double x, double y, double th, double tx, double ty)
