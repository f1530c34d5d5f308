<!-- policy_node alone, in vehicle namespace ns: subscribes /<ns>/scan, /<ns>/mavros/local_position/odom
     and /<ns>/episode, publishes /<ns>/mavros/setpoint_velocity/cmd_vel (docs/policy_node.md).
     roslaunch launch/policy.launch weights:=/path/to/policy.uavw [ns:=uav0] [mode:=deterministic|explore] [enabled:=false] -->
<launch>
  <!-- vehicle namespace: topics /<ns>/..., frames <ns>/odom, <ns>/base_stabilized -->
  <arg name="ns" default="uav0"/>
  <!-- weight file (required by the node; empty leaves ~weights to be set elsewhere, e.g. by a test) -->
  <arg name="weights" default=""/>
  <!-- deterministic: mean action (flying, evaluation); explore: sampled action (training) -->
  <arg name="mode" default="deterministic"/>
  <!-- publish setpoints from the start (simulation) or only after ~enable (real vehicles) -->
  <arg name="enabled" default="false"/>
  <!-- parameter file; launch args override its weights, mode and enabled -->
  <arg name="config" default="$(find dual_memory_policy)/config/policy_node.yaml"/>
  <arg name="output" default="screen"/>

  <group ns="$(arg ns)">
    <node pkg="dual_memory_policy" type="policy_node" name="policy" output="$(arg output)" required="true">
      <rosparam command="load" file="$(arg config)"/>
      <param if="$(eval weights != '')" name="weights" value="$(arg weights)"/>
      <param name="mode" value="$(arg mode)"/>
      <param name="enabled" value="$(arg enabled)"/>
    </node>
  </group>
</launch>
