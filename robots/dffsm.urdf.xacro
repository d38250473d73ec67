<?xml version="1.0"?>
<!--
  Dual-arm free-floating space manipulator of the paper (docs/math.md section 9).

  The base link is the URDF root; the floating root joint (planar or free-flyer)
  is added by the loader, not here. Each arm is a serial chain of revolute joints
  about z; link i spans [0, l_i] along its own x axis with its CoM at l_i / 2.
  The number of links per arm is the length of the per-arm lists, which must
  agree (lengths, masses, inertias).

  Units: lengths [m], masses [kg], inertias [kg m^2], angles [rad].
-->
<robot name="dffsm" xmlns:xacro="http://www.ros.org/wiki/xacro">

  <!-- Base: a box, CoM at its centre. I_0 = 10 kg m^2 about z (paper). -->
  <xacro:arg name="base_mass" default="100.0"/>
  <xacro:arg name="base_izz" default="10.0"/>
  <xacro:arg name="base_ixx" default="10.0"/>
  <xacro:arg name="base_iyy" default="10.0"/>
  <xacro:arg name="base_size_x" default="1.0"/>
  <xacro:arg name="base_size_y" default="1.0"/>
  <xacro:arg name="base_size_z" default="0.3"/>

  <!-- Arm mounts in the base frame; yaw turns the first joint frame about z. -->
  <xacro:arg name="a_mount_x" default="0.25"/>
  <xacro:arg name="a_mount_y" default="0.5"/>
  <xacro:arg name="a_mount_yaw" default="${pi/2}"/>
  <xacro:arg name="b_mount_x" default="-0.25"/>
  <xacro:arg name="b_mount_y" default="0.5"/>
  <xacro:arg name="b_mount_yaw" default="${pi/2}"/>

  <!-- Links, base to tip: space-separated lists, one entry per link. -->
  <xacro:arg name="a_lengths" default="0.2 0.75 0.75"/>
  <xacro:arg name="a_masses" default="5.0 10.0 10.0"/>
  <xacro:arg name="a_inertias" default="0.05 0.1 0.1"/>
  <xacro:arg name="b_lengths" default="0.2 0.75 0.75"/>
  <xacro:arg name="b_masses" default="5.0 10.0 10.0"/>
  <xacro:arg name="b_inertias" default="0.05 0.1 0.1"/>

  <!-- A link's inertia about its own x axis as a fraction of izz (iyy = izz):
       only izz matters in the plane; the others keep the tensor physical. -->
  <xacro:arg name="axial_inertia_ratio" default="0.1"/>
  <xacro:arg name="link_radius" default="0.03"/>

  <xacro:property name="ratio" value="${float('$(arg axial_inertia_ratio)')}"/>
  <xacro:property name="radius" value="${float('$(arg link_radius)')}"/>
  <xacro:property name="arms" value="${dict(
      a=dict(L=[float(s) for s in '$(arg a_lengths)'.split()],
             m=[float(s) for s in '$(arg a_masses)'.split()],
             I=[float(s) for s in '$(arg a_inertias)'.split()],
             x=float('$(arg a_mount_x)'), y=float('$(arg a_mount_y)'),
             yaw=float('$(arg a_mount_yaw)')),
      b=dict(L=[float(s) for s in '$(arg b_lengths)'.split()],
             m=[float(s) for s in '$(arg b_masses)'.split()],
             I=[float(s) for s in '$(arg b_inertias)'.split()],
             x=float('$(arg b_mount_x)'), y=float('$(arg b_mount_y)'),
             yaw=float('$(arg b_mount_yaw)')))}"/>

  <material name="base_grey"><color rgba="0.75 0.75 0.78 1.0"/></material>
  <material name="arm_a"><color rgba="0.20 0.55 0.95 1.0"/></material>
  <material name="arm_b"><color rgba="0.95 0.45 0.20 1.0"/></material>
  <material name="ee_marker"><color rgba="0.95 0.95 0.20 1.0"/></material>

  <link name="base">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="$(arg base_mass)"/>
      <inertia ixx="$(arg base_ixx)" ixy="0" ixz="0" iyy="$(arg base_iyy)" iyz="0"
               izz="$(arg base_izz)"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <geometry><box size="$(arg base_size_x) $(arg base_size_y) $(arg base_size_z)"/></geometry>
      <material name="base_grey"/>
    </visual>
  </link>

  <!-- Link i of arm `arm` (0-based), then the rest of the chain. -->
  <xacro:macro name="arm_link" params="arm i">
    <xacro:property name="A" value="${arms[arm]}"/>
    <xacro:property name="l" value="${A['L'][i]}"/>
    <xacro:property name="izz" value="${A['I'][i]}"/>
    <joint name="${arm}_joint${i + 1}" type="revolute">
      <xacro:if value="${i == 0}">
        <parent link="base"/>
        <origin xyz="${A['x']} ${A['y']} 0" rpy="0 0 ${A['yaw']}"/>
      </xacro:if>
      <xacro:unless value="${i == 0}">
        <parent link="${arm}_link${i}"/>
        <origin xyz="${A['L'][i - 1]} 0 0" rpy="0 0 0"/>
      </xacro:unless>
      <child link="${arm}_link${i + 1}"/>
      <axis xyz="0 0 1"/>
      <limit lower="${-2 * pi}" upper="${2 * pi}" effort="1000" velocity="10"/>
    </joint>
    <link name="${arm}_link${i + 1}">
      <inertial>
        <origin xyz="${l / 2} 0 0" rpy="0 0 0"/>
        <mass value="${A['m'][i]}"/>
        <inertia ixx="${ratio * izz}" ixy="0" ixz="0" iyy="${izz}" iyz="0" izz="${izz}"/>
      </inertial>
      <visual>
        <origin xyz="${l / 2} 0 0" rpy="0 ${pi / 2} 0"/>
        <geometry><cylinder radius="${radius}" length="${l}"/></geometry>
        <material name="arm_${arm}"/>
      </visual>
      <visual>
        <origin xyz="0 0 0" rpy="0 0 0"/>
        <geometry><sphere radius="${1.4 * radius}"/></geometry>
        <material name="arm_${arm}"/>
      </visual>
    </link>
    <xacro:if value="${i + 1 &lt; len(A['L'])}">
      <xacro:arm_link arm="${arm}" i="${i + 1}"/>
    </xacro:if>
    <xacro:unless value="${i + 1 &lt; len(A['L'])}">
      <joint name="${arm}_ee_joint" type="fixed">
        <parent link="${arm}_link${i + 1}"/>
        <child link="${arm}_ee"/>
        <origin xyz="${l} 0 0" rpy="0 0 0"/>
      </joint>
      <link name="${arm}_ee">
        <visual>
          <origin xyz="0 0 0" rpy="0 0 0"/>
          <geometry><sphere radius="${1.8 * radius}"/></geometry>
          <material name="ee_marker"/>
        </visual>
      </link>
    </xacro:unless>
  </xacro:macro>

  <!-- The per-arm lists must agree: say so instead of silently dropping entries. -->
  <xacro:macro name="check_arm" params="arm">
    <xacro:property name="A" value="${arms[arm]}"/>
    <xacro:if value="${not (len(A['L']) == len(A['m']) == len(A['I'])) or len(A['L']) == 0}">
      <xacro:element xacro:name="${xacro.fatal('%s_lengths, %s_masses and %s_inertias must list one value per link; they have %d, %d and %d' % (arm, arm, arm, len(A['L']), len(A['m']), len(A['I'])))}"/>
    </xacro:if>
  </xacro:macro>
  <xacro:check_arm arm="a"/>
  <xacro:check_arm arm="b"/>

  <xacro:arm_link arm="a" i="0"/>
  <xacro:arm_link arm="b" i="0"/>
</robot>
