# Types for Cython (the code is driver.py).
from apf_mj.sim.simulation cimport Simulation

cpdef object run_simulation(Simulation sim, object controller=*, object on_tick=*,
                            object heartbeat=*)
