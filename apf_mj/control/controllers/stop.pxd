# Types for Cython (the code is stop.py).
cdef class GoalStop:
    cdef public double stop_fraction, stop_radius_m
    cdef double _active
    cdef public bint arrived
    cdef bint _announce
    cdef public Py_ssize_t target_index
    cpdef bint new_target(self, target)
    cpdef bint arrives(self, double distance_m)
    cpdef command(self, tuple force_xy)
