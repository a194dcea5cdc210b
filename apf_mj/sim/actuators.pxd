# Declarations for Cython (the code is actuators.py).
cpdef int quantize_units(double radps, double unit_radps, int limit_units)
cpdef double present_rpm(double radps, double unit_radps, double unit_rpm)
