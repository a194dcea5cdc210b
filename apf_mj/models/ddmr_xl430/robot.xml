<!--
  ddmr_xl430: a TurtleBot-sized differential-drive robot with two Dynamixel XL430-W250-T wheel
  servos and two ball casters (front and back), the platform of paper B.

  Frame: x forward, y left, z up; the base frame sits on the wheel axle, midway between the wheels.
  Units: SI (m, kg, s, rad, N, N m).

  Sources of every number (see also apf_mj/sim/actuators.py, which checks this file against them):
    wheel diameter 0.068 m, wheel separation 0.163 m ................ paper B, Sec. 3
    base about 1 kg in all, box-like 0.16 x 0.13 m chassis ............ TurtleBot3 Burger (~1 kg)
    XL430-W250-T at 11.1 V: stall torque 1.4 N m, no-load 57 rev/min,
      gear ratio 258.5:1, velocity unit 0.229 rev/min, limit 265 units ... ROBOTIS e-Manual
    back-EMF: joint damping = stall torque / no-load speed
              = 1.4 / (57 * 2 pi / 60) = 0.2345 N m s/rad ............ DC-motor line
    reflected rotor inertia: armature = J_rotor * N^2
              = 7.5e-8 kg m^2 * 258.5^2 = 0.005 kg m^2 ................ estimate for the XL430's
              cored motor (J_rotor is not published); an order-of-magnitude figure
    tyres collide as thin ellipsoids (radius 0.034 m, 4 mm wide) on the tyre's mid-plane, the
      18 mm tread being visual only: an ellipsoid touches the floor at one point under the axle,
      whereas MuJoCo puts a cylinder's floor contacts on its two rim edges, whose scrub biases
      turning (circles too large, spins too slow); one contact also costs the solver less . modelling
    servo loop: command filter time constant 0.015 s and a proportional velocity gain
              kv = 2.0 N m s/rad with back-EMF feed-forward ............ modelling choice that
              reproduces a fast, stiff velocity mode; see apf_mj/sim/actuators.py
-->
<mujoco model="ddmr_xl430">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.005" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="ddmr_xl430">
      <geom contype="1" conaffinity="1" condim="3" solref="0.005 1" solimp="0.95 0.99 0.001"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="wheel">
        <joint type="hinge" axis="0 1 0" damping="0.2345" armature="0.005" frictionloss="0"/>
        <!-- the tyre collides as a thin ellipsoid on its mid-plane (see the header); the full
             18 mm tread is the visual geom beside it -->
        <geom type="ellipsoid" size="0.034 0.034 0.002" euler="1.5707963267948966 0 0" priority="1"
              friction="1.0 0.005 0.0001" condim="3" rgba="0.1 0.1 0.1 1" mass="0.05"/>
      </default>
      <default class="caster">
        <geom type="sphere" size="0.01" priority="1" condim="1" friction="0 0 0" solref="0.02 1"
              rgba="0.75 0.75 0.75 1" mass="0.01"/>
      </default>
      <default class="servo">
        <general dyntype="filterexact" dynprm="0.015" actearly="true"
                 gaintype="fixed" gainprm="2.2345" biastype="affine" biasprm="0 0 -2.0"
                 ctrlrange="-6.355 6.355" forcerange="-1.4 1.4"/>
      </default>
    </default>
  </default>

  <custom>
    <!-- the wheel motor (apf_mj/sim/motors.py, docs/motors.md): the actuators below are its servo -->
    <text name="motor" data="xl430_w250_11v1"/>
    <!-- the XL430's Goal/Present Velocity unit and its Velocity Limit register default -->
    <numeric name="servo_velocity_unit_rpm" data="0.229"/>
    <numeric name="servo_velocity_limit_units" data="265"/>
  </custom>

  <asset>
    <material name="chassis_material" rgba="0.25 0.25 0.28 1"/>
    <material name="tyre_material" rgba="0.1 0.1 0.1 1"/>
    <material name="deck_material" rgba="0.15 0.35 0.2 1"/>
    <material name="hub_material" rgba="0.85 0.85 0.85 1"/>
    <material name="marker_material" rgba="0.95 0.6 0.1 1"/>
  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.034" childclass="ddmr_xl430">
      <freejoint name="base_freejoint"/>
      <inertial pos="0 0 0.02" mass="0.83" diaginertia="0.0019 0.0025 0.0030"/>
      <geom name="chassis" type="box" size="0.08 0.065 0.025" pos="0 0 0.02"
            material="chassis_material" mass="0"/>
      <geom name="deck" class="visual" type="cylinder" size="0.07 0.004" pos="0 0 0.05"
            material="deck_material"/>
      <geom name="heading_marker" class="visual" type="box" size="0.02 0.005 0.002"
            pos="0.055 0 0.056" material="marker_material"/>
      <site name="imu" pos="0 0 0.03" size="0.005"/>
      <!-- the 2D lidar (an LDS-01 on a TurtleBot3 Burger): its housing, and the site it scans
           from, above every other part of the robot -->
      <geom name="lidar_housing" class="visual" type="cylinder" size="0.035 0.0125"
            pos="-0.02 0 0.0665" rgba="0.1 0.1 0.1 1"/>
      <site name="lidar" pos="-0.02 0 0.075" size="0.005"/>
      <geom name="front_caster" class="caster" pos="0.065 0 -0.024"/>
      <geom name="rear_caster" class="caster" pos="-0.065 0 -0.024"/>

      <body name="left_wheel_link" pos="0 0.0815 0">
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_wheel_tire" class="wheel"/>
        <geom name="left_wheel_tread" class="visual" type="cylinder" size="0.034 0.009"
              euler="1.5707963267948966 0 0" material="tyre_material"/>
        <geom name="left_wheel_hub" class="visual" type="box" size="0.025 0.0095 0.004"
              material="hub_material"/>
      </body>
      <body name="right_wheel_link" pos="0 -0.0815 0">
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_wheel_tire" class="wheel"/>
        <geom name="right_wheel_tread" class="visual" type="cylinder" size="0.034 0.009"
              euler="1.5707963267948966 0 0" material="tyre_material"/>
        <geom name="right_wheel_hub" class="visual" type="box" size="0.025 0.0095 0.004"
              material="hub_material"/>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude name="exclude_base_left_wheel" body1="base" body2="left_wheel_link"/>
    <exclude name="exclude_base_right_wheel" body1="base" body2="right_wheel_link"/>
  </contact>

  <actuator>
    <general name="left_servo" class="servo" joint="left_wheel"/>
    <general name="right_servo" class="servo" joint="right_wheel"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
  </sensor>
</mujoco>
