<!-- `make fly PILOT=scripted`: the simulator in real time and the scripted waypoint pilot, which prints each
     episode's outcome and ends the launch after `episodes` episodes (0 = fly forever).
     roslaunch launch/fly.launch [episodes:=3] [layout:=0] [seed:=1] [ns:=uav0] [mode:=realtime]
       [viz:=true] [record:=true] [bag:=runs/bags/fly] -->
<launch>
  <arg name="ns" default="uav0"/>
  <!-- episodes to fly before shutting down; 0 = forever -->
  <arg name="episodes" default="3"/>
  <!-- layouts the episodes cycle through, e.g. "[0,1,2]"; 6..11 have moving obstacles -->
  <arg name="layout" default="0"/>
  <arg name="layouts" default="[$(arg layout)]"/>
  <arg name="seed" default="1"/>
  <!-- realtime (make fly) or lockstep: the same flight as fast as the pilot answers -->
  <arg name="mode" default="realtime"/>
  <!-- pilot's forward speed in free space [m/s] -->
  <arg name="cruise_mps" default="2.0"/>

  <!-- rviz (launch/rviz/uav_nav.rviz) on this vehicle -->
  <arg name="viz" default="false"/>
  <!-- record the flight into <bag>_<date>.bag (launch/record.launch; python -m ppo_trainer.bag_report BAG) -->
  <arg name="record" default="false"/>
  <arg name="bag" default="$(dirname)/../runs/bags/fly"/>

  <include file="$(dirname)/sim.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="layouts" value="$(arg layouts)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="output" value="log"/>
    <arg name="viz" value="$(arg viz)"/>
  </include>
  <include if="$(arg record)" file="$(dirname)/record.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="prefix" value="$(arg bag)"/>
  </include>
  <group ns="$(arg ns)">
    <node pkg="uav_sim" type="waypoint_pilot.py" name="waypoint_pilot" output="screen" required="true">
      <param name="cruise_mps" value="$(arg cruise_mps)"/>
    </node>
    <node pkg="uav_sim" type="episode_monitor.py" name="episode_monitor" output="screen" required="true">
      <param name="episodes" value="$(arg episodes)"/>
    </node>
  </group>
</launch>
