<!-- Records a flight into <prefix>_<date>.bag: scan, odometry, episode, setpoints, tf and the rviz
     markers and path of vehicle ns (ppo_trainer's record_flight, topics from
     ppo_trainer.flight_bag.record_topics); `python -m ppo_trainer.bag_report BAG` reports it.
     fly.launch and fly_policy.launch include it with record:=true; Ctrl-C (or the end of the
     launch) closes the bag.
     roslaunch launch/record.launch [ns:=uav0] [prefix:=runs/bags/uav0] -->
<launch>
  <arg name="ns" default="uav0"/>
  <!-- bag path prefix (absolute, or relative to ROS_HOME); its directory is made if missing -->
  <arg name="prefix" default="$(dirname)/../runs/bags/$(arg ns)"/>
  <node pkg="ppo_trainer" type="record_flight" name="record" ns="$(arg ns)" output="log"
        args="--prefix $(arg prefix) --ns $(arg ns)"/>
</launch>
