<?xml version='1.0' encoding='utf-8'?>
<robot name="stewart">
  <link name="base">
    <visual name="base_visual_0">
      <geometry>
        <cylinder radius="1.3" length="0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.02" rpy="0.0 -0.0 0.0"/>
      <material name="rail"/>
    </visual>
  </link>
  <link name="leg0_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003" ixy="0.0" ixz="0.0" iyy="0.0003" iyz="0.0" izz="0.0003"/>
    </inertial>
    <visual name="leg0_cross_visual_0">
      <geometry>
        <box size="0.06 0.06 0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="leg0_cylinder">
    <inertial>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="12.0"/>
      <inertia ixx="0.5571074534880361" ixy="0.0" ixz="0.0" iyy="0.5571074534880361" iyz="0.0" izz="0.015000000000000003"/>
    </inertial>
    <visual name="leg0_cylinder_visual_0">
      <geometry>
        <cylinder radius="0.05" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="leg0_rod">
    <inertial>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="6.0"/>
      <inertia ixx="0.2757412267440181" ixy="0.0" ixz="0.0" iyy="0.2757412267440181" iyz="0.0" izz="0.0018750000000000004"/>
    </inertial>
    <visual name="leg0_rod_visual_0">
      <geometry>
        <cylinder radius="0.025" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="leg1_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003" ixy="0.0" ixz="0.0" iyy="0.0003" iyz="0.0" izz="0.0003"/>
    </inertial>
    <visual name="leg1_cross_visual_0">
      <geometry>
        <box size="0.06 0.06 0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="leg1_cylinder">
    <inertial>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="12.0"/>
      <inertia ixx="0.5571074534880361" ixy="0.0" ixz="0.0" iyy="0.5571074534880361" iyz="0.0" izz="0.015000000000000003"/>
    </inertial>
    <visual name="leg1_cylinder_visual_0">
      <geometry>
        <cylinder radius="0.05" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="leg1_rod">
    <inertial>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="6.0"/>
      <inertia ixx="0.2757412267440181" ixy="0.0" ixz="0.0" iyy="0.2757412267440181" iyz="0.0" izz="0.0018750000000000004"/>
    </inertial>
    <visual name="leg1_rod_visual_0">
      <geometry>
        <cylinder radius="0.025" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="leg2_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003" ixy="0.0" ixz="0.0" iyy="0.0003" iyz="0.0" izz="0.0003"/>
    </inertial>
    <visual name="leg2_cross_visual_0">
      <geometry>
        <box size="0.06 0.06 0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="leg2_cylinder">
    <inertial>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="12.0"/>
      <inertia ixx="0.5571074534880361" ixy="0.0" ixz="0.0" iyy="0.5571074534880361" iyz="0.0" izz="0.015000000000000003"/>
    </inertial>
    <visual name="leg2_cylinder_visual_0">
      <geometry>
        <cylinder radius="0.05" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="leg2_rod">
    <inertial>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="6.0"/>
      <inertia ixx="0.2757412267440181" ixy="0.0" ixz="0.0" iyy="0.2757412267440181" iyz="0.0" izz="0.0018750000000000004"/>
    </inertial>
    <visual name="leg2_rod_visual_0">
      <geometry>
        <cylinder radius="0.025" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="leg3_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003" ixy="0.0" ixz="0.0" iyy="0.0003" iyz="0.0" izz="0.0003"/>
    </inertial>
    <visual name="leg3_cross_visual_0">
      <geometry>
        <box size="0.06 0.06 0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="leg3_cylinder">
    <inertial>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="12.0"/>
      <inertia ixx="0.5571074534880361" ixy="0.0" ixz="0.0" iyy="0.5571074534880361" iyz="0.0" izz="0.015000000000000003"/>
    </inertial>
    <visual name="leg3_cylinder_visual_0">
      <geometry>
        <cylinder radius="0.05" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="leg3_rod">
    <inertial>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="6.0"/>
      <inertia ixx="0.2757412267440181" ixy="0.0" ixz="0.0" iyy="0.2757412267440181" iyz="0.0" izz="0.0018750000000000004"/>
    </inertial>
    <visual name="leg3_rod_visual_0">
      <geometry>
        <cylinder radius="0.025" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="leg4_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003" ixy="0.0" ixz="0.0" iyy="0.0003" iyz="0.0" izz="0.0003"/>
    </inertial>
    <visual name="leg4_cross_visual_0">
      <geometry>
        <box size="0.06 0.06 0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="leg4_cylinder">
    <inertial>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="12.0"/>
      <inertia ixx="0.5571074534880361" ixy="0.0" ixz="0.0" iyy="0.5571074534880361" iyz="0.0" izz="0.015000000000000003"/>
    </inertial>
    <visual name="leg4_cylinder_visual_0">
      <geometry>
        <cylinder radius="0.05" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="leg4_rod">
    <inertial>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="6.0"/>
      <inertia ixx="0.2757412267440181" ixy="0.0" ixz="0.0" iyy="0.2757412267440181" iyz="0.0" izz="0.0018750000000000004"/>
    </inertial>
    <visual name="leg4_rod_visual_0">
      <geometry>
        <cylinder radius="0.025" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="leg5_cross">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.5"/>
      <inertia ixx="0.0003" ixy="0.0" ixz="0.0" iyy="0.0003" iyz="0.0" izz="0.0003"/>
    </inertial>
    <visual name="leg5_cross_visual_0">
      <geometry>
        <box size="0.06 0.06 0.06"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="leg5_cylinder">
    <inertial>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="12.0"/>
      <inertia ixx="0.5571074534880361" ixy="0.0" ixz="0.0" iyy="0.5571074534880361" iyz="0.0" izz="0.015000000000000003"/>
    </inertial>
    <visual name="leg5_cylinder_visual_0">
      <geometry>
        <cylinder radius="0.05" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="drive"/>
    </visual>
  </link>
  <link name="leg5_rod">
    <inertial>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <mass value="6.0"/>
      <inertia ixx="0.2757412267440181" ixy="0.0" ixz="0.0" iyy="0.2757412267440181" iyz="0.0" izz="0.0018750000000000004"/>
    </inertial>
    <visual name="leg5_rod_visual_0">
      <geometry>
        <cylinder radius="0.025" length="0.7413551466659122"/>
      </geometry>
      <origin xyz="0.0 0.0 -0.3706775733329561" rpy="0.0 -0.0 0.0"/>
      <material name="rod"/>
    </visual>
  </link>
  <link name="leg0_s_link_x">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.2"/>
      <inertia ixx="5.333333333333333e-05" ixy="0.0" ixz="0.0" iyy="5.333333333333333e-05" iyz="0.0" izz="5.333333333333333e-05"/>
    </inertial>
    <visual name="leg0_s_link_x_visual_0">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="leg0_s_link_y">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="0.2"/>
      <inertia ixx="5.333333333333333e-05" ixy="0.0" ixz="0.0" iyy="5.333333333333333e-05" iyz="0.0" izz="5.333333333333333e-05"/>
    </inertial>
    <visual name="leg0_s_link_y_visual_0">
      <geometry>
        <box size="0.04 0.04 0.04"/>
      </geometry>
      <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
      <material name="joint"/>
    </visual>
  </link>
  <link name="platform">
    <inertial>
      <origin xyz="-0.5353044850870867 0.5945158603819153 -0.0" rpy="0.0 -0.0 0.0"/>
      <mass value="200.0"/>
      <inertia ixx="27.413333333333348" ixy="0.0" ixz="0.0" iyy="27.413333333333348" iyz="0.0" izz="54.613333333333365"/>
    </inertial>
    <visual name="platform_visual_0">
      <geometry>
        <box size="1.2800000000000002 1.2800000000000002 0.08"/>
      </geometry>
      <origin xyz="-0.5353044850870867 0.5945158603819153 -0.0" rpy="0.0 -0.0 0.0"/>
      <material name="plate"/>
    </visual>
  </link>
  <link name="platform_center"/>
  <link name="platform_joint_1"/>
  <link name="platform_joint_2"/>
  <link name="platform_joint_3"/>
  <link name="platform_joint_4"/>
  <link name="platform_joint_5"/>
  <joint name="leg0_u_x" type="revolute">
    <parent link="base"/>
    <child link="leg0_cross"/>
    <origin xyz="1.1737771208805667 -0.2494940289813112 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg0_u_y" type="revolute">
    <parent link="leg0_cross"/>
    <child link="leg0_cylinder"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg0_length" type="prismatic">
    <parent link="leg0_cylinder"/>
    <child link="leg0_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="1.0355919111098537" upper="1.4355919111098536"/>
  </joint>
  <joint name="leg1_u_x" type="revolute">
    <parent link="base"/>
    <child link="leg1_cross"/>
    <origin xyz="1.1737771208805667 0.2494940289813112 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg1_u_y" type="revolute">
    <parent link="leg1_cross"/>
    <child link="leg1_cylinder"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg1_length" type="prismatic">
    <parent link="leg1_cylinder"/>
    <child link="leg1_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="1.0355919111098537" upper="1.4355919111098536"/>
  </joint>
  <joint name="leg2_u_x" type="revolute">
    <parent link="base"/>
    <child link="leg2_cross"/>
    <origin xyz="-0.37082039324993654 1.1412678195541843 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg2_u_y" type="revolute">
    <parent link="leg2_cross"/>
    <child link="leg2_cylinder"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg2_length" type="prismatic">
    <parent link="leg2_cylinder"/>
    <child link="leg2_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="1.0355919111098537" upper="1.4355919111098536"/>
  </joint>
  <joint name="leg3_u_x" type="revolute">
    <parent link="base"/>
    <child link="leg3_cross"/>
    <origin xyz="-0.8029567276306294 0.8917737905728733 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg3_u_y" type="revolute">
    <parent link="leg3_cross"/>
    <child link="leg3_cylinder"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg3_length" type="prismatic">
    <parent link="leg3_cylinder"/>
    <child link="leg3_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="1.0355919111098537" upper="1.4355919111098536"/>
  </joint>
  <joint name="leg4_u_x" type="revolute">
    <parent link="base"/>
    <child link="leg4_cross"/>
    <origin xyz="-0.8029567276306301 -0.8917737905728728 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg4_u_y" type="revolute">
    <parent link="leg4_cross"/>
    <child link="leg4_cylinder"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg4_length" type="prismatic">
    <parent link="leg4_cylinder"/>
    <child link="leg4_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="1.0355919111098537" upper="1.4355919111098536"/>
  </joint>
  <joint name="leg5_u_x" type="revolute">
    <parent link="base"/>
    <child link="leg5_cross"/>
    <origin xyz="-0.37082039324993704 -1.141267819554184 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg5_u_y" type="revolute">
    <parent link="leg5_cross"/>
    <child link="leg5_cylinder"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-1.5707963267948966" upper="1.5707963267948966"/>
  </joint>
  <joint name="leg5_length" type="prismatic">
    <parent link="leg5_cylinder"/>
    <child link="leg5_rod"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="1.0355919111098537" upper="1.4355919111098536"/>
  </joint>
  <joint name="leg0_s_x" type="revolute">
    <parent link="leg0_rod"/>
    <child link="leg0_s_link_x"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="1.0 0.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="leg0_s_y" type="revolute">
    <parent link="leg0_s_link_x"/>
    <child link="leg0_s_link_y"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 1.0 0.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="leg0_s_z" type="revolute">
    <parent link="leg0_s_link_y"/>
    <child link="platform"/>
    <origin xyz="0.0 0.0 0.0" rpy="0.0 -0.0 0.0"/>
    <axis xyz="0.0 0.0 1.0"/>
    <limit effort="100000.0" velocity="10.0" lower="-3.141592653589793" upper="3.141592653589793"/>
  </joint>
  <joint name="platform_center_mount" type="fixed">
    <parent link="platform"/>
    <child link="platform_center"/>
    <origin xyz="-0.5353044850870867 0.5945158603819153 -0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="platform_joint_1_mount" type="fixed">
    <parent link="platform"/>
    <child link="platform_joint_1"/>
    <origin xyz="0.0 1.1890317207638306 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="platform_joint_2_mount" type="fixed">
    <parent link="platform"/>
    <child link="platform_joint_2"/>
    <origin xyz="-0.28809088958712875 1.3553610734180381 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="platform_joint_3_mount" type="fixed">
    <parent link="platform"/>
    <child link="platform_joint_3"/>
    <origin xyz="-1.3178225656741311 0.7608452130361231 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="platform_joint_4_mount" type="fixed">
    <parent link="platform"/>
    <child link="platform_joint_4"/>
    <origin xyz="-1.3178225656741314 0.42818650772770805 0.0" rpy="0.0 -0.0 0.0"/>
  </joint>
  <joint name="platform_joint_5_mount" type="fixed">
    <parent link="platform"/>
    <child link="platform_joint_5"/>
    <origin xyz="-0.2880908895871289 -0.16632935265420767 0.0" rpy="0.0 -0.0 0.0"/>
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
