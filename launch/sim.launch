<!-- One simulated multirotor (uav_sim_node) in namespace ns, parameters from
     src/uav_sim/config/uav_sim.yaml. Topics /<ns>/scan, /<ns>/mavros/..., frames <ns>/...;
     see docs/ros_interface.md.
     roslaunch launch/sim.launch [ns:=uav0] [mode:=realtime|lockstep] [layout:=0] [seed:=1] [viz:=true] -->
<launch>
  <!-- vehicle namespace: topics /<ns>/..., tf frames <ns>/odom, <ns>/base_link, ... -->
  <arg name="ns" default="uav0"/>
  <!-- realtime: 20 Hz wall clock; lockstep: one 50 ms step per answered scan, /clock published -->
  <arg name="mode" default="realtime"/>
  <!-- layout flown by every episode (0..5 static, 6..11 moving obstacles, >= 100 unseen) -->
  <arg name="layout" default="0"/>
  <!-- or a YAML list the episodes cycle through, e.g. layouts:="[0,1,2,3,4,5]" -->
  <arg name="layouts" default="[$(arg layout)]"/>
  <!-- first seed of the episode sequence (>= 1) -->
  <arg name="seed" default="1"/>
  <!-- start the next episode of the sequence when one ends (false: wait for reset_episode) -->
  <arg name="auto_reset" default="true"/>
  <!-- parameter file (defaults = config.hpp) -->
  <arg name="config" default="$(find uav_sim)/config/uav_sim.yaml"/>
  <arg name="output" default="screen"/>
  <!-- start rviz with launch/rviz/uav_nav.rviz in the vehicle's namespace -->
  <arg name="viz" default="false"/>

  <!-- In lockstep the sim owns /clock; every node of this master then runs on sim time. -->
  <param name="/use_sim_time" value="$(eval mode == 'lockstep')"/>

  <group ns="$(arg ns)">
    <node pkg="uav_sim" type="uav_sim_node" name="uav_sim" output="$(arg output)" required="true">
      <rosparam command="load" file="$(arg config)"/>
      <param name="mode" value="$(arg mode)"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="auto_reset" value="$(arg auto_reset)"/>
      <rosparam param="layouts" subst_value="true">$(arg layouts)</rosparam>
    </node>
  </group>
  <include if="$(arg viz)" file="$(dirname)/rviz.launch">
    <arg name="ns" value="$(arg ns)"/>
  </include>
</launch>
