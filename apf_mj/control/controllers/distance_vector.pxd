# Declarations for Cython (the code is distance_vector.py).
from apf_mj.control.controllers.stop cimport GoalStop
from apf_mj.control.fields cimport ObstacleArrays
from apf_mj.control.interface cimport Controller
from apf_mj.control.perception cimport SensedMap


cdef class DistanceVectorController(Controller):
    cdef double _v_max, _omega_max, _k_r, _eta, _rho0, _d
    cdef GoalStop _stop
    cdef ObstacleArrays _map
    cdef SensedMap _sensed
