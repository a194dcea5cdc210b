# Types for Cython (the code is command.py).
cimport cython
from apf_mj.control cimport fields
from apf_mj.sim cimport actuators, kinematics
from apf_mj.control.interface cimport Command

@cython.locals(f=double)
cpdef double number(object value, str name)

cdef class CommandAdapter:
    cdef public double wheel_radius_m, half_track_m, top_wheel_radps, unit_radps
    cdef public int limit_units
    cdef public dict modes
    cdef public double v_mps, omega_radps, force_x, force_y
    cdef public int units_left, units_right, mode_code
    cdef public tuple events
    cdef public bint done

    @cython.locals(v=double, omega=double, left=double, right=double, c=Command)
    cpdef apply(self, object cmd)
    cdef int _mode_code(self, object mode) except? -1
    cdef tuple _events(self, object events)
