<?xml version="1.0"?>
<!-- The representative SP-120 motion platform (Chang et al. 2006; the paper gives no dimensions).
     The one source of truth for geometry and inertia. Frames: base O at the base centre, z up.
     Guideway k (k = 1, 2, 3) at azimuth 90/210/330 deg: frame S_k, x radially out, y along the rail.
     Slider i rides guideway ceil(i/2) on prismatic joint rail_i; joint coordinate 0 is the home
     (assembled) pose, so the slider position along y_k is p_i = origin_y + q_i.
     Each link hangs from its slider on a universal joint (two revolute joints u1_i, u2_i through a
     small cross), link frame x along the link. URDF cannot express closed loops: the six link-to-cockpit
     ball joints are declared in <loop_closure> elements, an SP-120 extension that standard URDF
     parsers ignore. -->
<robot name="sp120">
  <material name="steel"><color rgba="0.55 0.57 0.60 1"/></material>
  <material name="rail"><color rgba="0.30 0.32 0.36 1"/></material>
  <material name="slider"><color rgba="0.20 0.45 0.85 1"/></material>
  <material name="link"><color rgba="0.85 0.65 0.15 1"/></material>
  <material name="cockpit"><color rgba="0.80 0.20 0.20 1"/></material>
  <link name="base_link">
    <visual><origin xyz="0 0 -0.05"/><geometry><cylinder radius="1.25" length="0.1"/></geometry><material name="steel"/></visual>
  </link>
  <link name="guideway_1">
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.12 2.0 0.06"/></geometry><material name="rail"/></visual>
  </link>
  <joint name="guideway_1_mount" type="fixed">
    <parent link="base_link"/><child link="guideway_1"/>
    <origin xyz="0 1 0" rpy="0 0 1.570796326795"/>
  </joint>
  <link name="slider_1">
    <inertial><origin xyz="0 0 0"/><mass value="8"/><inertia ixx="0.048333333333" ixy="0" ixz="0" iyy="0.033333333333" iyz="0" izz="0.068333333333"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry><material name="slider"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry></collision>
  </link>
  <joint name="rail_1" type="prismatic">
    <parent link="guideway_1"/><child link="slider_1"/>
    <origin xyz="0 -0.529150262213 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.370849737787" upper="1.429150262213" effort="12000" velocity="1.5"/>
  </joint>
  <link name="cross_1">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="u1_1" type="revolute">
    <parent link="slider_1"/><child link="cross_1"/>
    <origin xyz="0 0 0" rpy="-2.307528344493 -0.985110783338 2.218081174811"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="link_1">
    <inertial><origin xyz="0.6 0 0"/><mass value="4"/><inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.48" iyz="0" izz="0.48"/></inertial>
    <visual><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry><material name="link"/></visual>
    <collision><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry></collision>
  </link>
  <joint name="u2_1" type="revolute">
    <parent link="cross_1"/><child link="link_1"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="slider_2">
    <inertial><origin xyz="0 0 0"/><mass value="8"/><inertia ixx="0.048333333333" ixy="0" ixz="0" iyy="0.033333333333" iyz="0" izz="0.068333333333"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry><material name="slider"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry></collision>
  </link>
  <joint name="rail_2" type="prismatic">
    <parent link="guideway_1"/><child link="slider_2"/>
    <origin xyz="0 0.529150262213 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.429150262213" upper="0.370849737787" effort="12000" velocity="1.5"/>
  </joint>
  <link name="cross_2">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="u1_2" type="revolute">
    <parent link="slider_2"/><child link="cross_2"/>
    <origin xyz="0 0 0" rpy="2.307528344493 -0.985110783338 -2.218081174811"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="link_2">
    <inertial><origin xyz="0.6 0 0"/><mass value="4"/><inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.48" iyz="0" izz="0.48"/></inertial>
    <visual><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry><material name="link"/></visual>
    <collision><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry></collision>
  </link>
  <joint name="u2_2" type="revolute">
    <parent link="cross_2"/><child link="link_2"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="guideway_2">
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.12 2.0 0.06"/></geometry><material name="rail"/></visual>
  </link>
  <joint name="guideway_2_mount" type="fixed">
    <parent link="base_link"/><child link="guideway_2"/>
    <origin xyz="-0.866025403784 -0.5 0" rpy="0 0 3.665191429188"/>
  </joint>
  <link name="slider_3">
    <inertial><origin xyz="0 0 0"/><mass value="8"/><inertia ixx="0.048333333333" ixy="0" ixz="0" iyy="0.033333333333" iyz="0" izz="0.068333333333"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry><material name="slider"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry></collision>
  </link>
  <joint name="rail_3" type="prismatic">
    <parent link="guideway_2"/><child link="slider_3"/>
    <origin xyz="0 -0.529150262213 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.370849737787" upper="1.429150262213" effort="12000" velocity="1.5"/>
  </joint>
  <link name="cross_3">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="u1_3" type="revolute">
    <parent link="slider_3"/><child link="cross_3"/>
    <origin xyz="0 0 0" rpy="-2.307528344493 -0.985110783338 2.218081174811"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="link_3">
    <inertial><origin xyz="0.6 0 0"/><mass value="4"/><inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.48" iyz="0" izz="0.48"/></inertial>
    <visual><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry><material name="link"/></visual>
    <collision><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry></collision>
  </link>
  <joint name="u2_3" type="revolute">
    <parent link="cross_3"/><child link="link_3"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="slider_4">
    <inertial><origin xyz="0 0 0"/><mass value="8"/><inertia ixx="0.048333333333" ixy="0" ixz="0" iyy="0.033333333333" iyz="0" izz="0.068333333333"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry><material name="slider"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry></collision>
  </link>
  <joint name="rail_4" type="prismatic">
    <parent link="guideway_2"/><child link="slider_4"/>
    <origin xyz="0 0.529150262213 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.429150262213" upper="0.370849737787" effort="12000" velocity="1.5"/>
  </joint>
  <link name="cross_4">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="u1_4" type="revolute">
    <parent link="slider_4"/><child link="cross_4"/>
    <origin xyz="0 0 0" rpy="2.307528344493 -0.985110783338 -2.218081174811"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="link_4">
    <inertial><origin xyz="0.6 0 0"/><mass value="4"/><inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.48" iyz="0" izz="0.48"/></inertial>
    <visual><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry><material name="link"/></visual>
    <collision><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry></collision>
  </link>
  <joint name="u2_4" type="revolute">
    <parent link="cross_4"/><child link="link_4"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="guideway_3">
    <visual><origin xyz="0 0 -0.03"/><geometry><box size="0.12 2.0 0.06"/></geometry><material name="rail"/></visual>
  </link>
  <joint name="guideway_3_mount" type="fixed">
    <parent link="base_link"/><child link="guideway_3"/>
    <origin xyz="0.866025403784 -0.5 0" rpy="0 0 5.759586531581"/>
  </joint>
  <link name="slider_5">
    <inertial><origin xyz="0 0 0"/><mass value="8"/><inertia ixx="0.048333333333" ixy="0" ixz="0" iyy="0.033333333333" iyz="0" izz="0.068333333333"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry><material name="slider"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry></collision>
  </link>
  <joint name="rail_5" type="prismatic">
    <parent link="guideway_3"/><child link="slider_5"/>
    <origin xyz="0 -0.529150262213 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-0.370849737787" upper="1.429150262213" effort="12000" velocity="1.5"/>
  </joint>
  <link name="cross_5">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="u1_5" type="revolute">
    <parent link="slider_5"/><child link="cross_5"/>
    <origin xyz="0 0 0" rpy="-2.307528344493 -0.985110783338 2.218081174811"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="link_5">
    <inertial><origin xyz="0.6 0 0"/><mass value="4"/><inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.48" iyz="0" izz="0.48"/></inertial>
    <visual><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry><material name="link"/></visual>
    <collision><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry></collision>
  </link>
  <joint name="u2_5" type="revolute">
    <parent link="cross_5"/><child link="link_5"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="slider_6">
    <inertial><origin xyz="0 0 0"/><mass value="8"/><inertia ixx="0.048333333333" ixy="0" ixz="0" iyy="0.033333333333" iyz="0" izz="0.068333333333"/></inertial>
    <visual><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry><material name="slider"/></visual>
    <collision><origin xyz="0 0 0"/><geometry><box size="0.20 0.25 0.10"/></geometry></collision>
  </link>
  <joint name="rail_6" type="prismatic">
    <parent link="guideway_3"/><child link="slider_6"/>
    <origin xyz="0 0.529150262213 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.429150262213" upper="0.370849737787" effort="12000" velocity="1.5"/>
  </joint>
  <link name="cross_6">
    <inertial><origin xyz="0 0 0"/><mass value="0.5"/><inertia ixx="0.0004" ixy="0" ixz="0" iyy="0.0004" iyz="0" izz="0.0004"/></inertial>
  </link>
  <joint name="u1_6" type="revolute">
    <parent link="slider_6"/><child link="cross_6"/>
    <origin xyz="0 0 0" rpy="2.307528344493 -0.985110783338 -2.218081174811"/>
    <axis xyz="0 0 1"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="link_6">
    <inertial><origin xyz="0.6 0 0"/><mass value="4"/><inertia ixx="0.00125" ixy="0" ixz="0" iyy="0.48" iyz="0" izz="0.48"/></inertial>
    <visual><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry><material name="link"/></visual>
    <collision><origin xyz="0.6 0 0" rpy="0 1.570796326795 0"/><geometry><cylinder radius="0.025" length="1.2"/></geometry></collision>
  </link>
  <joint name="u2_6" type="revolute">
    <parent link="cross_6"/><child link="link_6"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 1 0"/>
    <limit lower="-1.2" upper="1.2" effort="0" velocity="10"/>
  </joint>
  <link name="cockpit">
    <inertial><origin xyz="0 0 0"/><mass value="300"/><inertia ixx="60" ixy="0" ixz="0" iyy="60" iyz="0" izz="80"/></inertial>
    <visual><origin xyz="0 0 0.05"/><geometry><box size="0.9 0.9 0.6"/></geometry><material name="cockpit"/></visual>
    <visual><origin xyz="0 0 -0.275"/><geometry><cylinder radius="0.68" length="0.05"/></geometry><material name="steel"/></visual>
    <collision><origin xyz="0 0 0.05"/><geometry><box size="0.9 0.9 0.6"/></geometry></collision>
    <collision><origin xyz="0 0 -0.275"/><geometry><cylinder radius="0.68" length="0.05"/></geometry></collision>
  </link>
  <joint name="cockpit_float" type="floating">
    <parent link="base_link"/><child link="cockpit"/>
    <origin xyz="0 0 1.3" rpy="0 0 0"/>
  </joint>
  <loop_closure name="ball_1" type="spherical">
    <parent link="link_1" xyz="1.2 0 0"/>
    <child link="cockpit" xyz="0 0.6 -0.3"/>
  </loop_closure>
  <loop_closure name="ball_2" type="spherical">
    <parent link="link_2" xyz="1.2 0 0"/>
    <child link="cockpit" xyz="0 0.6 -0.3"/>
  </loop_closure>
  <loop_closure name="ball_3" type="spherical">
    <parent link="link_3" xyz="1.2 0 0"/>
    <child link="cockpit" xyz="-0.519615242271 -0.3 -0.3"/>
  </loop_closure>
  <loop_closure name="ball_4" type="spherical">
    <parent link="link_4" xyz="1.2 0 0"/>
    <child link="cockpit" xyz="-0.519615242271 -0.3 -0.3"/>
  </loop_closure>
  <loop_closure name="ball_5" type="spherical">
    <parent link="link_5" xyz="1.2 0 0"/>
    <child link="cockpit" xyz="0.519615242271 -0.3 -0.3"/>
  </loop_closure>
  <loop_closure name="ball_6" type="spherical">
    <parent link="link_6" xyz="1.2 0 0"/>
    <child link="cockpit" xyz="0.519615242271 -0.3 -0.3"/>
  </loop_closure>
</robot>
