<!-- The simulated site: pool with the soil heightfield, truck on its scale, LiDAR mount and
     lights around the excavator. The machine itself comes from excavator.urdf: autodig compiles
     the URDF with MuJoCo, saves it as excavator.mjcf.xml next to a copy of this file, adds the
     front camera to swing_link and the tooth-tip site to bucket_tip, and loads this scene
     (sim/src/world.cc). Frame: machine root fk_root = world (X forward, Y left, Z up). -->
<mujoco model="autodig_site">
  <compiler angle="radian" autolimits="true"/>
  <option timestep="0.01" integrator="implicit" gravity="0 0 -9.81"/>
  <visual>
    <global offwidth="640" offheight="480" fovy="60"/>
    <quality shadowsize="1024"/>
    <headlight ambient="0.35 0.35 0.35" diffuse="0.5 0.5 0.5" specular="0.1 0.1 0.1"/>
  </visual>

  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.32 0.34 0.36" rgb2="0.28 0.30 0.32"
             width="256" height="256"/>
    <material name="floor" texture="grid" texrepeat="8 8" reflectance="0"/>
    <material name="soil" rgba="0.58 0.45 0.30 1"/>
    <material name="wall" rgba="0.55 0.55 0.58 1"/>
    <material name="truck" rgba="0.80 0.55 0.10 1"/>
    <material name="scale" rgba="0.25 0.25 0.28 1"/>
    <!-- Soil heightfield: one vertex per soil cell centre (2.5 cm cells over the pool
         X [0.35, 1.75], Y [-0.85, 1.35] m); heights 0..0.6 m above the pool floor. The soil
         model writes hfield_data at run time; the sizes must match assets/soil/*.yaml. -->
    <hfield name="soil" nrow="88" ncol="56" size="0.6875 1.0875 0.6 0.05"/>
  </asset>

  <include file="excavator.mjcf.xml"/>
  <!-- After the include, whose compiled URDF asks for njmax 500 (an arena of ~10 MB per mjData):
       this scene needs few constraints, and 80 environments then fit in cache-friendly memory. -->
  <size njmax="200" nconmax="50" nstack="100000"/>

  <worldbody>
    <light name="sun" pos="1.0 -1.0 3.0" dir="-0.2 0.3 -1" directional="true" castshadow="true"
           diffuse="0.6 0.6 0.6"/>
    <geom name="ground" type="plane" pos="0 0 -1.0" size="6 6 0.1" material="floor"
          contype="1" conaffinity="1"/>
    <!-- Pool: floor at Z = -1.0, walls 0.45 m high 8-10 cm outside the elevation-map region
         (X [0.3, 2.0], Y [-0.9, 1.4]), so the maps see soil and floor, not wall tops (with the
         walls 1 cm outside, LiDAR noise put wall-top points into the border cells and Highest
         chose them). The soil grid covers X [0.35, 1.75], Y [-0.85, 1.35]; between it and the
         walls lies bare floor. -->
    <body name="pool" pos="1.05 0.25 -1.0">
      <geom name="pool_wall_front" type="box" pos="1.06 0 0.225" size="0.02 1.28 0.225" material="wall"/>
      <geom name="pool_wall_back" type="box" pos="-0.78 0 0.1" size="0.02 1.28 0.1" material="wall"/>
      <geom name="pool_wall_left" type="box" pos="0.14 1.26 0.225" size="0.94 0.02 0.225" material="wall"/>
      <geom name="pool_wall_right" type="box" pos="0.14 -1.26 0.225" size="0.94 0.02 0.225" material="wall"/>
    </body>
    <body name="terrain" pos="1.05 0.25 -1.0">
      <geom name="soil" type="hfield" hfield="soil" material="soil" contype="1" conaffinity="1"/>
    </body>
    <!-- Truck on a 500-kg platform scale; bed inner 0.6 x 0.5 m, bed floor Z -0.45, rim Z -0.25,
         centred under the unloading target (-0.2, -0.9, 0.1) (assets/soil/default.yaml). -->
    <body name="scale" pos="-0.2 -0.9 -0.97">
      <geom name="scale_platform" type="box" size="0.45 0.40 0.03" material="scale"/>
      <body name="truck" pos="0 0 0.03">
        <geom name="truck_chassis" type="box" pos="0 0 0.24" size="0.36 0.30 0.24" material="truck"/>
        <geom name="bed_floor" type="box" pos="0 0 0.51" size="0.32 0.27 0.01" material="truck"/>
        <geom name="bed_wall_px" type="box" pos="0.31 0 0.62" size="0.01 0.26 0.10" material="truck"/>
        <geom name="bed_wall_nx" type="box" pos="-0.31 0 0.62" size="0.01 0.26 0.10" material="truck"/>
        <geom name="bed_wall_py" type="box" pos="0 0.26 0.62" size="0.32 0.01 0.10" material="truck"/>
        <geom name="bed_wall_ny" type="box" pos="0 -0.26 0.62" size="0.32 0.01 0.10" material="truck"/>
      </body>
    </body>
    <!-- LiDAR, mounted upside down on the right (MACHINE-FACTS): its +Y is machine -Y, +Z is -Z. -->
    <site name="lidar" pos="0.615 -1.82 0.094" quat="0 1 0 0" size="0.03" rgba="0.1 0.1 0.1 1"/>
    <!-- A free overview camera for videos. -->
    <camera name="overview" pos="2.8 -2.2 1.3" xyaxes="0.6727 0.7399 0 -0.3984 0.3622 0.8426"/>
  </worldbody>

  <!-- Hydraulic cylinders are stiff velocity sources: the simulator integrates each cylinder's
       stroke from the hydraulic model and servos the joint to it with these stiff position
       servos (gravity is compensated, as the cylinders hold the arm). ctrl = joint angle. -->
  <actuator>
    <general name="swing" joint="swing_joint" gainprm="20000" biastype="affine" biasprm="0 -20000 -1500"/>
    <general name="boom" joint="boom_joint" gainprm="20000" biastype="affine" biasprm="0 -20000 -1500"/>
    <general name="stick" joint="arm_joint" gainprm="6000" biastype="affine" biasprm="0 -6000 -200"/>
    <general name="bucket" joint="bucket_joint" gainprm="2000" biastype="affine" biasprm="0 -2000 -50"/>
  </actuator>
</mujoco>
