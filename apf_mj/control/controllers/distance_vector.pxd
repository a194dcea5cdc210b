# Types for Cython (the code is distance_vector.py).
cimport cython
from apf_mj.control cimport fields
from apf_mj.control.controllers.stop cimport GoalStop
from apf_mj.control.fields cimport ObstacleArrays
from apf_mj.control.interface cimport Command, Controller, Observation
from apf_mj.control.perception cimport SensedMap


cdef class DistanceVectorController(Controller):
    cdef double _v_max, _omega_max, _k_r, _eta, _rho0, _d
    cdef GoalStop _stop
    cdef ObstacleArrays _map
    cdef SensedMap _sensed
    @cython.locals(x=double, y=double, heading=double, dgx=double, dgy=double, dg=double,
                   px=double, py=double, resx=double, resy=double, res=double, v=double,
                   omega=double, d=double, stop=GoalStop, m=ObstacleArrays)
    cpdef step(self, Observation obs)
