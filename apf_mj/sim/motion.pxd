# Declarations for Cython (the code is motion.py).
cdef class PathWalker:
    cdef list _xs, _ys, _cum
    cdef double _length
    cdef public double speed_mps, start_time_s
    cdef public str mode
    cpdef double distance_at(self, double t_s)
    cpdef tuple state(self, double t_s)
