# Declarations for Cython (the code is metrics.py).
from apf_mj.fields cimport ObstacleArrays

cpdef double footprint_clearance(double x_m, double y_m, double footprint_radius_m,
                                 ObstacleArrays m)
