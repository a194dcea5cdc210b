# Types for Cython (the code is encoders.py).
cimport cython

@cython.locals(half=cython.longlong, full=cython.longlong, r=cython.longlong)
cpdef long long wrap_counts(long long counts, int bits)
cpdef long long count_delta(long long new, long long old, int bits)
@cython.locals(edges=cython.longlong)
cpdef long long encoder_counts(double angle_rad, int bits, long long offset_counts=*,
                               int counts_per_rev=*)
