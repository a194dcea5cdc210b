# Types for Cython (the code is perception.py).
cdef class SensedMap:
    cdef public double spacing_m
    cdef public tuple points
    cdef public bint active
    cdef object _known
    cdef tuple _joined
    cpdef update(self, tuple known, scan, pose)
