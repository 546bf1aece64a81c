<?xml version="1.0"?>
<!--
  The Honker 2000 off-road vehicle (Makowski & Knap 2018) for the honker simulator.

  Standard URDF carries what URDF can say: links with their inertials (body, two axles, four
  wheels), the joints that give each axle its heave (prismatic, z) and roll (revolute, x) relative
  to the body, with the bump and rebound stops as joint limits, the wheels spinning on their axles
  (continuous, y), visuals and collisions. Frames: x forward, y left, z up; the body link's frame is
  at its centre of mass; joint origins are at static ride height.

  What URDF cannot say is in the `honker:` namespace (urn:honker:suspension:1), one element per
  corner (FL, FR, RL, RR):

    <honker:leaf_spring corner joint rate_npm seat_y_m [friction_n friction_decay_m]/>
        a leaf spring between body and axle acting vertically at the seat y = seat_y_m (m, in the
        axle frame), rate in N/m; `joint` names the axle's heave joint. A multi-leaf spring's
        interleaf friction, optional: the friction force (N) and the deflection over which it
        builds up (m) of Fancher et al.'s model (docs/MODEL.md §10); without them the spring is
        linear, as here.
    <honker:damper corner joint file stock body_mount axle_mount/>
        the corner's damper: `file` is its MR damper data file (omit it for a corner that keeps its
        stock damper), `stock` the stock damper's file (both relative to this file); mounts are
        points "x y z" in m in the body frame and in the axle frame. The damper acts along the
        line between them (vertical here).
    <honker:tyre corner joint radius_m rate_npm damping_nspm/>
        the tyre of the wheel on `joint` (its spin joint): free radius (m), vertical rate (N/m) and
        damping (N s/m); a point contact under the wheel centre that cannot pull. Its grip on the
        ground, each attribute optional: slip_stiffness_n (N per unit slip), cornering_stiffness_nprad
        (N/rad), mu (on grounds that give none), relaxation_length_m (m), rolling_resistance (-).
        The law is the brush model with a relaxation length (plugin/src/tyre.rs).

  and one for the vehicle:

    <honker:drive driven steered drive_torque_nm brake_torque_nm brake_front_share max_steer_rad/>
        the driven and the steered wheels (corner names), drive torque at full throttle and brake
        torque at full brake (N m at the wheels, all together; the drive split equally, as open
        differentials split it), the front brakes' share, the largest steering angle (rad). The
        steered wheels turn by Ackermann's geometry; URDF has no steering joint here, so the
        steering turns the tyre's frame on the wheel (its force and slip), not the wheel body.

  The loader (src/urdf.rs) reads the standard part with urdf-rs and the extension with an XML
  parser on the same file, and checks both against each other (every joint an extension names
  exists, every corner has one spring, one damper and one tyre).

  The drive figures are the Honker 2000's: the 2.4 l diesel's 195 N m through first gear (4.07),
  the transfer box (1.0) and the axles (4.3) give some 3400 N m at the wheels; rear-wheel drive
  and the front axle engaged, as off road (all four driven); brakes that lock the wheels on dry
  ground.
-->
<robot name="honker2000" xmlns:honker="urn:honker:suspension:1">
  <material name="body_green"><color rgba="0.30 0.36 0.22 1"/></material>
  <material name="axle_grey"><color rgba="0.25 0.25 0.27 1"/></material>
  <material name="tyre_black"><color rgba="0.06 0.06 0.06 1"/></material>

  <link name="body">
    <!-- Sprung mass: body on frame. Yaw inertia is not given by the paper (it does not enter the
         vertical model); 12 500 kg m^2 is a plausible value. -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="2350.0"/>
      <inertia ixx="2054.0" ixy="0" ixz="0" iyy="11897.0" iyz="0" izz="12500.0"/>
    </inertial>
    <visual>
      <origin xyz="-0.20 0 0.15" rpy="0 0 0"/>
      <geometry><box size="4.20 1.85 1.00"/></geometry>
      <material name="body_green"/>
    </visual>
    <visual>
      <origin xyz="-0.55 0 0.85" rpy="0 0 0"/>
      <geometry><box size="2.60 1.75 0.50"/></geometry>
      <material name="body_green"/>
    </visual>
    <collision>
      <origin xyz="-0.20 0 0.15" rpy="0 0 0"/>
      <geometry><box size="4.20 1.85 1.00"/></geometry>
    </collision>
  </link>

  <link name="front_heave">
    <!-- Massless carrier between the heave and roll freedoms of the front axle. -->
  </link>
  <link name="front_axle">
    <!-- The axle tube; with its two wheels it makes the 100 kg, 64 kg m^2 (roll) axle of the model. -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="40.0"/>
      <inertia ixx="22.3465" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="22.3465"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.07" length="1.50"/></geometry>
      <material name="axle_grey"/>
    </visual>
  </link>
  <joint name="front_suspension_heave" type="prismatic">
    <!-- Axle centre at static ride height, from the body's centre of mass. Joint coordinate:
         axle up relative to body (compression). Limits: rebound stop -0.10 m, bump stop +0.08 m. -->
    <origin xyz="1.45 0 -0.572" rpy="0 0 0"/>
    <parent link="body"/>
    <child link="front_heave"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.10" upper="0.08" effort="100000" velocity="5"/>
  </joint>
  <joint name="front_suspension_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="front_heave"/>
    <child link="front_axle"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.20" upper="0.20" effort="100000" velocity="5"/>
  </joint>
  <link name="rear_heave">
    <!-- Massless carrier between the heave and roll freedoms of the rear axle. -->
  </link>
  <link name="rear_axle">
    <!-- The axle tube; with its two wheels it makes the 100 kg, 64 kg m^2 (roll) axle of the model. -->
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="40.0"/>
      <inertia ixx="22.3465" ixy="0" ixz="0" iyy="1.0" iyz="0" izz="22.3465"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.07" length="1.50"/></geometry>
      <material name="axle_grey"/>
    </visual>
  </link>
  <joint name="rear_suspension_heave" type="prismatic">
    <!-- Axle centre at static ride height, from the body's centre of mass. Joint coordinate:
         axle up relative to body (compression). Limits: rebound stop -0.10 m, bump stop +0.08 m. -->
    <origin xyz="-1.45 0 -0.572" rpy="0 0 0"/>
    <parent link="body"/>
    <child link="rear_heave"/>
    <axis xyz="0 0 1"/>
    <limit lower="-0.10" upper="0.08" effort="100000" velocity="5"/>
  </joint>
  <joint name="rear_suspension_roll" type="revolute">
    <origin xyz="0 0 0" rpy="0 0 0"/>
    <parent link="rear_heave"/>
    <child link="rear_axle"/>
    <axis xyz="1 0 0"/>
    <limit lower="-0.20" upper="0.20" effort="100000" velocity="5"/>
  </joint>
  <link name="wheel_fl">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="0.9" ixy="0" ixz="0" iyy="1.6" iyz="0" izz="0.9"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.40" length="0.24"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.40" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="wheel_fl_spin" type="continuous">
    <origin xyz="0 0.815 0" rpy="0 0 0"/>
    <parent link="front_axle"/>
    <child link="wheel_fl"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_fr">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="0.9" ixy="0" ixz="0" iyy="1.6" iyz="0" izz="0.9"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.40" length="0.24"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.40" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="wheel_fr_spin" type="continuous">
    <origin xyz="0 -0.815 0" rpy="0 0 0"/>
    <parent link="front_axle"/>
    <child link="wheel_fr"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_rl">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="0.9" ixy="0" ixz="0" iyy="1.6" iyz="0" izz="0.9"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.40" length="0.24"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.40" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="wheel_rl_spin" type="continuous">
    <origin xyz="0 0.815 0" rpy="0 0 0"/>
    <parent link="rear_axle"/>
    <child link="wheel_rl"/>
    <axis xyz="0 1 0"/>
  </joint>
  <link name="wheel_rr">
    <inertial>
      <origin xyz="0 0 0" rpy="0 0 0"/>
      <mass value="30.0"/>
      <inertia ixx="0.9" ixy="0" ixz="0" iyy="1.6" iyz="0" izz="0.9"/>
    </inertial>
    <visual>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.40" length="0.24"/></geometry>
      <material name="tyre_black"/>
    </visual>
    <collision>
      <origin xyz="0 0 0" rpy="1.5707963 0 0"/>
      <geometry><cylinder radius="0.40" length="0.24"/></geometry>
    </collision>
  </link>
  <joint name="wheel_rr_spin" type="continuous">
    <origin xyz="0 -0.815 0" rpy="0 0 0"/>
    <parent link="rear_axle"/>
    <child link="wheel_rr"/>
    <axis xyz="0 1 0"/>
  </joint>

  <honker:leaf_spring corner="FL" joint="front_suspension_heave" rate_npm="52000" seat_y_m="0.515"/>
  <honker:damper corner="FL" joint="front_suspension_heave" file="dampers/paper-sim.toml" stock="dampers/stock.toml" body_mount="1.45 0.515 -0.272" axle_mount="0 0.515 0"/>
  <honker:tyre corner="FL" joint="wheel_fl_spin" radius_m="0.40" rate_npm="284000" damping_nspm="240" slip_stiffness_n="100000" cornering_stiffness_nprad="70000" mu="0.9" relaxation_length_m="0.4" rolling_resistance="0.015"/>
  <honker:leaf_spring corner="FR" joint="front_suspension_heave" rate_npm="52000" seat_y_m="-0.515"/>
  <honker:damper corner="FR" joint="front_suspension_heave" file="dampers/paper-sim.toml" stock="dampers/stock.toml" body_mount="1.45 -0.515 -0.272" axle_mount="0 -0.515 0"/>
  <honker:tyre corner="FR" joint="wheel_fr_spin" radius_m="0.40" rate_npm="284000" damping_nspm="240" slip_stiffness_n="100000" cornering_stiffness_nprad="70000" mu="0.9" relaxation_length_m="0.4" rolling_resistance="0.015"/>
  <honker:leaf_spring corner="RL" joint="rear_suspension_heave" rate_npm="52000" seat_y_m="0.515"/>
  <honker:damper corner="RL" joint="rear_suspension_heave" file="dampers/paper-sim.toml" stock="dampers/stock.toml" body_mount="-1.45 0.515 -0.272" axle_mount="0 0.515 0"/>
  <honker:tyre corner="RL" joint="wheel_rl_spin" radius_m="0.40" rate_npm="284000" damping_nspm="240" slip_stiffness_n="100000" cornering_stiffness_nprad="70000" mu="0.9" relaxation_length_m="0.4" rolling_resistance="0.015"/>
  <honker:leaf_spring corner="RR" joint="rear_suspension_heave" rate_npm="52000" seat_y_m="-0.515"/>
  <honker:damper corner="RR" joint="rear_suspension_heave" file="dampers/paper-sim.toml" stock="dampers/stock.toml" body_mount="-1.45 -0.515 -0.272" axle_mount="0 -0.515 0"/>
  <honker:tyre corner="RR" joint="wheel_rr_spin" radius_m="0.40" rate_npm="284000" damping_nspm="240" slip_stiffness_n="100000" cornering_stiffness_nprad="70000" mu="0.9" relaxation_length_m="0.4" rolling_resistance="0.015"/>
  <honker:drive driven="FL FR RL RR" steered="FL FR" drive_torque_nm="3400" brake_torque_nm="14000" brake_front_share="0.6" max_steer_rad="0.6"/>
</robot>
