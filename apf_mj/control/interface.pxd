# Types for Cython (the code is interface.py).
cdef class Observation:
    cdef readonly double t_s, gyro_radps
    cdef readonly object pose_est, encoder_counts, target, obstacles, scan

cdef class Command:
    cdef readonly object v_mps, omega_radps, left_radps, right_radps, mode, force_xy, events
    cdef readonly object done

cdef class Controller:
    cdef public object params, task
