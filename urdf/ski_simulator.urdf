<?xml version='1.0' encoding='utf-8'?>
<robot name="ski_simulator">
  <link name="base">
    <visual name="base_visual_0">
      <geometry>
        <box size="0.1 6.6 0.02"/>
      </geometry>
      <origin xyz="0.0 2.5 -0.01" rpy="0.0 -0.0 0.0"/>
      <material name="rail"/>
    </visual>
    <visual name="base_visual_1">
      <geometry>
        <box size="0.1 6.6 0.02"/>
      </geometry>
      <origin xyz="0.0 -2.5 -0.01" rpy="0.0 -0.0 0.0"/>
      <material name="rail"/>
    </visual>
  </link>
  <link name="left_carriage">
    <inertial>
      <origin xyz="0.0 0.0 0.04" rpy="0.0 -0.0 0.0"/>
      <mass value="60.0"/>
      <inertia ixx="1.282" ixy="0.0" ixz="0.0" iyy="12.832000000000004" iyz="0.0" izz="14.050000000000002"/>
    </inertial>
    <visual name="left_carriage_visual_0">
      <geometry>
        <box size="1.6 0.5 0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.04" rpy="0.0 -0.0 0.0"/>
      <material name="frame"/>
    </visual>
  </link>
  <link name="left_pru_front_slider">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0054666666666666665" ixy="0.0" ixz="0.0" iyy="0.006933333333333333" iyz="0.0" izz="0.008133333333333333"/>
    </inertial>
    <visual name="left_pru_front_slider_visual_0">
      <geometry>
        <box size="0.12 0.1 0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="left_pru_front_rod">
    <inertial>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <mass value="2.8410050684943227"/>
      <inertia ixx="0.1519861951509303" ixy="0.0" ixz="0.0" iyy="0.1519861951509303" iyz="0.0" izz="0.0009318496624661378"/>
    </inertial>
    <visual name="left_pru_front_rod_visual_0">
      <geometry>
        <cylinder radius="0.02" length="0.8"/>
      </geometry>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="left_pru_front_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="7.999999999999999e-05" ixy="0.0" ixz="0.0" iyy="7.999999999999999e-05" iyz="0.0" izz="7.999999999999999e-05"/>
    </inertial>
    <visual name="left_pru_front_cross_visual_0">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="left_platform">
    <inertial>
      <origin xyz="-0.175 0.0 -0.01" rpy="0.0 -0.0 0.0"/>
      <mass value="19.232499999999998"/>
      <inertia ixx="0.19697285416666663" ixy="0.0" ixz="0.0" iyy="0.19697285416666663" iyz="0.0" izz="0.39266354166666656"/>
    </inertial>
    <visual name="left_platform_visual_0">
      <geometry>
        <box size="0.35 0.35 0.02"/>
      </geometry>
      <origin xyz="-0.175 0.0 -0.01" rpy="0.0 -0.0 0.0"/>
      <material name="frame"/>
    </visual>
  </link>
  <link name="left_pitch_yoke">
    <inertial>
      <origin xyz="0.0 0.0 0.05" rpy="0.0 -0.0 0.0"/>
      <mass value="8.0"/>
      <inertia ixx="0.021666666666666667" ixy="0.0" ixz="0.0" iyy="0.03333333333333334" iyz="0.0" izz="0.041666666666666664"/>
    </inertial>
    <visual name="left_pitch_yoke_visual_0">
      <geometry>
        <box size="0.2 0.15 0.1"/>
      </geometry>
      <origin xyz="0.0 0.0 0.05" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="left_ski_plate">
    <inertial>
      <origin xyz="0.0 0.0 0.1" rpy="0.0 -0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.005333333333333333" ixy="0.0" ixz="0.0" iyy="0.12053333333333333" iyz="0.0" izz="0.1248"/>
    </inertial>
    <visual name="left_ski_plate_visual_0">
      <geometry>
        <box size="0.6 0.12 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.1" rpy="0.0 -0.0 0.0"/>
      <material name="plate"/>
    </visual>
  </link>
  <link name="left_ski_plate_E"/>
  <link name="left_platform_center"/>
  <link name="left_platform_rear_u"/>
  <link name="left_platform_cylinder_top"/>
  <link name="left_pru_rear_slider">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0054666666666666665" ixy="0.0" ixz="0.0" iyy="0.006933333333333333" iyz="0.0" izz="0.008133333333333333"/>
    </inertial>
    <visual name="left_pru_rear_slider_visual_0">
      <geometry>
        <box size="0.12 0.1 0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="left_pru_rear_rod">
    <inertial>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <mass value="2.8410050684943227"/>
      <inertia ixx="0.1519861951509303" ixy="0.0" ixz="0.0" iyy="0.1519861951509303" iyz="0.0" izz="0.0009318496624661378"/>
    </inertial>
    <visual name="left_pru_rear_rod_visual_0">
      <geometry>
        <cylinder radius="0.02" length="0.8"/>
      </geometry>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="left_pru_rear_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="7.999999999999999e-05" ixy="0.0" ixz="0.0" iyy="7.999999999999999e-05" iyz="0.0" izz="7.999999999999999e-05"/>
    </inertial>
    <visual name="left_pru_rear_cross_visual_0">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="left_pru_rear_closure">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.05"/>
      <inertia ixx="7.499999999999999e-06" ixy="0.0" ixz="0.0" iyy="7.499999999999999e-06" iyz="0.0" izz="7.499999999999999e-06"/>
    </inertial>
    <visual name="left_pru_rear_closure_visual_0">
      <geometry>
        <box size="0.03 0.03 0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="left_prpr_slider_block">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0034000000000000002" ixy="0.0" ixz="0.0" iyy="0.0034000000000000002" iyz="0.0" izz="0.005000000000000001"/>
    </inertial>
    <visual name="left_prpr_slider_block_visual_0">
      <geometry>
        <box size="0.1 0.1 0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="frame"/>
    </visual>
  </link>
  <link name="left_cylinder_barrel">
    <inertial>
      <origin xyz="0.0 0.0 0.2" rpy="0.0 -0.0 0.0"/>
      <mass value="6.0"/>
      <inertia ixx="0.10260000000000001" ixy="0.0" ixz="0.0" iyy="0.10260000000000001" iyz="0.0" izz="0.0027"/>
    </inertial>
    <visual name="left_cylinder_barrel_visual_0">
      <geometry>
        <cylinder radius="0.03" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 0.225" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="left_cylinder_rod">
    <inertial>
      <origin xyz="0.0 0.0 -0.225" rpy="0.0 -0.0 0.0"/>
      <mass value="1.734011882625929"/>
      <inertia ixx="0.029329185358477627" ixy="0.0" ixz="0.0" iyy="0.029329185358477627" iyz="0.0" izz="0.00013546967833015072"/>
    </inertial>
    <visual name="left_cylinder_rod_visual_0">
      <geometry>
        <cylinder radius="0.0125" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.225" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="left_prpr_closure">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.05"/>
      <inertia ixx="7.499999999999999e-06" ixy="0.0" ixz="0.0" iyy="7.499999999999999e-06" iyz="0.0" izz="7.499999999999999e-06"/>
    </inertial>
    <visual name="left_prpr_closure_visual_0">
      <geometry>
        <box size="0.03 0.03 0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="right_carriage">
    <inertial>
      <origin xyz="0.0 0.0 0.04" rpy="0.0 -0.0 0.0"/>
      <mass value="60.0"/>
      <inertia ixx="1.282" ixy="0.0" ixz="0.0" iyy="12.832000000000004" iyz="0.0" izz="14.050000000000002"/>
    </inertial>
    <visual name="right_carriage_visual_0">
      <geometry>
        <box size="1.6 0.5 0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.04" rpy="0.0 -0.0 0.0"/>
      <material name="frame"/>
    </visual>
  </link>
  <link name="right_pru_front_slider">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0054666666666666665" ixy="0.0" ixz="0.0" iyy="0.006933333333333333" iyz="0.0" izz="0.008133333333333333"/>
    </inertial>
    <visual name="right_pru_front_slider_visual_0">
      <geometry>
        <box size="0.12 0.1 0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="right_pru_front_rod">
    <inertial>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <mass value="2.8410050684943227"/>
      <inertia ixx="0.1519861951509303" ixy="0.0" ixz="0.0" iyy="0.1519861951509303" iyz="0.0" izz="0.0009318496624661378"/>
    </inertial>
    <visual name="right_pru_front_rod_visual_0">
      <geometry>
        <cylinder radius="0.02" length="0.8"/>
      </geometry>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="right_pru_front_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="7.999999999999999e-05" ixy="0.0" ixz="0.0" iyy="7.999999999999999e-05" iyz="0.0" izz="7.999999999999999e-05"/>
    </inertial>
    <visual name="right_pru_front_cross_visual_0">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="right_platform">
    <inertial>
      <origin xyz="-0.175 0.0 -0.01" rpy="0.0 -0.0 0.0"/>
      <mass value="19.232499999999998"/>
      <inertia ixx="0.19697285416666663" ixy="0.0" ixz="0.0" iyy="0.19697285416666663" iyz="0.0" izz="0.39266354166666656"/>
    </inertial>
    <visual name="right_platform_visual_0">
      <geometry>
        <box size="0.35 0.35 0.02"/>
      </geometry>
      <origin xyz="-0.175 0.0 -0.01" rpy="0.0 -0.0 0.0"/>
      <material name="frame"/>
    </visual>
  </link>
  <link name="right_pitch_yoke">
    <inertial>
      <origin xyz="0.0 0.0 0.05" rpy="0.0 -0.0 0.0"/>
      <mass value="8.0"/>
      <inertia ixx="0.021666666666666667" ixy="0.0" ixz="0.0" iyy="0.03333333333333334" iyz="0.0" izz="0.041666666666666664"/>
    </inertial>
    <visual name="right_pitch_yoke_visual_0">
      <geometry>
        <box size="0.2 0.15 0.1"/>
      </geometry>
      <origin xyz="0.0 0.0 0.05" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="right_ski_plate">
    <inertial>
      <origin xyz="0.0 0.0 0.1" rpy="0.0 -0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.005333333333333333" ixy="0.0" ixz="0.0" iyy="0.12053333333333333" iyz="0.0" izz="0.1248"/>
    </inertial>
    <visual name="right_ski_plate_visual_0">
      <geometry>
        <box size="0.6 0.12 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.1" rpy="0.0 -0.0 0.0"/>
      <material name="plate"/>
    </visual>
  </link>
  <link name="right_ski_plate_E"/>
  <link name="right_platform_center"/>
  <link name="right_platform_rear_u"/>
  <link name="right_platform_cylinder_top"/>
  <link name="right_pru_rear_slider">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="4.0"/>
      <inertia ixx="0.0054666666666666665" ixy="0.0" ixz="0.0" iyy="0.006933333333333333" iyz="0.0" izz="0.008133333333333333"/>
    </inertial>
    <visual name="right_pru_rear_slider_visual_0">
      <geometry>
        <box size="0.12 0.1 0.08"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="right_pru_rear_rod">
    <inertial>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <mass value="2.8410050684943227"/>
      <inertia ixx="0.1519861951509303" ixy="0.0" ixz="0.0" iyy="0.1519861951509303" iyz="0.0" izz="0.0009318496624661378"/>
    </inertial>
    <visual name="right_pru_rear_rod_visual_0">
      <geometry>
        <cylinder radius="0.02" length="0.8"/>
      </geometry>
      <origin xyz="0.0 0.0 0.4" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="right_pru_rear_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.3"/>
      <inertia ixx="7.999999999999999e-05" ixy="0.0" ixz="0.0" iyy="7.999999999999999e-05" iyz="0.0" izz="7.999999999999999e-05"/>
    </inertial>
    <visual name="right_pru_rear_cross_visual_0">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="right_pru_rear_closure">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.05"/>
      <inertia ixx="7.499999999999999e-06" ixy="0.0" ixz="0.0" iyy="7.499999999999999e-06" iyz="0.0" izz="7.499999999999999e-06"/>
    </inertial>
    <visual name="right_pru_rear_closure_visual_0">
      <geometry>
        <box size="0.03 0.03 0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="right_prpr_slider_block">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="3.0"/>
      <inertia ixx="0.0034000000000000002" ixy="0.0" ixz="0.0" iyy="0.0034000000000000002" iyz="0.0" izz="0.005000000000000001"/>
    </inertial>
    <visual name="right_prpr_slider_block_visual_0">
      <geometry>
        <box size="0.1 0.1 0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="frame"/>
    </visual>
  </link>
  <link name="right_cylinder_barrel">
    <inertial>
      <origin xyz="0.0 0.0 0.2" rpy="0.0 -0.0 0.0"/>
      <mass value="6.0"/>
      <inertia ixx="0.10260000000000001" ixy="0.0" ixz="0.0" iyy="0.10260000000000001" iyz="0.0" izz="0.0027"/>
    </inertial>
    <visual name="right_cylinder_barrel_visual_0">
      <geometry>
        <cylinder radius="0.03" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 0.225" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="right_cylinder_rod">
    <inertial>
      <origin xyz="0.0 0.0 -0.225" rpy="0.0 -0.0 0.0"/>
      <mass value="1.734011882625929"/>
      <inertia ixx="0.029329185358477627" ixy="0.0" ixz="0.0" iyy="0.029329185358477627" iyz="0.0" izz="0.00013546967833015072"/>
    </inertial>
    <visual name="right_cylinder_rod_visual_0">
      <geometry>
        <cylinder radius="0.0125" length="0.45"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.225" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="right_prpr_closure">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.05"/>
      <inertia ixx="7.499999999999999e-06" ixy="0.0" ixz="0.0" iyy="7.499999999999999e-06" iyz="0.0" izz="7.499999999999999e-06"/>
    </inertial>
    <visual name="right_prpr_closure_visual_0">
      <geometry>
        <box size="0.03 0.03 0.03"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <joint name="left_pulley" type="prismatic">
    <parent link="base"/>
    <child link="left_carriage"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="0.0" upper="5.0"/>
  </joint>
  <joint name="left_L1" type="prismatic">
    <parent link="left_carriage"/>
    <child link="left_pru_front_slider"/>
    <origin xyz="0.0 0.0 0.25" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="0.3" upper="1.2"/>
  </joint>
  <joint name="left_pru_front_hinge" type="revolute">
    <parent link="left_pru_front_slider"/>
    <child link="left_pru_front_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="left_pru_front_u_y" type="revolute">
    <parent link="left_pru_front_rod"/>
    <child link="left_pru_front_cross"/>
    <origin xyz="0.0 0.0 0.8" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="left_pru_front_u_x" type="revolute">
    <parent link="left_pru_front_cross"/>
    <child link="left_platform"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="left_pitch" type="revolute">
    <parent link="left_platform"/>
    <child link="left_pitch_yoke"/>
    <origin xyz="-0.175 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-0.5235987755982988" upper="0.5235987755982988"/>
  </joint>
  <joint name="left_steer" type="revolute">
    <parent link="left_pitch_yoke"/>
    <child link="left_ski_plate"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="left_ski_plate_E_mount" type="fixed">
    <parent link="left_ski_plate"/>
    <child link="left_ski_plate_E"/>
    <origin xyz="0.0 0.0 0.12" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="left_platform_center_mount" type="fixed">
    <parent link="left_platform"/>
    <child link="left_platform_center"/>
    <origin xyz="-0.175 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="left_platform_rear_u_mount" type="fixed">
    <parent link="left_platform"/>
    <child link="left_platform_rear_u"/>
    <origin xyz="-0.35 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="left_platform_cylinder_top_mount" type="fixed">
    <parent link="left_platform"/>
    <child link="left_platform_cylinder_top"/>
    <origin xyz="-0.175 0.175 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="left_L3" type="prismatic">
    <parent link="left_carriage"/>
    <child link="left_pru_rear_slider"/>
    <origin xyz="0.0 0.0 0.25" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.2" upper="-0.3"/>
  </joint>
  <joint name="left_pru_rear_hinge" type="revolute">
    <parent link="left_pru_rear_slider"/>
    <child link="left_pru_rear_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="left_pru_rear_u_y" type="revolute">
    <parent link="left_pru_rear_rod"/>
    <child link="left_pru_rear_cross"/>
    <origin xyz="0.0 0.0 0.8" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="left_pru_rear_u_x" type="revolute">
    <parent link="left_pru_rear_cross"/>
    <child link="left_pru_rear_closure"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="left_prpr_slider" type="prismatic">
    <parent link="left_carriage"/>
    <child link="left_prpr_slider_block"/>
    <origin xyz="0.0 0.175 0.05" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-2.0" upper="2.0"/>
  </joint>
  <joint name="left_prpr_base_hinge" type="revolute">
    <parent link="left_prpr_slider_block"/>
    <child link="left_cylinder_barrel"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="left_L2" type="prismatic">
    <parent link="left_cylinder_barrel"/>
    <child link="left_cylinder_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="0.45" upper="1.09"/>
  </joint>
  <joint name="left_prpr_top_hinge" type="revolute">
    <parent link="left_cylinder_rod"/>
    <child link="left_prpr_closure"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_pulley" type="prismatic">
    <parent link="base"/>
    <child link="right_carriage"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 -1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="0.0" upper="5.0"/>
  </joint>
  <joint name="right_L1" type="prismatic">
    <parent link="right_carriage"/>
    <child link="right_pru_front_slider"/>
    <origin xyz="0.0 0.0 0.25" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="0.3" upper="1.2"/>
  </joint>
  <joint name="right_pru_front_hinge" type="revolute">
    <parent link="right_pru_front_slider"/>
    <child link="right_pru_front_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_pru_front_u_y" type="revolute">
    <parent link="right_pru_front_rod"/>
    <child link="right_pru_front_cross"/>
    <origin xyz="0.0 0.0 0.8" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_pru_front_u_x" type="revolute">
    <parent link="right_pru_front_cross"/>
    <child link="right_platform"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_pitch" type="revolute">
    <parent link="right_platform"/>
    <child link="right_pitch_yoke"/>
    <origin xyz="-0.175 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-0.5235987755982988" upper="0.5235987755982988"/>
  </joint>
  <joint name="right_steer" type="revolute">
    <parent link="right_pitch_yoke"/>
    <child link="right_ski_plate"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 -1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="right_ski_plate_E_mount" type="fixed">
    <parent link="right_ski_plate"/>
    <child link="right_ski_plate_E"/>
    <origin xyz="0.0 0.0 0.12" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="right_platform_center_mount" type="fixed">
    <parent link="right_platform"/>
    <child link="right_platform_center"/>
    <origin xyz="-0.175 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="right_platform_rear_u_mount" type="fixed">
    <parent link="right_platform"/>
    <child link="right_platform_rear_u"/>
    <origin xyz="-0.35 0.0 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="right_platform_cylinder_top_mount" type="fixed">
    <parent link="right_platform"/>
    <child link="right_platform_cylinder_top"/>
    <origin xyz="-0.175 -0.175 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="right_L3" type="prismatic">
    <parent link="right_carriage"/>
    <child link="right_pru_rear_slider"/>
    <origin xyz="0.0 0.0 0.25" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.2" upper="-0.3"/>
  </joint>
  <joint name="right_pru_rear_hinge" type="revolute">
    <parent link="right_pru_rear_slider"/>
    <child link="right_pru_rear_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_pru_rear_u_y" type="revolute">
    <parent link="right_pru_rear_rod"/>
    <child link="right_pru_rear_cross"/>
    <origin xyz="0.0 0.0 0.8" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_pru_rear_u_x" type="revolute">
    <parent link="right_pru_rear_cross"/>
    <child link="right_pru_rear_closure"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_prpr_slider" type="prismatic">
    <parent link="right_carriage"/>
    <child link="right_prpr_slider_block"/>
    <origin xyz="0.0 -0.175 0.05" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-2.0" upper="2.0"/>
  </joint>
  <joint name="right_prpr_base_hinge" type="revolute">
    <parent link="right_prpr_slider_block"/>
    <child link="right_cylinder_barrel"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="right_L2" type="prismatic">
    <parent link="right_cylinder_barrel"/>
    <child link="right_cylinder_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="0.45" upper="1.09"/>
  </joint>
  <joint name="right_prpr_top_hinge" type="revolute">
    <parent link="right_cylinder_rod"/>
    <child link="right_prpr_closure"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="-1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <material name="rail">
    <color rgba="0.35 0.35 0.38 1.0"/>
  </material>
  <material name="frame">
    <color rgba="0.55 0.57 0.6 1.0"/>
  </material>
  <material name="drive">
    <color rgba="0.15 0.35 0.75 1.0"/>
  </material>
  <material name="rod">
    <color rgba="0.8 0.8 0.82 1.0"/>
  </material>
  <material name="joint">
    <color rgba="0.9 0.55 0.1 1.0"/>
  </material>
  <material name="plate">
    <color rgba="0.85 0.15 0.15 1.0"/>
  </material>
</robot>
