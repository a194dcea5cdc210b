<!--
  castor_wmr: paper A's wheeled mobile robot (González-Villela et al., 2004), a small
  forklift-like vehicle (a straddle stacker) with two independently driven rear wheels and one
  free, swivelling front castor that plays no kinematic role.

  Frame: x forward, y left, z up; the base frame sits on the drive-wheel axle, midway between the
  wheels, at wheel-centre height (as in ddmr_xl430). Units: SI (m, kg, s, rad, N, N m).
  Heights below are given above the floor (h) where that reads better; base-frame z = h - 0.075.

  Sources of every number. Paper A gives only the geometry and the speeds; everything marked
  "estimate" is an engineering estimate for a vehicle of this size, not a published value.
    drive-wheel radius r = 0.075 m ........................................ paper A
    b = 0.50 m from each wheel to the symmetry axis (track 1.0 m) ......... paper A
    control point P: d = 0.4 m ahead of the axle on the symmetry axis ..... paper A
    castor ground contact a = 1.0 m ahead of the axle ..................... paper A (a, read as
                                                     the axle-to-castor distance; PAPERS.md)
    v_max = 1 m/s, omega_max about 0.63 rad/s ............................. paper A / the brief;
      wheels must reach (v_max + b omega_max) / r = (1 + 0.5 * 0.63) / 0.075 = 17.5 rad/s
    drive tyre width 0.08 m, so the vehicle is 1.08 m wide over the tyres ....... estimate
    drive tyres collide as thin ellipsoids (0.004 m wide) on the tyre's mid-plane, with the
      full 0.08 m tread as a visual: MuJoCo's cylinder-plane contact puts its points on the two
      rim edges, and with 35 kg on each 0.08 m-wide tyre their scrub slowed every turn (Eq. 7
      circle radius 9 % too large, spin in place 5 % too slow); an ellipsoid touches the floor at
      one point under the axle, so nothing scrubs ........................ modelling choice
    chassis 1.22 m long (x -0.12 .. 1.10) over the straddle nose and forks ...... estimate
    total mass 100 kg: base 94 kg, drive wheels 2 x 2.5 kg, castor 0.6 + 0.4 kg ... estimate
      (a small battery forklift / AGV of 1.2 x 1.1 m); the base's centre of mass is placed so
      the whole robot's lies 0.30 m ahead of the axle, i.e. the castor (at a = 1.0 m) carries
      0.30 / 1.0 = 30 % of the weight and each drive wheel 35 %
    base inertia: a uniform 1.2 x 0.84 x 0.5 m box of 94 kg,
      Ixx = m (w^2 + h^2) / 12 = 7.5, Iyy = m (l^2 + h^2) / 12 = 13.2,
      Izz = m (l^2 + w^2) / 12 = 16.8 kg m^2 .......................... estimate
    castor: swivel axis 1.05 m ahead of the axle, trail 0.05 m (the wheel's contact trails the
      swivel axis by 0.05 m, so it is at a = 1.0 m when driving forward), castor wheel radius
      0.05 m (a 100 mm polyurethane industrial castor), swivel bearing damping
      0.05 N m s/rad, castor-wheel bearing damping 0.001 N m s/rad ...... estimate
    castor contact: a sphere of the wheel's radius, so it touches the floor in one point (no
      scrub torque across the tread to resist the swivel), condim 3, friction 0.8
      (polyurethane on a concrete floor), priority 1 so its contact parameters are its own;
      the per-run floor friction (apf_mj.scene.configure) applies to the drive tyres ... estimate
    drive (per wheel): an industrial velocity-controlled wheel drive, a 24 V motor of about
      150-200 W with a 30:1 gearbox and a current-limited drive ............... estimate
      no-load speed 20 rad/s (191 rev/min) at the wheel: above the 17.5 rad/s needed
      torque limit ("stall torque") 15 N m at the wheel: 2 x 15 / 0.075 = 400 N on 100 kg plus
        the reflected inertia below (about 18.5 kg equivalent) gives 3.4 m/s^2 = 0.34 g at start,
        well inside the traction of 0.35 x 100 kg x 9.81 m/s^2 x mu = 343 mu N per wheel
        (the drive wheels keep their grip for mu >= 0.6)
      back-EMF: joint damping = stall torque / no-load speed = 15 / 20 = 0.75 N m s/rad
      reflected rotor inertia: armature = J_rotor * N^2 = 5e-5 kg m^2 * 30^2 = 0.045 kg m^2
        (J_rotor typical of a 150-200 W motor; N = 30 takes a ~600 rad/s motor to 20 rad/s)
      velocity unit 0.1 rev/min (the resolution of a typical drive's speed register) and a
        velocity limit of 1950 units = 195 rev/min = 20.42 rad/s, just above the no-load speed
        (as the XL430's limit, 60.7 rev/min, is just above its 57 rev/min)
      servo loop: command filter time constant 0.04 s (a drive's speed ramp / loop response,
        30-50 ms) and a proportional velocity gain kv = 20 N m s/rad with back-EMF feed-forward:
        loop bandwidth (kv + c) / J_eff = 20.75 / 0.33 = 63 rad/s (J_eff per wheel = armature +
        wheel + half the vehicle's mass times r^2, about 0.33 kg m^2), so the
        filter sets the response; a 1 N m load torque costs 1 / 20.75 = 0.05 rad/s of speed
        (0.4 % at 1 m/s); with the wheel lifted (J = 0.05 kg m^2) the loop would be stable even
        explicitly for steps up to 2 J / kv = 5 ms ................ modelling choice, as in
                                                                 ddmr_xl430 and apf_mj/sim/actuators.py
    contacts: solref 0.005 (>= 2 time steps at 0.002 s) and solimp as ddmr_xl430
  Measured (tests/test_castor_model.py): 0 to 1 m/s in 0.45 s; straight speed within 0.03 %
  forward and backward, the castor swivelling to trail (0 forward, pi backward) without shimmy;
  Eq. 7 circles within 1-2 %; stable without MuJoCo warnings for time steps 0.0005-0.01 s.
  The footprint radius about the axle centre is 1.13 m (the fork tips at x = 1.10 m).
-->
<mujoco model="castor_wmr">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.005" integrator="implicitfast" cone="elliptic" impratio="10"/>

  <default>
    <default class="castor_wmr">
      <geom contype="1" conaffinity="1" condim="3" solref="0.005 1" solimp="0.95 0.99 0.001"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="structure">
        <!-- collidable chassis parts: their mass is in the base's <inertial> -->
        <geom mass="0" material="chassis_material"/>
      </default>
      <default class="wheel">
        <joint type="hinge" axis="0 1 0" damping="0.75" armature="0.045" frictionloss="0"/>
        <!-- a thin ellipsoid on the tyre's mid-plane: see "drive tyres" above -->
        <geom type="ellipsoid" size="0.075 0.075 0.002" euler="1.5707963267948966 0 0" priority="1"
              friction="1.0 0.005 0.0001" condim="3" rgba="0.1 0.1 0.1 1" mass="2.5"/>
      </default>
      <default class="castor_swivel">
        <joint type="hinge" axis="0 0 1" damping="0.05" armature="0" frictionloss="0"/>
      </default>
      <default class="castor_wheel">
        <joint type="hinge" axis="0 1 0" damping="0.001" armature="0" frictionloss="0"/>
        <geom type="sphere" size="0.05" priority="1" condim="3" friction="0.8 0.005 0.0001"
              group="3" rgba="0.9 0.5 0.1 0.3" mass="0.4"/>
      </default>
      <default class="servo">
        <general dyntype="filterexact" dynprm="0.04" actearly="true"
                 gaintype="fixed" gainprm="20.75" biastype="affine" biasprm="0 0 -20"
                 ctrlrange="-20.420352248333657 20.420352248333657" forcerange="-15 15"/>
      </default>
    </default>
  </default>

  <custom>
    <!-- the wheel drive (apf_mj/sim/motors.py, docs/motors.md): the actuators below are its servo -->
    <text name="motor" data="castor_drive_24v"/>
    <!-- the drive's speed-register resolution and its velocity limit (195 rev/min) -->
    <numeric name="servo_velocity_unit_rpm" data="0.1"/>
    <numeric name="servo_velocity_limit_units" data="1950"/>
  </custom>

  <asset>
    <material name="chassis_material" rgba="0.95 0.7 0.1 1"/>
    <material name="counterweight_material" rgba="0.2 0.2 0.22 1"/>
    <material name="mast_material" rgba="0.3 0.3 0.32 1"/>
    <material name="fork_material" rgba="0.15 0.15 0.15 1"/>
    <material name="tyre_material" rgba="0.1 0.1 0.1 1"/>
    <material name="hub_material" rgba="0.85 0.85 0.85 1"/>
    <material name="marker_material" rgba="0.9 0.15 0.1 1"/>
  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.075" childclass="castor_wmr">
      <freejoint name="base_freejoint"/>
      <!-- x: places the robot's centre of mass 0.30 m ahead of the axle (30 % on the castor) -->
      <inertial pos="0.3083 0 0.2" mass="94" diaginertia="7.5 13.2 16.8"/>
      <!-- rear body (battery, drives, controller): x -0.12 .. 0.50, h 0.04 .. 0.55 -->
      <geom name="chassis" class="structure" type="box" size="0.31 0.42 0.255"
            pos="0.19 0 0.22"/>
      <geom name="counterweight" class="visual" type="box" size="0.061 0.421 0.2"
            pos="-0.061 0 0.2" material="counterweight_material"/>
      <!-- straddle nose carrying the castor: x 0.50 .. 1.10, h 0.12 .. 0.17 -->
      <geom name="nose" class="structure" type="box" size="0.30 0.10 0.025"
            pos="0.80 0 0.07"/>
      <!-- mast: two uprights and two cross-beams, h 0.12 .. 1.50 -->
      <geom name="mast_left" class="visual" type="box" size="0.025 0.03 0.69"
            pos="0.53 0.30 0.735" material="mast_material"/>
      <geom name="mast_right" class="visual" type="box" size="0.025 0.03 0.69"
            pos="0.53 -0.30 0.735" material="mast_material"/>
      <geom name="mast_top" class="visual" type="box" size="0.025 0.33 0.03"
            pos="0.53 0 1.395" material="mast_material"/>
      <geom name="fork_carriage" class="visual" type="box" size="0.015 0.32 0.08"
            pos="0.57 0 0.225" material="mast_material"/>
      <geom name="load_backrest" class="visual" type="box" size="0.01 0.30 0.2"
            pos="0.575 0 0.5" material="mast_material"/>
      <!-- forks in the travel position, above the nose: x 0.585 .. 1.10, h 0.20 .. 0.24 -->
      <geom name="fork_left" class="structure" type="box" size="0.2575 0.05 0.02"
            pos="0.8425 0.22 0.145" material="fork_material"/>
      <geom name="fork_right" class="structure" type="box" size="0.2575 0.05 0.02"
            pos="0.8425 -0.22 0.145" material="fork_material"/>
      <geom name="heading_marker" class="visual" type="box" size="0.08 0.02 0.005"
            pos="0.35 0 0.48" material="marker_material"/>
      <geom name="lidar" class="visual" type="cylinder" size="0.05 0.04" pos="0.0 0 0.515"
            material="counterweight_material"/>
      <site name="imu" pos="0 0 0.1" size="0.01"/>
      <site name="lidar" pos="0 0 0.53" size="0.01"/>
      <!-- paper A's point P (d = 0.4 m) -->
      <site name="control_point" pos="0.4 0 0" size="0.02" rgba="0.1 0.4 0.9 1"/>

      <body name="left_wheel_link" pos="0 0.5 0">
        <joint name="left_wheel" class="wheel"/>
        <geom name="left_wheel_tire" class="wheel"/>
        <geom name="left_wheel_tread" class="visual" type="cylinder" size="0.075 0.04"
              euler="1.5707963267948966 0 0" material="tyre_material"/>
        <geom name="left_wheel_hub" class="visual" type="box" size="0.05 0.041 0.01"
              material="hub_material"/>
      </body>
      <body name="right_wheel_link" pos="0 -0.5 0">
        <joint name="right_wheel" class="wheel"/>
        <geom name="right_wheel_tire" class="wheel"/>
        <geom name="right_wheel_tread" class="visual" type="cylinder" size="0.075 0.04"
              euler="1.5707963267948966 0 0" material="tyre_material"/>
        <geom name="right_wheel_hub" class="visual" type="box" size="0.05 0.041 0.01"
              material="hub_material"/>
      </body>

      <!-- castor: swivel axis at x = 1.05 under the nose (h 0.12); the wheel trails it by 0.05 -->
      <body name="castor_swivel_link" pos="1.05 0 0.045">
        <joint name="castor_swivel" class="castor_swivel"/>
        <inertial pos="-0.02 0 -0.03" mass="0.6" diaginertia="0.0006 0.0006 0.0004"/>
        <geom name="castor_top_plate" class="visual" type="cylinder" size="0.05 0.005"
              pos="0 0 -0.005" material="hub_material"/>
        <geom name="castor_fork_left" class="visual" type="box" size="0.04 0.004 0.035"
              pos="-0.03 0.03 -0.04" material="hub_material"/>
        <geom name="castor_fork_right" class="visual" type="box" size="0.04 0.004 0.035"
              pos="-0.03 -0.03 -0.04" material="hub_material"/>
        <body name="castor_wheel_link" pos="-0.05 0 -0.07">
          <joint name="castor_wheel" class="castor_wheel"/>
          <geom name="castor_wheel_contact" class="castor_wheel"/>
          <geom name="castor_wheel_tread" class="visual" type="cylinder" size="0.05 0.02"
                euler="1.5707963267948966 0 0" rgba="0.85 0.3 0.1 1"/>
        </body>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude name="exclude_base_left_wheel" body1="base" body2="left_wheel_link"/>
    <exclude name="exclude_base_right_wheel" body1="base" body2="right_wheel_link"/>
    <exclude name="exclude_base_castor_swivel" body1="base" body2="castor_swivel_link"/>
    <exclude name="exclude_base_castor_wheel" body1="base" body2="castor_wheel_link"/>
    <exclude name="exclude_castor_swivel_wheel" body1="castor_swivel_link"
             body2="castor_wheel_link"/>
  </contact>

  <actuator>
    <general name="left_servo" class="servo" joint="left_wheel"/>
    <general name="right_servo" class="servo" joint="right_wheel"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
  </sensor>
</mujoco>
