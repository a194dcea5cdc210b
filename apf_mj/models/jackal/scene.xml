<!-- A floor and a light around jackal, to open in `python -m mujoco.viewer`. Scenario worlds
     are composed in apf_mj/sim/scene.py with the same floor and lights plus the scenario's obstacles. -->
<mujoco model="jackal scene">
  <include file="robot.xml"/>

  <statistic center="0 0 0.12" extent="1.2"/>

  <visual>
    <headlight diffuse="0.6 0.6 0.6" ambient="0.3 0.3 0.3" specular="0 0 0"/>
    <global azimuth="120" elevation="-25"/>
  </visual>

  <asset>
    <texture name="skybox" type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0"
             width="512" height="3072"/>
    <texture name="floor_texture" type="2d" builtin="checker" mark="edge" rgb1="0.55 0.45 0.4"
             rgb2="0.5 0.4 0.35" markrgb="0.8 0.8 0.8" width="300" height="300"/>
    <material name="floor_material" texture="floor_texture" texuniform="true" texrepeat="4 4"
              reflectance="0.05"/>
  </asset>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="floor_material"
          friction="1.0 0.005 0.0001"/>
  </worldbody>
</mujoco>
