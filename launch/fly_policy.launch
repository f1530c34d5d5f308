<!-- The simulator in real time flown by a policy (deterministic, enabled from the start).
     roslaunch launch/fly_policy.launch weights:=/path/to/policy.uavw [layout:=0] [seed:=1] [ns:=uav0]
     (docs/policy_node.md shows how to export an untrained policy to try it with) -->
<launch>
  <arg name="ns" default="uav0"/>
  <!-- weight file to fly (docs/weight_format.md) -->
  <arg name="weights"/>
  <!-- layouts the episodes cycle through, e.g. "[0,1,2]"; 6..11 have moving obstacles -->
  <arg name="layout" default="0"/>
  <arg name="layouts" default="[$(arg layout)]"/>
  <arg name="seed" default="1"/>
  <arg name="mode" default="deterministic"/>

  <include file="$(dirname)/sim.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="mode" value="realtime"/>
    <arg name="layouts" value="$(arg layouts)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="output" value="log"/>
  </include>
  <include file="$(dirname)/policy.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="weights" value="$(arg weights)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="enabled" value="true"/>
  </include>
</launch>
