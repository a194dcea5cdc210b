<!--
  jackal: a Clearpath Jackal-like skid-steer, the robot of the BARN challenge. Four wheels, two
  per side; the two wheels of a side are driven by one motor (Clearpath: "In reality, Jackal has
  only two motors, one per side", jackal_description/urdf/jackal.urdf.xacro; its low-level
  command jackal_msgs/Drive holds two drivers, LEFT and RIGHT, in rad/s of the wheels).

  Frame: x forward, y left, z up; the base frame sits at wheel-centre height, midway between
  the four wheels (the middle of the wheelbase and of the track). Units: SI (m, kg, s, rad, N,
  N m). Heights above the floor h: base-frame z = h - 0.098.

  Sources of every number ("URDF": Clearpath's jackal_description/urdf/jackal.urdf.xacro;
  "spec": Clearpath's published Jackal specifications; "estimate": an engineering estimate,
  not a published value; the README beside this file has the links):
    wheel radius 0.098 m, wheel width 0.040 m ................................. URDF, spec
    wheelbase 0.262 m (wheels at x = +-0.131), track 0.37559 m (y = +-0.187795) ..... URDF
    chassis 0.420 x 0.310 x 0.184 m, its bottom 0.0345 m below the wheel axles ....... URDF
      (so it stands 0.0635 m above the floor and its top 0.2475 m: the spec's 250 mm)
    outside 0.508 x 0.430 m over the bumpers/fenders (front and rear, each 0.044 m deep and as
      wide as the robot), the wheels inside them (0.4156 m over the tyres) ............ spec
    mass 17 kg: 4 wheels of 0.477 kg (URDF) and the chassis 15.092 kg, the spec's 17 kg less
      the wheels (the URDF's chassis is 16.523 kg: the spec is used); chassis inertia the URDF's
      scaled by 15.092 / 16.523; its centre of mass 0.067 m above base_link (URDF) on the
      middle of the wheelbase. The URDF puts it 0.012 m ahead (and 0.002 m left): dropped, a
      modelling choice. With it the front tyres carry 9 % more than the rear, the turning
      centre moves, and the effective track of a spin and that of a circle differ by 4 %
      (measured); centred, they agree within 1 % (tests/test_jackal_model.py) ..... spec, URDF
    wheel inertia 0.0024 kg m^2 about the axle, 0.0013 about the others ............. URDF
    top speed 2.0 m/s, so 2.0 / 0.098 = 20.408 rad/s at the wheels ........... spec (and
      jackal_control/config/control.yaml: linear max_velocity 2.0 m/s, angular 4.0 rad/s)
    drive (one per side, both wheels of the side chained to it): the motor
      jackal_dc_geared_24v of apf_mj/sim/motors.py (docs/motors.md), a geared DC motor with a
      velocity controller ..................................................... estimate
      no-load speed 20.408 rad/s at the wheels: the top speed (spec)
      torque limit ("stall torque") 18 N m per side at the wheels. A skid-steer needs torque to
        turn: spinning in place drags every tyre sideways, and with the weight equal on the four
        tyres each side needs mu m g r a / (2 sqrt(a^2 + b^2))
        = 1 * 17 * 9.81 * 0.098 * 0.131 / (2 * 0.2290) = 4.7 N m on carpet (mu = 1)
        (docs/robots.md); on the motor line 18 (1 - w / 20.408) >= 4.7 N m up to
        w = 15.1 rad/s, a spin of 5.3 rad/s (measured), past jackal_control's 4.0 rad/s, and
        at 1.5 m/s the outer wheel still has the torque to turn. Straight ahead the stall
        torque (2 * 18 / 0.098 = 367 N) exceeds the traction mu m g = 167 N: a skid-steer's
        drives are sized for turning, so a hard start spins the wheels. The peak power,
        18 * 20.408 / 4 = 92 W a side, is that of a motor of about 100-150 W
      back-EMF: damping of the driven wheel's joint = stall torque / no-load speed
        = 18 / 20.408 = 0.882 N m s/rad
      reflected rotor inertia: armature = J_rotor N^2 = 6e-5 kg m^2 * 20.5^2 = 0.025215 kg m^2
        (a 24 V motor turning about 420 rad/s with no load, geared 20.5:1)
      velocity unit 0.01 rev/min (the drive takes float rad/s, jackal_msgs/Drive) and a limit
        of 19488 units = 194.88 rev/min = 20.4078 rad/s, the top speed (1.99996 m/s)
      velocity loop: command filter 0.02 s and a proportional gain kv = 10 N m s/rad with
        back-EMF feed-forward, as every shipped motor (docs/motors.md): the loop's own time
        constant armature / (kv + c) = 0.025215 / 10.882 = 2.3 ms; bandwidth on the floor
        (kv + c) / J_eff = 10.9 / 0.111 = 98 rad/s (J_eff per side: the armature, two wheels
        and half the robot's mass times r^2). The tyres' scrub costs a spin 4.7 / 10.9 =
        0.43 rad/s of wheel speed (the loop is proportional): the wheels run under their
        command while turning, which the encoders report
    the chain: each rear wheel's joint held to its side's front (driven) wheel by a joint
      equality 1:1 (polycoef 0 1 0 0 0), stiff (solref 0.01 = two 0.005 s steps) ...... URDF
      (two motors, one per side), modelling choice (an equality rather than a tendon: the
      wheels of a side cannot turn apart, as a chain or gears hold them); the driven wheel
      carries the motor (damping, armature), the chained one none
    tyres collide as thin ellipsoids (radius 0.098 m, 4 mm wide) on the tyre's mid-plane, the
      40 mm tread being visual only: one contact point each under the axle, as ddmr_xl430's;
      friction 1.0 0.005 0.0001, priority 1 (the run's floor friction is written into every
      tyre, apf_mj/sim/scene.py configure) ............................... modelling choice
    the tyres' contact softness: solimp 0 0.95 0.002 (the impedance rising from 0 over the
      first 2 mm of penetration) and impratio 50. A rigid body on four stiff point contacts
      skidding round a turn hops: each tyre's friction, applied below the centre of mass,
      presses load onto the tyres of one diagonal, and with the ddmr_xl430's stiff contacts
      (solimp 0.95 0.99 0.001) the Jackal spun in place with its tyres off the floor 80 % of
      the time at any time step. Soft at first touch, the tyres damp it (as a tyre's
      compliance does): no hop at any spin up to floor friction 1.3 (measured; above 1.5 fast
      spins chatter again). Soft contacts settle 1 mm deep; the tyres' contact margin of
      1 mm (margin 0.001: the contact acts from 1 mm off the floor) lets them settle in the
      margin instead, so they rest on the floor at their radius and roll on 0.098 m (without
      it the Jackal sank 1 mm and drove 0.5 % under Eq. 7, its odometry overcounting).
      impratio 50 (10 for the other robots) keeps the softer contacts from creeping: a
      sideways push of a fifth of the friction limit moves the robot 0.12 mm in
      2 s ................................................................ modelling choice
    effective track 0.556 m (the numeric effective_track_m): measured by the spin test of
      apf_mj/tools/spin.py (measure_effective_track: 10 rad/s at the wheels, friction 1;
      0.556-0.557 from 3 to 20 rad/s and for friction 0.3-1.3); Coulomb friction on
      four equally loaded tyres predicts 2 (a^2 + b^2) / b = 0.558 m, 1.49 times the track,
      and Clearpath's own controller turns the Jackal with wheel_separation_multiplier 1.5
      (jackal_control/config/control.yaml) ........................................ measured
    lidar: a 2D scanner on the front accessory mount (URDF: front_mount, 0.120 m ahead of the
      middle, on the chassis top), its beams 0.06 m above the plate: h = 0.3075 m;
      BARN's Jackal scans 270 degrees (a scenario sets sensors.lidar.fov_deg = 270) ... URDF,
                                                                               estimate (height)
    contacts of the chassis and the bumpers: solref 0.005 and solimp as ddmr_xl430
-->
<mujoco model="jackal">
  <compiler angle="radian" autolimits="true"/>

  <option timestep="0.005" integrator="implicitfast" cone="elliptic" impratio="50"/>

  <default>
    <default class="jackal">
      <geom contype="1" conaffinity="1" condim="3" solref="0.005 1" solimp="0.95 0.99 0.001"/>
      <default class="visual">
        <geom contype="0" conaffinity="0" group="2" density="0"/>
      </default>
      <default class="structure">
        <!-- collidable chassis parts: their mass is in the base's <inertial> -->
        <geom mass="0" material="chassis_material"/>
      </default>
      <default class="wheel">
        <!-- a chained (rear) wheel: free on its bearing, held to the driven wheel by the chain -->
        <joint type="hinge" axis="0 1 0" damping="0" armature="0" frictionloss="0"/>
        <!-- the tyre collides as a thin ellipsoid on its mid-plane (see the header) -->
        <geom type="ellipsoid" size="0.098 0.098 0.002" euler="1.5707963267948966 0 0"
              priority="1" friction="1.0 0.005 0.0001" condim="3" mass="0"
              solimp="0 0.95 0.002" margin="0.001"
              material="tyre_material"/>
        <default class="driven_wheel">
          <!-- the motor's back-EMF line (damping) and its rotor (armature) -->
          <joint damping="0.882" armature="0.025215"/>
        </default>
      </default>
      <default class="tread">
        <geom type="cylinder" size="0.098 0.02" euler="1.5707963267948966 0 0" contype="0"
              conaffinity="0" group="2" density="0" material="tyre_material"/>
      </default>
      <default class="chain">
        <equality solref="0.01 1" solimp="0.95 0.99 0.001"/>
      </default>
      <default class="motor">
        <general dyntype="filterexact" dynprm="0.02" actearly="true"
                 gaintype="fixed" gainprm="10.882" biastype="affine" biasprm="0 0 -10"
                 ctrlrange="-20.407785877719295 20.407785877719295" forcerange="-18 18"/>
      </default>
    </default>
  </default>

  <custom>
    <!-- the drive (apf_mj/sim/motors.py, docs/motors.md): its command unit and limit, 19488 x
         0.01 rev/min = 20.408 rad/s = 2.0 m/s, and its servo, as the actuators below -->
    <text name="motor" data="jackal_dc_geared_24v"/>
    <!-- the track the skid-steer turns as if it had (the spin test; the header) -->
    <numeric name="effective_track_m" data="0.556"/>
  </custom>

  <asset>
    <material name="chassis_material" rgba="0.2 0.2 0.2 1"/>
    <material name="fender_material" rgba="0.85 0.75 0.05 1"/>
    <material name="tyre_material" rgba="0.1 0.1 0.1 1"/>
    <material name="plate_material" rgba="0.35 0.35 0.38 1"/>
    <material name="lidar_material" rgba="0.12 0.12 0.14 1"/>
  </asset>

  <worldbody>
    <body name="base" pos="0 0 0.098" childclass="jackal">
      <freejoint name="base_freejoint"/>
      <inertial pos="0 0 0.0325" mass="15.092" diaginertia="0.2864 0.3582 0.4097"/>
      <geom name="chassis" class="structure" type="box" size="0.21 0.155 0.092"
            pos="0 0 0.0575"/>
      <geom name="front_fender" class="structure" type="box" size="0.022 0.215 0.04"
            pos="0.232 0 0.06" material="fender_material"/>
      <geom name="rear_fender" class="structure" type="box" size="0.022 0.215 0.04"
            pos="-0.232 0 0.06" material="fender_material"/>
      <geom name="left_wheel_arch" class="visual" type="box" size="0.21 0.022 0.006"
            pos="0 0.193 0.104" material="fender_material"/>
      <geom name="right_wheel_arch" class="visual" type="box" size="0.21 0.022 0.006"
            pos="0 -0.193 0.104" material="fender_material"/>
      <geom name="top_plate" class="visual" type="box" size="0.2 0.15 0.003"
            pos="0 0 0.1525" material="plate_material"/>
      <site name="imu" pos="0 0 0.03" size="0.005"/>
      <!-- the 2D lidar on the front mount: its housing, and the site it scans from -->
      <geom name="lidar_housing" class="visual" type="cylinder" size="0.025 0.03"
            pos="0.12 0 0.1795" material="lidar_material"/>
      <site name="lidar" pos="0.12 0 0.2095" size="0.005"/>

      <body name="left_wheel_link" pos="0.131 0.187795 0">
        <inertial pos="0 0 0" mass="0.477" diaginertia="0.0013 0.0024 0.0013"/>
        <joint name="left_wheel" class="driven_wheel"/>
        <geom name="left_wheel_tire" class="wheel"/>
        <geom name="left_wheel_tread" class="tread"/>
      </body>
      <body name="left_wheel_rear_link" pos="-0.131 0.187795 0">
        <inertial pos="0 0 0" mass="0.477" diaginertia="0.0013 0.0024 0.0013"/>
        <joint name="left_wheel_rear" class="wheel"/>
        <geom name="left_wheel_rear_tire" class="wheel"/>
        <geom name="left_wheel_rear_tread" class="tread"/>
      </body>
      <body name="right_wheel_link" pos="0.131 -0.187795 0">
        <inertial pos="0 0 0" mass="0.477" diaginertia="0.0013 0.0024 0.0013"/>
        <joint name="right_wheel" class="driven_wheel"/>
        <geom name="right_wheel_tire" class="wheel"/>
        <geom name="right_wheel_tread" class="tread"/>
      </body>
      <body name="right_wheel_rear_link" pos="-0.131 -0.187795 0">
        <inertial pos="0 0 0" mass="0.477" diaginertia="0.0013 0.0024 0.0013"/>
        <joint name="right_wheel_rear" class="wheel"/>
        <geom name="right_wheel_rear_tire" class="wheel"/>
        <geom name="right_wheel_rear_tread" class="tread"/>
      </body>
    </body>
  </worldbody>

  <contact>
    <exclude name="exclude_base_left_wheel" body1="base" body2="left_wheel_link"/>
    <exclude name="exclude_base_left_wheel_rear" body1="base" body2="left_wheel_rear_link"/>
    <exclude name="exclude_base_right_wheel" body1="base" body2="right_wheel_link"/>
    <exclude name="exclude_base_right_wheel_rear" body1="base" body2="right_wheel_rear_link"/>
  </contact>

  <equality>
    <joint name="left_chain" class="chain" joint1="left_wheel_rear" joint2="left_wheel"
           polycoef="0 1 0 0 0"/>
    <joint name="right_chain" class="chain" joint1="right_wheel_rear" joint2="right_wheel"
           polycoef="0 1 0 0 0"/>
  </equality>

  <actuator>
    <general name="left_servo" class="motor" joint="left_wheel"/>
    <general name="right_servo" class="motor" joint="right_wheel"/>
  </actuator>

  <sensor>
    <gyro name="gyro" site="imu"/>
  </sensor>
</mujoco>
