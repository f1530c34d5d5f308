<!-- Lockstep ROS-path benchmark: the sim in lockstep + an echo client that answers each scan at
     once. The client is required: when it has printed its figures, roslaunch stops everything. -->
<launch>
  <arg name="steps" default="5000"/>
  <include file="$(dirname)/../../../launch/sim.launch">
    <arg name="ns" value="uav0"/>
    <arg name="mode" value="lockstep"/>
    <arg name="output" value="log"/>
  </include>
  <group ns="uav0">
    <node pkg="uav_sim" type="bench_lockstep_client" name="bench_lockstep_client" output="screen" required="true">
      <param name="steps" value="$(arg steps)"/>
    </node>
  </group>
</launch>
