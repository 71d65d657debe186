<!-- The hybrid tail + wheel robot, HybridParams.default(), written by
     reorient.robot.builders.hybrid(HybridParams.default()).to_urdf() for the urdf-fall scenario. -->
<robot name="hybrid_tail_wheel">
  <link name="body">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
      <mass value="1.2" />
      <inertia ixx="0.0026099999999999995" ixy="0.0" ixz="0.0" iyy="0.00436" iyz="0.0" izz="0.0062499999999999995" />
    </inertial>
  </link>
  <link name="tail_link">
    <inertial>
      <origin xyz="0.0 0.0 0.25" rpy="0 0 0" />
      <mass value="0.15" />
      <inertia ixx="0.0" ixy="0.0" ixz="0.0" iyy="0.0" iyz="0.0" izz="0.0" />
    </inertial>
  </link>
  <link name="wheel_1_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
      <mass value="0.08" />
      <inertia ixx="5.000000000000001e-05" ixy="0.0" ixz="0.0" iyy="0.00010000000000000002" iyz="0.0" izz="5.000000000000001e-05" />
    </inertial>
  </link>
  <link name="wheel_2_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
      <mass value="0.08" />
      <inertia ixx="5.000000000000001e-05" ixy="0.0" ixz="0.0" iyy="0.00010000000000000002" iyz="0.0" izz="5.000000000000001e-05" />
    </inertial>
  </link>
  <link name="wheel_3_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
      <mass value="0.08" />
      <inertia ixx="5.000000000000001e-05" ixy="0.0" ixz="0.0" iyy="0.00010000000000000002" iyz="0.0" izz="5.000000000000001e-05" />
    </inertial>
  </link>
  <link name="wheel_4_link">
    <inertial>
      <origin xyz="0.0 0.0 0.0" rpy="0 0 0" />
      <mass value="0.08" />
      <inertia ixx="5.000000000000001e-05" ixy="0.0" ixz="0.0" iyy="0.00010000000000000002" iyz="0.0" izz="5.000000000000001e-05" />
    </inertial>
  </link>
  <joint name="tail" type="revolute">
    <origin xyz="-0.1 0.0 0.0" rpy="0.0 0.0 0.0" />
    <parent link="body" />
    <child link="tail_link" />
    <axis xyz="1.0 0.0 0.0" />
    <limit lower="-2.0943951023931953" upper="2.0943951023931953" effort="0.6" velocity="25.0" />
  </joint>
  <joint name="wheel_1" type="continuous">
    <origin xyz="0.06 0.07 -0.03" rpy="0.0 0.0 0.0" />
    <parent link="body" />
    <child link="wheel_1_link" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="0.1" velocity="600.0" />
  </joint>
  <joint name="wheel_2" type="continuous">
    <origin xyz="0.06 -0.07 -0.03" rpy="0.0 0.0 0.0" />
    <parent link="body" />
    <child link="wheel_2_link" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="0.1" velocity="600.0" />
  </joint>
  <joint name="wheel_3" type="continuous">
    <origin xyz="-0.06 0.07 -0.03" rpy="0.0 0.0 0.0" />
    <parent link="body" />
    <child link="wheel_3_link" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="0.1" velocity="600.0" />
  </joint>
  <joint name="wheel_4" type="continuous">
    <origin xyz="-0.06 -0.07 -0.03" rpy="0.0 0.0 0.0" />
    <parent link="body" />
    <child link="wheel_4_link" />
    <axis xyz="0.0 1.0 0.0" />
    <limit effort="0.1" velocity="600.0" />
  </joint>
</robot>
