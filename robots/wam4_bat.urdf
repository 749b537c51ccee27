<?xml version="1.0"?>
<!--
  The 4-DOF Barrett WAM with the wooden bat of Jia, Gardner and Mu (IJRR 2019), written by hand
  from published figures (Barrett WAM User's Manual, libbarrett wam4.conf; see docs/arm.md). Primitive shapes only.

  Kinematics: Barrett's standard DH table (WAM User's Manual; libbarrett config/wam4.conf), each
  joint Rz(theta_i) Tz(d_i) Tx(a_i) Rx(alpha_i):
      i   a [m]    alpha [rad]   d [m]
      1   0        -pi/2         0
      2   0         pi/2         0
      3   0.045    -pi/2         0.55
      4  -0.045     pi/2         0
  A URDF joint puts its variable rotation last (child = origin * Rz(q)), while DH puts it first.
  So every DH joint i is written as two URDF joints:
      wam_j<i>      revolute, origin = identity in DH frame i-1, axis z  -> link wam_j<i>_rotor
      wam_j<i>_dh   fixed, origin = Tz(d_i) Tx(a_i) Rx(alpha_i)          -> link wam_link<i>
  so that the URDF link wam_link<i> IS the DH frame i. Its <inertial> is then the published
  figure unchanged: COM in the DH link frame, inertia tensor about the COM in DH-frame axes.
  (xyz = (a_i, 0, d_i), rpy = (alpha_i, 0, 0).)

  Inertia: libbarrett wam4.conf, "inertial specifications Sept 2008", published in 1e-6 kg m^2,
  here in kg m^2. Link 4 is the 4-DOF forearm (blank outer link).

  Bat (paper, Sections 4.1 and 5.2; mount inferred, see docs/arm.md): a slim rectangular board,
  length l_b = 0.21 m, mass 0.3433 kg; width 0.15 m (normal to the work plane) and thickness
  0.015 m are this project's estimates (config/arm.toml [bat]). Its centre line lies on the
  forearm axis z4 and starts at the mounting point 0.405 m along z4 from the DH frame 4 origin,
  i.e. 0.405 m along the forearm from the elbow and -0.045 m (= a_4) laterally from the joint-4
  axis. Then the planar link 2 (joint 4 axis -> mount) has length sqrt(0.405^2 + 0.045^2) =
  0.4075 m and the bat is turned atan(0.045 / 0.405) = 0.1107 rad from it: the paper's l2, phi_b.
  The bat's face normals lie in the work plane (along x4); its width is along y4 (the joint-4 axis).

  Frames: bat_mount (centre line at the mount, z along the bat), bat_tip (centre line at the far
  end), bat_front / bat_back (centre of each face, z = outward face normal, y = y4 normal to the
  work plane). Which face is the paper's "front" (Section 4.1: visited first by a counterclockwise
  traversal starting at link 2's end) is derived by wambat/arm.py and checked in tests/test_arm.py.
-->
<robot name="wam4_bat">

  <!-- Mounting surface. Joint 1 sits 0.346 m above it (several public WAM models). The base is
       fixed, so its mass is irrelevant to the dynamics and not given. -->
  <link name="wam_base">
    <visual>
      <origin xyz="0 0 0.173" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.346"/></geometry>
      <material name="wam_grey"><color rgba="0.75 0.75 0.78 1"/></material>
    </visual>
    <collision>
      <origin xyz="0 0 0.173" rpy="0 0 0"/>
      <geometry><cylinder radius="0.09" length="0.346"/></geometry>
    </collision>
  </link>

  <!-- DH frame 0: on the joint-1 axis at shoulder height; the paper's world origin lies here
       (joint 1 and joint 2 axes intersect). -->
  <joint name="wam_shoulder_height" type="fixed">
    <parent link="wam_base"/>
    <child link="wam_dh0"/>
    <origin xyz="0 0 0.346" rpy="0 0 0"/>
  </joint>
  <link name="wam_dh0"/>

  <!-- ===================== joint 1 (locked in this project) ===================== -->
  <!-- Range: manual, +-2.6 rad. Effort: continuous joint torque, 1.490 N m x 42 ~ 63 N m (derived).
       Velocity: not published here; the joint is locked, so the paper's J1 figure (1.6 rad/s) is
       used as a conservative value and never read. -->
  <joint name="wam_j1" type="revolute">
    <parent link="wam_dh0"/>
    <child link="wam_j1_rotor"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.6" upper="2.6" effort="63" velocity="1.6"/>
  </joint>
  <link name="wam_j1_rotor"/>
  <!-- DH row 1: a = 0, alpha = -pi/2, d = 0 -->
  <joint name="wam_j1_dh" type="fixed">
    <parent link="wam_j1_rotor"/>
    <child link="wam_link1"/>
    <origin xyz="0 0 0" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="wam_link1">
    <inertial>
      <origin xyz="-0.00443 0.12189 -0.00066" rpy="0 0 0"/>
      <mass value="10.7677"/>
      <inertia ixx="0.13488033" ixy="-0.00213041" ixz="-0.00012485"
               iyy="0.11328369" iyz="0.00068555" izz="0.09046330"/>
    </inertial>
    <!-- shoulder housing, below the joint-2 axis (y1 points down at joint 1 = 0) -->
    <visual>
      <origin xyz="0 0.12 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.2"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0.12 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.1" length="0.2"/></geometry>
    </collision>
  </link>

  <!-- ===================== joint 2 = the paper's J1 ===================== -->
  <!-- Range: manual, +-2.0 rad. Effort: two 1.490 N m motors through the J2/J3 differential, 2 x 28.25 ~ 84 N m (derived).
       Velocity: the paper's Omega_1 = 1.6 rad/s (its own choice; config/arm.toml is authoritative). -->
  <joint name="wam_j2" type="revolute">
    <parent link="wam_link1"/>
    <child link="wam_j2_rotor"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.0" upper="2.0" effort="84" velocity="1.6"/>
  </joint>
  <link name="wam_j2_rotor"/>
  <!-- DH row 2: a = 0, alpha = pi/2, d = 0 -->
  <joint name="wam_j2_dh" type="fixed">
    <parent link="wam_j2_rotor"/>
    <child link="wam_link2"/>
    <origin xyz="0 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="wam_link2">
    <inertial>
      <origin xyz="-0.00237 0.03106 0.01542" rpy="0 0 0"/>
      <mass value="3.8749"/>
      <inertia ixx="0.02140958" ixy="0.00027172" ixz="0.00002461"
               iyy="0.01377875" iyz="-0.00181920" izz="0.01558906"/>
    </inertial>
    <!-- shoulder pitch housing: a sphere around the joint-2 axis -->
    <visual>
      <geometry><sphere radius="0.08"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <geometry><sphere radius="0.08"/></geometry>
    </collision>
  </link>

  <!-- ===================== joint 3 (locked in this project) ===================== -->
  <!-- Range: manual, +-2.8 rad. Effort: 2 x 1.490 N m x 16.82 ~ 50 N m (derived).
       Velocity: the joint is locked, so this is never read; the paper's J2 figure (5 rad/s). -->
  <joint name="wam_j3" type="revolute">
    <parent link="wam_link2"/>
    <child link="wam_j3_rotor"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-2.8" upper="2.8" effort="50" velocity="5.0"/>
  </joint>
  <link name="wam_j3_rotor"/>
  <!-- DH row 3: a = 0.045, alpha = -pi/2, d = 0.55 -->
  <joint name="wam_j3_dh" type="fixed">
    <parent link="wam_j3_rotor"/>
    <child link="wam_link3"/>
    <origin xyz="0.045 0 0.55" rpy="-1.5707963267948966 0 0"/>
  </joint>
  <link name="wam_link3">
    <inertial>
      <origin xyz="-0.03826 0.20751 0.00003" rpy="0 0 0"/>
      <mass value="1.8023"/>
      <inertia ixx="0.05911077" ixy="-0.00249612" ixz="0.00000738"
               iyy="0.00324550" iyz="-0.00001767" izz="0.05927043"/>
    </inertial>
    <!-- upper arm: a tube along -y3 from the elbow back to the shoulder, 0.045 m off the elbow axis -->
    <visual>
      <origin xyz="-0.045 0.275 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.55"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <origin xyz="-0.045 0.275 0" rpy="1.5707963267948966 0 0"/>
      <geometry><cylinder radius="0.045" length="0.55"/></geometry>
    </collision>
    <!-- elbow housing around the joint-4 axis (z3) -->
    <visual>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <geometry><cylinder radius="0.05" length="0.11"/></geometry>
    </collision>
  </link>

  <!-- ===================== joint 4 = the paper's J2 ===================== -->
  <!-- Range: manual, -0.9 to 3.1 rad. Effort: 1.490 N m x 18 ~ 27 N m (derived).
       Velocity: the paper's Omega_2 = 5 rad/s. -->
  <joint name="wam_j4" type="revolute">
    <parent link="wam_link3"/>
    <child link="wam_j4_rotor"/>
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.9" upper="3.1" effort="27" velocity="5.0"/>
  </joint>
  <link name="wam_j4_rotor"/>
  <!-- DH row 4: a = -0.045, alpha = pi/2, d = 0 -->
  <joint name="wam_j4_dh" type="fixed">
    <parent link="wam_j4_rotor"/>
    <child link="wam_link4"/>
    <origin xyz="-0.045 0 0" rpy="1.5707963267948966 0 0"/>
  </joint>
  <link name="wam_link4">
    <inertial>
      <origin xyz="0.01095 -0.00003 0.14054" rpy="0 0 0"/>
      <mass value="1.0651"/>
      <inertia ixx="0.01848577" ixy="0.00000219" ixz="-0.00160868"
               iyy="0.01891658" iyz="0.00000515" izz="0.00197517"/>
    </inertial>
    <!-- forearm tube along z4 up to the tool plate -->
    <visual>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.36"/></geometry>
      <material name="wam_grey"/>
    </visual>
    <collision>
      <origin xyz="0 0 0.18" rpy="0 0 0"/>
      <geometry><cylinder radius="0.03" length="0.36"/></geometry>
    </collision>
  </link>

  <!-- Tool plate: d = 0.36 m along z4 (libbarrett; the manual gives 0.35 with the blank outer link). -->
  <joint name="wam_tool_plate" type="fixed">
    <parent link="wam_link4"/>
    <child link="wam_tool"/>
    <origin xyz="0 0 0.36" rpy="0 0 0"/>
  </joint>
  <link name="wam_tool"/>

  <!-- ===================== the bat ===================== -->
  <!-- Mount: 0.405 m along z4 (0.045 m beyond the tool plate: the bat's short handle, paper
       note 16), on the forearm axis, i.e. a_4 = -0.045 m lateral from the joint-4 axis.
       An inference: the mount is not published (config/arm.toml [bat] mount_along, mount_lateral). -->
  <joint name="bat_mount_joint" type="fixed">
    <parent link="wam_link4"/>
    <child link="bat_mount"/>
    <origin xyz="0 0 0.405" rpy="0 0 0"/>
  </joint>
  <link name="bat_mount">
    <!-- handle between the tool plate and the board (visual only; its mass is in the bat's) -->
    <visual>
      <origin xyz="0 0 -0.0225" rpy="0 0 0"/>
      <geometry><cylinder radius="0.012" length="0.045"/></geometry>
      <material name="bat_wood"><color rgba="0.80 0.60 0.35 1"/></material>
    </visual>
  </link>

  <!-- Board: centre at 0.105 m (l_b / 2) along the bat axis. Mass 0.3433 kg (paper). Inertia of a
       uniform box (thickness 0.015 along x, width 0.15 along y, length 0.21 along z; 727 kg/m^3, a hardwood):
       Ixx = m (w^2 + l^2) / 12, Iyy = m (t^2 + l^2) / 12, Izz = m (t^2 + w^2) / 12. -->
  <joint name="bat_board_joint" type="fixed">
    <parent link="bat_mount"/>
    <child link="bat_board"/>
    <origin xyz="0 0 0.105" rpy="0 0 0"/>
  </joint>
  <link name="bat_board">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="0.3433"/>
      <inertia ixx="0.00190531500" ixy="0" ixz="0"
               iyy="0.00126806437" iyz="0" izz="0.00065012437"/>
    </inertial>
    <visual>
      <geometry><box size="0.015 0.15 0.21"/></geometry>
      <material name="bat_wood"/>
    </visual>
    <collision>
      <geometry><box size="0.015 0.15 0.21"/></geometry>
    </collision>
  </link>

  <!-- Far end of the centre line: l_b = 0.21 m from the mount. -->
  <joint name="bat_tip_joint" type="fixed">
    <parent link="bat_mount"/>
    <child link="bat_tip"/>
    <origin xyz="0 0 0.21" rpy="0 0 0"/>
  </joint>
  <link name="bat_tip"/>

  <!-- Faces: +-thickness / 2 = +-0.0075 m from the centre line along x, at mid-length.
       z = outward face normal, y = y4 (normal to the work plane), x = y cross z. -->
  <joint name="bat_front_joint" type="fixed">
    <parent link="bat_mount"/>
    <child link="bat_front"/>
    <origin xyz="-0.0075 0 0.105" rpy="0 -1.5707963267948966 0"/>
  </joint>
  <link name="bat_front"/>
  <joint name="bat_back_joint" type="fixed">
    <parent link="bat_mount"/>
    <child link="bat_back"/>
    <origin xyz="0.0075 0 0.105" rpy="0 1.5707963267948966 0"/>
  </joint>
  <link name="bat_back"/>

</robot>
