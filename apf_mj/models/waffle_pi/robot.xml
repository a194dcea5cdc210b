<!--
  waffle_pi: a TurtleBot3 Waffle Pi-like differential-drive robot (ROBOTIS): two Dynamixel
  XM430-W210-T wheel servos at 12 V, two ball casters at the back, an LDS-01 2D lidar on top.

  Frame: x forward, y left, z up; the base frame sits on the wheel axle, midway between the
  wheels, at wheel-centre height (0.033 m above the floor). The URDF's base_link lies 0.023 m
  below the axle (0.010 m above the floor): a URDF height z_link is base-frame z = z_link - 0.023.
  Units: SI (m, kg, s, rad, N, N m).

  Sources of every number (README.md beside this file gives them as a table):
    wheel radius 0.033 m, track (wheel separation) 0.287 m ........... turtlebot3_bringup's
      param/waffle_pi.yaml (wheels: radius 0.033, separation 0.287: the robot's own odometry)
      and the OpenCR firmware; the URDF's wheel cylinders have radius 0.033 m and its wheel
      joints sit at y = +-0.144, 0.288 m apart (the 0.287 m of the odometry is used here)
    overall 281 x 306 x 141 mm (L x W x H), 1.8 kg, max translational velocity 0.26 m/s,
      max rotational velocity 1.82 rad/s (104 deg/s) ................. ROBOTIS e-Manual,
      TurtleBot3 specifications (Waffle Pi)
    chassis: the URDF's collision box 0.266 x 0.266 x 0.094 m centred 0.064 m behind the axle,
      its floor 0.010 m above the floor (base_link) ..................... turtlebot3_description,
      turtlebot3_waffle_pi.urdf.xacro
    camera (Raspberry Pi camera) box 0.015 x 0.030 x 0.027 m at the front, reaching 0.0855 m
      ahead of the axle: with the chassis' rear at -0.197 m, 0.2825 m long in all (the 281 mm
      of the specifications) ............................................ the same URDF
    wheels at x 0, y +-0.1435 (the 0.287 m track), tyre 0.018 m wide (0.306 m over the tyres'
      outer faces: the specifications' width) ........................... the same URDF
    ball casters: x -0.177 m, y +-0.064 m ............................... the same URDF (its
      caster links); modelled as 0.010 m frictionless spheres (condim 1, friction 0, priority 1,
      softer contacts than the tyres', as ddmr_xl430's), so they carry load but do not bias
      turning
    LDS-01: scan plane (base_scan) 0.122 m above base_link, 0.064 m behind the axle, so 0.132 m
      above the floor (base-frame z 0.099); its housing a 0.055 m cylinder 0.0315 m tall ..
      the same URDF (scan_joint, base_scan's collision)
    IMU (site imu): 0.068 m above base_link (base-frame z 0.045), over the axle .. the same URDF
    mass 1.8 kg: base 1.70 kg (chassis, battery, boards, the XM430s, the LDS-01, the casters),
      two wheels 0.05 kg each ............................................ the specifications'
      total; the split an estimate (the URDF's links sum to 1.43 kg and put the base's mass on
      the axle, which would leave the casters unloaded)
    base centre of mass at the chassis' centre, 0.064 m behind the axle and 0.058 m above the
      floor: the casters (at 0.177 m) carry 0.064 / 0.177 = 36 % of the weight ..... estimate
    base inertia: a uniform 0.266 x 0.266 x 0.094 m box of 1.70 kg,
      Ixx = Iyy = m (0.266^2 + 0.094^2) / 12 = 0.01128, Izz = m (2 * 0.266^2) / 12 = 0.02005
      kg m^2 ............................................................. estimate
    tyres collide as thin ellipsoids (radius 0.033 m, 4 mm wide) on the tyre's mid-plane, the
      18 mm tread being visual only: one contact under the axle, no rim scrub (ddmr_xl430's
      reasoning, docs/robot.md) ......................................... modelling choice
    motor: xm430_w210_12v (apf_mj/sim/motors.py, docs/motors.md): stall torque 3.0 N m,
      no-load 77 rev/min at 12 V, gear ratio 212.6:1, velocity unit 0.229 rev/min, Velocity
      Limit 330 units (75.57 rev/min = 7.9137 rad/s), 4096 counts per revolution ... ROBOTIS
      e-Manual, XM430-W210-T; the actuators below are apf_mj.sim.motors.apply_motor's servo:
        joint damping  c = 3.0 / (77 * 2 pi / 60) = 0.37205 N m s/rad (back-EMF)
        armature       1.0e-7 * 212.6^2 = 0.0045199 kg m^2 (estimate, docs/motors.md)
        gainprm        kv + c = 1.65 + 0.37205 = 2.02205; biasprm 0 0 -1.65
        dynprm         0.015 s (the loop's first-order response)
        forcerange     +-3.0 N m; ctrlrange +-7.9137 rad/s (the Velocity Limit)
      top wheel speed 7.9137 rad/s (the limit, below the 8.0634 rad/s no-load speed):
        0.2612 m/s and 2 * 0.2612 / 0.287 = 1.820 rad/s, the specifications' 0.26 m/s and
        1.82 rad/s
-->
<mujoco model="waffle_pi">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.005" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="waffle_pi">
      <geom contype="1" conaffinity="1" condim="3" solref="0.005 1" solimp="0.95 0.99 0.001"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="wheel">
        <joint type="hinge" axis="0 1 0" damping="0.3720505" armature="0.004519876"
               frictionloss="0"/>
        <!-- the tyre collides as a thin ellipsoid on its mid-plane (see the header); the full
             18 mm tread is the visual geom beside it -->
        <geom type="ellipsoid" size="0.033 0.033 0.002" euler="1.5707963267948966 0 0" priority="1"
              friction="1.0 0.005 0.0001" condim="3" rgba="0.1 0.1 0.1 1" mass="0.05"/>
      </default>
      <default class="caster">
        <geom type="sphere" size="0.01" priority="1" condim="1" friction="0 0 0" solref="0.02 1"
              rgba="0.75 0.75 0.75 1" mass="0.005"/>
      </default>
      <default class="servo">
        <!-- the XM430-W210-T's servo, as apf_mj.sim.motors.apply_motor writes it -->
        <general dyntype="filterexact" dynprm="0.015" actearly="true"
                 gaintype="fixed" gainprm="2.0220505" biastype="affine" biasprm="0 0 -1.65"
                 ctrlrange="-7.913672 7.913672" forcerange="-3.0 3.0"/>
      </default>
    </default>
  </default>

  <custom>
    <!-- the wheel motor (apf_mj/sim/motors.py, docs/motors.md): the actuators below are its servo -->
    <text name="motor" data="xm430_w210_12v"/>
    <!-- the XM430's Goal/Present Velocity unit and its Velocity Limit register default -->
    <numeric name="servo_velocity_unit_rpm" data="0.229"/>
    <numeric name="servo_velocity_limit_units" data="330"/>
  </custom>

  <asset>
    <material name="chassis_material" rgba="0.3 0.3 0.32 1"/>
    <material name="plate_material" rgba="0.2 0.2 0.22 1"/>
    <material name="tyre_material" rgba="0.1 0.1 0.1 1"/>
    <material name="hub_material" rgba="0.85 0.85 0.85 1"/>
    <material name="lidar_material" rgba="0.12 0.12 0.12 1"/>
    <material name="camera_material" rgba="0.1 0.45 0.2 1"/>
    <material name="marker_material" rgba="0.95 0.6 0.1 1"/>
  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.033" childclass="waffle_pi">
      <freejoint name="base_freejoint"/>
      <inertial pos="-0.064 0 0.025" mass="1.70" diaginertia="0.01128 0.01128 0.02005"/>
      <!-- the URDF's collision box: 0.266 x 0.266 x 0.094 m, 0.010 m above the floor -->
      <geom name="chassis" type="box" size="0.133 0.133 0.047" pos="-0.064 0 0.024"
            material="chassis_material" mass="0"/>
      <geom name="top_plate" class="visual" type="box" size="0.132 0.132 0.002"
            pos="-0.064 0 0.0725" material="plate_material"/>
      <geom name="heading_marker" class="visual" type="box" size="0.02 0.005 0.002"
            pos="0.04 0 0.0755" material="marker_material"/>
      <!-- the Raspberry Pi camera at the front: the robot's 281 mm length -->
      <geom name="camera" type="box" size="0.0075 0.015 0.0135" pos="0.078 0 0.074"
            material="camera_material" mass="0"/>
      <site name="imu" pos="0 0 0.045" size="0.005"/>
      <!-- the LDS-01: its housing, and the site it scans from, 0.132 m above the floor -->
      <geom name="lidar_housing" class="visual" type="cylinder" size="0.055 0.01575"
            pos="-0.049 0 0.0925" material="lidar_material"/>
      <site name="lidar" pos="-0.064 0 0.099" size="0.005"/>
      <geom name="left_caster" class="caster" pos="-0.177 0.064 -0.023"/>
      <geom name="right_caster" class="caster" pos="-0.177 -0.064 -0.023"/>

      <body name="left_wheel_link" pos="0 0.1435 0">
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_wheel_tire" class="wheel"/>
        <geom name="left_wheel_tread" class="visual" type="cylinder" size="0.033 0.009"
              euler="1.5707963267948966 0 0" material="tyre_material"/>
        <geom name="left_wheel_hub" class="visual" type="box" size="0.024 0.0095 0.004"
              material="hub_material"/>
      </body>
      <body name="right_wheel_link" pos="0 -0.1435 0">
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_wheel_tire" class="wheel"/>
        <geom name="right_wheel_tread" class="visual" type="cylinder" size="0.033 0.009"
              euler="1.5707963267948966 0 0" material="tyre_material"/>
        <geom name="right_wheel_hub" class="visual" type="box" size="0.024 0.0095 0.004"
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
