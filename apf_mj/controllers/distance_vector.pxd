# Declarations for Cython (the code is distance_vector.py).
from apf_mj.controllers.stop cimport GoalStop
from apf_mj.fields cimport ObstacleArrays
from apf_mj.interface cimport Controller
from apf_mj.perception cimport SensedMap


cdef class DistanceVectorController(Controller):
    cdef double _v_max, _omega_max, _k_r, _eta, _rho0, _d
    cdef GoalStop _stop
    cdef ObstacleArrays _map
    cdef SensedMap _sensed
