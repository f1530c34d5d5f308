<!-- Lockstep fleet benchmark: four vehicles in one sim process sharing /clock, one echo client
     per vehicle. Each client reports the shared clock's ticks per second; vehicle steps per
     second are four times that. The first client to finish ends the launch. -->
<launch>
  <arg name="steps" default="3000"/>
  <param name="/use_sim_time" value="true"/>
  <node pkg="uav_sim" type="uav_sim_node" name="uav_sim_fleet" output="log" required="true">
    <rosparam command="load" file="$(find uav_sim)/config/uav_sim.yaml"/>
    <param name="mode" value="lockstep"/>
    <rosparam param="vehicles">[uav0, uav1, uav2, uav3]</rosparam>
    <rosparam param="layouts">[0, 1, 2, 3, 4, 5]</rosparam>
  </node>
  <node ns="uav0" pkg="uav_sim" type="bench_lockstep_client" name="client" output="screen" required="true">
    <param name="steps" value="$(arg steps)"/>
    <param name="bench_name" value="sim.lockstep_fleet4"/>
    <param name="vehicles" value="4"/>
  </node>
  <node ns="uav1" pkg="uav_sim" type="bench_lockstep_client" name="client" output="log">
    <param name="steps" value="$(eval int(arg('steps')) + 1000)"/>
  </node>
  <node ns="uav2" pkg="uav_sim" type="bench_lockstep_client" name="client" output="log">
    <param name="steps" value="$(eval int(arg('steps')) + 1000)"/>
  </node>
  <node ns="uav3" pkg="uav_sim" type="bench_lockstep_client" name="client" output="log">
    <param name="steps" value="$(eval int(arg('steps')) + 1000)"/>
  </node>
</launch>
