<!-- The simulator in real time flown by a policy (deterministic, enabled from the start); an
     episode monitor prints each episode's outcome and a summary, and ends the launch after
     `episodes` episodes (0 = fly forever). `make fly` runs it with the shipped weights.
     roslaunch launch/fly_policy.launch [weights:=/path/to/policy.uavw] [layouts:="[0,6]"] [seed:=1]
       [episodes:=0] [ns:=uav0] [viz:=true] [record:=true] [bag:=runs/bags/fly_policy] -->
<launch>
  <arg name="ns" default="uav0"/>
  <!-- weight file to fly (docs/weight_format.md); default: the shipped dual-memory policy -->
  <arg name="weights" default="$(find dual_memory_policy)/weights/dual_gate.uavw"/>
  <!-- episodes to fly before shutting down; 0 = forever -->
  <arg name="episodes" default="0"/>
  <!-- layouts the episodes cycle through, e.g. "[0,1,2]"; 6..11 have moving obstacles -->
  <arg name="layout" default="0"/>
  <arg name="layouts" default="[$(arg layout)]"/>
  <arg name="seed" default="1"/>
  <arg name="mode" default="deterministic"/>

  <!-- rviz (launch/rviz/uav_nav.rviz) on this vehicle -->
  <arg name="viz" default="false"/>
  <!-- record the flight into <bag>_<date>.bag (launch/record.launch; python -m ppo_trainer.bag_report BAG) -->
  <arg name="record" default="false"/>
  <arg name="bag" default="$(dirname)/../runs/bags/fly_policy"/>

  <include file="$(dirname)/sim.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="mode" value="realtime"/>
    <arg name="layouts" value="$(arg layouts)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="output" value="log"/>
    <arg name="viz" value="$(arg viz)"/>
  </include>
  <include if="$(arg record)" file="$(dirname)/record.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="prefix" value="$(arg bag)"/>
  </include>
  <include file="$(dirname)/policy.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="weights" value="$(arg weights)"/>
    <arg name="mode" value="$(arg mode)"/>
    <arg name="enabled" value="true"/>
  </include>
  <node ns="$(arg ns)" pkg="uav_sim" type="episode_monitor.py" name="episode_monitor" output="screen"
        required="true">
    <param name="episodes" value="$(arg episodes)"/>
  </node>
</launch>
