<?xml version="1.0"?>
<!-- The scaled hydraulic excavator: the single source of autodig's geometry.
     Kinematic chain, masses and frames from MACHINE-FACTS.md (root frame fk_root: X forward,
     Y left, Z up). Joint limits are the ranges the cylinder strokes allow (see
     assets/machines/training.yaml, linkage: boom 0.151-1.344, stick 1.268-2.792, bucket
     2.012-3.789 rad over the 80-190, 60-220, 60-160 mm strokes) with about 0.02 rad of margin;
     the swing is limited to ±110°.
     Shapes are simple boxes: they are what MuJoCo renders and what the LiDAR rays hit. -->
<robot name="scaled_excavator">
  <mujoco>
    <compiler angle="radian" discardvisual="false" fusestatic="false" balanceinertia="true"/>
  </mujoco>

  <link name="fk_root"/>

  <joint name="fk_root_to_base" type="fixed">
    <parent link="fk_root"/>
    <child link="base_link"/>
    <origin xyz="-0.06 0 -0.18" rpy="0 0 0"/>
  </joint>

  <link name="base_link">
    <inertial>
      <origin xyz="0 0 -0.12"/>
      <mass value="41.3"/>
      <inertia ixx="0.6281" iyy="0.93785" izz="1.41108" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision name="base_tracks">
      <origin xyz="0 0 -0.20"/>
      <geometry><box size="0.55 0.45 0.12"/></geometry>
    </collision>
  </link>

  <joint name="swing_joint" type="revolute">
    <parent link="base_link"/>
    <child link="swing_link"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 -1"/>
    <limit lower="-1.92" upper="1.92" effort="200" velocity="1.0"/>
  </joint>

  <link name="swing_link">
    <inertial>
      <origin xyz="-0.12 0 -0.06"/>
      <mass value="4.94"/>
      <inertia ixx="0.03499" iyy="0.04631" izz="0.06278" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision name="cab">
      <origin xyz="-0.14 0.05 -0.06"/>
      <geometry><box size="0.34 0.30 0.16"/></geometry>
    </collision>
  </link>

  <joint name="boom_joint" type="revolute">
    <parent link="swing_link"/>
    <child link="boom_link"/>
    <origin xyz="0.05 0 0" rpy="0 0.52 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="0.13" upper="1.37" effort="2000" velocity="1.0"/>
  </joint>

  <link name="boom_link">
    <inertial>
      <origin xyz="0.39 0 0"/>
      <mass value="38.9"/>
      <inertia ixx="0.05316" iyy="2.00465" izz="1.99298" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision name="boom">
      <origin xyz="0.39 0 0"/>
      <geometry><box size="0.78 0.08 0.10"/></geometry>
    </collision>
  </link>

  <joint name="arm_joint" type="revolute">
    <parent link="boom_link"/>
    <child link="arm_link"/>
    <origin xyz="0.78 0 0" rpy="0 2.95 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="1.24" upper="2.82" effort="1000" velocity="1.0"/>
  </joint>

  <link name="arm_link">
    <inertial>
      <origin xyz="0.175 0 0"/>
      <mass value="17.1"/>
      <inertia ixx="0.01425" iyy="0.18368" izz="0.17969" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <collision name="stick">
      <origin xyz="0.175 0 0"/>
      <geometry><box size="0.35 0.06 0.08"/></geometry>
    </collision>
  </link>

  <joint name="bucket_joint" type="revolute">
    <parent link="arm_link"/>
    <child link="bucket_link"/>
    <origin xyz="0.35 0 0" rpy="0 3.67 0"/>
    <axis xyz="0 -1 0"/>
    <limit lower="1.99" upper="3.81" effort="500" velocity="2.0"/>
  </joint>

  <link name="bucket_link">
    <inertial>
      <origin xyz="0.1 0 0.05"/>
      <mass value="0.57"/>
      <inertia ixx="0.00404" iyy="0.00297" izz="0.00487" ixy="0" ixz="0" iyz="0"/>
    </inertial>
    <!-- Bucket shell, the soil model's profile (assets/soil/default.yaml; x, z in the
         bucket_link frame): floor from the tooth tip T (0.20, 0) to the heel (0.172, 0.156),
         heel to (0.120, 0.198), back to (0.075, 0.182), rear plate to the rear lip
         (0.075, 0.125); the cavity is on +z and the mouth is level at pitch 135 deg. -->
    <collision name="bucket_floor">
      <origin xyz="0.186 0 0.078" rpy="0 1.393 0"/>
      <geometry><box size="0.1585 0.25 0.01"/></geometry>
    </collision>
    <collision name="bucket_heel">
      <origin xyz="0.146 0 0.177" rpy="0 0.679 0"/>
      <geometry><box size="0.0668 0.25 0.01"/></geometry>
    </collision>
    <collision name="bucket_back">
      <origin xyz="0.0975 0 0.190" rpy="0 -0.342 0"/>
      <geometry><box size="0.0478 0.25 0.01"/></geometry>
    </collision>
    <collision name="bucket_rear">
      <origin xyz="0.075 0 0.1535" rpy="0 1.571 0"/>
      <geometry><box size="0.057 0.25 0.01"/></geometry>
    </collision>
  </link>

  <joint name="bucket_to_tip" type="fixed">
    <parent link="bucket_link"/>
    <child link="bucket_tip"/>
    <origin xyz="0.2 0 0" rpy="0 1.1 0"/>
  </joint>

  <link name="bucket_tip">
    <inertial>
      <origin xyz="0 0 0"/>
      <mass value="0.001"/>
      <inertia ixx="1e-7" iyy="1e-7" izz="1e-7" ixy="0" ixz="0" iyz="0"/>
    </inertial>
  </link>
</robot>
