# Types for Cython (the code is simulation.py).
cimport cython
from apf_mj.control.fields cimport ObstacleArrays
from apf_mj.control.interface cimport Observation
from apf_mj.sim cimport actuators, metrics
from apf_mj.sim.command cimport CommandAdapter
from apf_mj.sim.metrics cimport ContactMonitor
from apf_mj.sim.monitors cimport ClearanceMonitor, FloorMonitor, StuckMonitor, WarningMonitor
from apf_mj.sim.odometry cimport Odometry
from apf_mj.sim.recorder cimport TraceRecorder
from apf_mj.sim.sensors.suite cimport Sensors

cdef object _pose(double x, double y, double heading)
cdef object _moved(Py_ssize_t obstacle_index, double x, double y, double vx, double vy,
                   double radius)

cdef class Step:
    cdef readonly object observation, failure
    cdef readonly bint done

@cython.locals(step=Step)
cdef Step _step(object observation, bint done, object failure)

cdef class Simulation:
    cdef readonly object world, model, config, scenario, controller, data, task, failure
    cdef readonly tuple monitors
    cdef public object controller_exception
    cdef readonly bint controller_given, done, arrived, known
    cdef readonly Py_ssize_t row, nsub, n_ticks, target_i, last_target
    cdef readonly double dt_phys, ctrl_dt, arrived_at
    cdef readonly Sensors sensors
    cdef readonly Odometry odometry
    cdef readonly CommandAdapter adapter
    cdef readonly ContactMonitor contacts
    cdef readonly ClearanceMonitor clearance
    cdef readonly FloorMonitor floor
    cdef readonly StuckMonitor stuck
    cdef readonly WarningMonitor warnings
    cdef readonly TraceRecorder recorder
    cdef readonly ObstacleArrays truth_obstacles
    cdef object _data, _result, h, targets, target, base_map, obstacles_now, ahead
    cdef list movers, map_radius
    cdef tuple tick_events
    cdef Py_ssize_t qpos_adr, left_dof, right_dof, left_actuator, right_actuator
    cdef double[:] qpos
    cdef double[:] qvel
    cdef double[:] ctrl
    cdef double[:, :] mocap
    cdef double goal_x, goal_y, x, y, yaw, unit_radps, unit_rpm, fine_margin, clear, settle_s
    cdef double target_x, target_y, target_tolerance
    cdef double goal_tolerance
    cdef bint must_stop
    cdef object mj_step
    cdef double _wall_start

    @cython.locals(a=Py_ssize_t, q=double[:])
    cdef (double, double, double) _true_pose(self)
    @cython.locals(row=Py_ssize_t, t=double, x=double, y=double, yaw=double,
               obs=Observation, sensors=Sensors, odometry=Odometry)
    cdef object _observe(self)
    cdef _move_walkers(self, double t)
    cdef _aim(self, object target)
    cdef _advance_route(self, double ex, double ey)
    @cython.locals(t=double, adapter=CommandAdapter)
    cpdef Step step(self, object command)
    @cython.locals(r=TraceRecorder, adapter=CommandAdapter, sensors=Sensors, odometry=Odometry)
    cdef _record(self, double t)
    @cython.locals(wl=double, wr=double)
    cdef bint _judge(self, double t) except -1
    @cython.locals(k=int, t_k=double, x=double, y=double, yaw=double, mocap=Py_ssize_t)
    cdef _act(self, double t)
