# Types for Cython (the code is recorder.py).
cimport cython

cdef class TraceRecorder:
    cdef public object table, qpos_table, mocap_table
    cdef double[:, :] rows
    cdef double[:, :] qrows
    cdef double[:, :, :] mrows
    cdef public Py_ssize_t nq, nmocap, count, row
    cdef public list events, scans
    cdef public int t_s, x_m, y_m, heading_rad, est_x_m, est_y_m, est_heading_rad
    cdef public int v_cmd_mps, omega_cmd_radps, left_cmd_rpm, right_cmd_rpm
    cdef public int left_rpm, right_rpm, left_counts, right_counts, gyro_radps
    cdef public int force_x, force_y, goal_distance_m, clearance_m, mode

    cpdef begin(self, Py_ssize_t row)
    cpdef put(self, int column, double value)
    @cython.locals(row=Py_ssize_t, i=Py_ssize_t)
    cpdef state(self, double[:] qpos, double[:, :] mocap_pos)
    cpdef event(self, double t_s, str text)
