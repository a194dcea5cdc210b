# Declarations for Cython (the code is fields.py).
cdef class ObstacleArrays:
    cdef public object xs, ys, rs
    cdef double[:] _xs, _ys, _rs
    cdef object _seen
    cpdef follow(self, obstacles)
    cpdef move(self, Py_ssize_t index, double x_m, double y_m)

cpdef (double, double, double) obstacle_sum(
    double x, double y, ObstacleArrays m, int law, double gain, double reach_m,
    double gx, double gy, bint has_goal, bint vortex)
