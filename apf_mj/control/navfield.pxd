# Types for Cython (the code is navfield.py).
cimport cython
from apf_mj.control cimport fields
from apf_mj.control.fields cimport ObstacleArrays

@cython.locals(i=Py_ssize_t, r=Py_ssize_t, c=Py_ssize_t, r0=Py_ssize_t, r1=Py_ssize_t,
               c0=Py_ssize_t, c1=Py_ssize_t, d=double, ext=double, px=double, py=double,
               x0=double, y0=double, h=double, cap=double, out=double[:, :], ny=Py_ssize_t,
               nx=Py_ssize_t, ox=double, oy=double, rad=double, hx=double, hy=double,
               cs=double, sn=double)
cpdef object clearance_grid(ObstacleArrays m, frame, double cap_m)
