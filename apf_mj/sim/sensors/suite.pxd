# Types for Cython (the code is suite.py).
cimport cython
from apf_mj.sim cimport kinematics
from apf_mj.sim.sensors cimport encoders
from apf_mj.sim.sensors.gyro cimport Gyro

cdef class Sensors:
    cdef public Gyro gyro
    cdef public int bits, counts_per_rev
    cdef public long long offset_left, offset_right, left_counts, right_counts
    cdef public Py_ssize_t left_qpos, right_qpos, gyro_adr
    cdef public double ctrl_dt_s, gyro_radps, yaw_prev
    cdef public object lidar, scan
    cdef public int delay_ticks
    cdef object _late
    cdef double[:] qpos

    cpdef start(self, object data, double yaw)
    @cython.locals(rate=double)
    cpdef read(self, object data, Py_ssize_t row, double yaw, double t_s, object truth)
    cpdef object take_scan(self, object data, Py_ssize_t row, double t_s, object truth)
    cdef _encoders(self, object data)
    cdef _delay(self)
