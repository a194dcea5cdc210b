# Declarations for Cython (the code is kinematics.py).
cpdef (double, double) wheel_speeds(double v_mps, double omega_radps, double wheel_radius_m,
                                    double half_track_m, double max_wheel_radps=*)
cpdef (double, double) twist_from_wheel_speeds(double left_radps, double right_radps,
                                               double wheel_radius_m, double half_track_m)
cpdef double wrap_angle(double angle_rad)
