<!-- policy_node alone, flying a real multirotor through PX4 + MAVROS (docs/real_vehicle.md):
     odometry from /mavros/local_position/odom, velocity setpoints (TwistStamped, yaw-aligned
     body frame) to /mavros/setpoint_velocity/cmd_vel, a LaserScan of any beam layout, the goal
     from a geometry_msgs/PoseStamped `goal` topic in any frame tf2 reaches (or ~goal).
     Disabled at start: zero-velocity setpoints at the scan rate (and 20 Hz from the sensor
     watchdog), so PX4 accepts OFFBOARD and hovers; `rosservice call /policy/enable true` (or
     dynamic_reconfigure `enabled`) hands over. `rosservice call /policy/reset_memory` restarts
     the policy's memory. No mavros_msgs needed.
     roslaunch launch/vehicle.launch [scan:=/scan] [action_scale:=0.5] [weights:=FILE] -->
<launch>
  <!-- weight file (its model card beside it) -->
  <arg name="weights" default="$(find dual_memory_policy)/weights/dual_gate.uavw"/>
  <!-- topics (absolute names): the lidar, the goal, MAVROS's odometry and velocity setpoint -->
  <arg name="scan" default="/scan"/>
  <arg name="goal" default="/goal"/>
  <arg name="odom" default="/mavros/local_position/odom"/>
  <arg name="cmd_vel" default="/mavros/setpoint_velocity/cmd_vel"/>
  <!-- (0, 1]: setpoints = the policy's x this; first flights at 0.5 or less, 1.0 = as trained -->
  <arg name="action_scale" default="0.5"/>
  <!-- frames <prefix>/odom (the odometry's), <prefix>/base_stabilized; "" = odom, base_stabilized -->
  <arg name="frame_prefix" default=""/>
  <!-- publish a static identity map -> <prefix>/odom (false when a localisation publishes it) -->
  <arg name="static_map_odom" default="true"/>
  <!-- MAVROS's frame of velocity setpoints: BODY_NED = yaw-aligned body frame, as the policy's
       base_stabilized; "" leaves MAVROS's own setting (LOCAL_NED would fly them in the world frame) -->
  <arg name="mav_frame" default="BODY_NED"/>
  <arg name="config" default="$(find dual_memory_policy)/config/policy_node.yaml"/>
  <arg name="output" default="screen"/>

  <node pkg="dual_memory_policy" type="policy_node" name="policy" output="$(arg output)" required="true">
    <rosparam command="load" file="$(arg config)"/>
    <param name="weights" value="$(arg weights)"/>
    <param name="mode" value="deterministic"/>
    <param name="enabled" value="false"/>
    <param name="zero_when_disabled" value="true"/>
    <param name="action_scale" value="$(arg action_scale)"/>
    <param name="frame_prefix" value="$(arg frame_prefix)"/>
    <remap from="scan" to="$(arg scan)"/>
    <remap from="goal" to="$(arg goal)"/>
    <remap from="mavros/local_position/odom" to="$(arg odom)"/>
    <remap from="mavros/setpoint_velocity/cmd_vel" to="$(arg cmd_vel)"/>
  </node>
  <!-- $(eval) must be a whole attribute value, so the odom frame gets an arg of its own -->
  <arg name="odom_frame" value="$(eval frame_prefix + '/odom' if frame_prefix else 'odom')"/>
  <node if="$(arg static_map_odom)" pkg="dual_memory_policy" type="static_tf.py" name="map_to_odom"
        args="0 0 0 0 map $(arg odom_frame)"/>
  <param if="$(eval mav_frame != '')" name="/mavros/setpoint_velocity/mav_frame" value="$(arg mav_frame)"/>
</launch>
