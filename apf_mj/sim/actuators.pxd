# Types for Cython (the code is actuators.py).
cimport cython
from apf_mj.control cimport fields

@cython.locals(scaled=double, units=int)
cpdef int quantize_units(double radps, double unit_radps, int limit_units)
cpdef double present_rpm(double radps, double unit_radps, double unit_rpm)
