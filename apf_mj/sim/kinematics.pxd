# Types for Cython (the code is kinematics.py).
cimport cython

@cython.locals(right=double, left=double, fastest=double, scale=double, overflow=bint)
cpdef (double, double) wheel_speeds(double v_mps, double omega_radps, double wheel_radius_m,
                                    double half_track_m, double max_wheel_radps=*)
@cython.locals(v=double, omega=double)
cpdef (double, double) twist_from_wheel_speeds(double left_radps, double right_radps,
                                               double wheel_radius_m, double half_track_m)
@cython.locals(wrapped=double)
cpdef double wrap_angle(double angle_rad)
