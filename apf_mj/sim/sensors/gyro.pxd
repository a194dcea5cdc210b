# Types for Cython (the code is gyro.py).
cdef class Gyro:
    cdef public double noise_std_radps, bias_radps
    cdef object _rng
    cdef list _buffer
    cdef Py_ssize_t _index
    cpdef double read(self, double true_rate_radps)
