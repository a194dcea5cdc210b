# Types for Cython (the code is motion.py).
cimport cython

cdef class PathWalker:
    cdef list _xs, _ys, _cum
    cdef double _length
    cdef public double speed_mps, start_time_s
    cdef public str mode
    cpdef double distance_at(self, double t_s)
    @cython.locals(s=double, walked=double, seg=double, f=double, dx=double, dy=double,
                   x=double, y=double, k=double, sign=double, i=Py_ssize_t, n=Py_ssize_t,
                   cum=list, xs=list, ys=list)
    cpdef tuple state(self, double t_s)
