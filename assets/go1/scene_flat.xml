<!-- Flat-ground test scene for the Trailblaze Go1-like robot: go1.xml plus a floor and a light. -->
<mujoco model="go1_scene_flat">
  <include file="go1.xml"/>

  <worldbody>
    <light name="sun" pos="0 0 3" dir="0 0 -1" directional="true"/>
    <!-- floor: contype 2 (floor bit), conaffinity 0: touches only robot feet (conaffinity 3). -->
    <geom name="floor" type="plane" size="0 0 0.05" contype="2" conaffinity="0" group="0"
          friction="1.0 0.02 0.01" rgba="0.5 0.55 0.5 1"/>
  </worldbody>
</mujoco>
