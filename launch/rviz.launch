<!-- rviz with the stack's view (launch/rviz/uav_nav.rviz) of vehicle ns: lidar scan, corridor,
     obstacles, movers, goal, flown path, odometry and tf. The config's topics are relative, so
     rviz started in a vehicle's namespace shows that vehicle; the fixed frame is map and the
     frames carry the vehicle's name, so the tf of every vehicle shows in one view.
     sim.launch, fly.launch and fly_policy.launch include it with viz:=true.
     roslaunch launch/rviz.launch [ns:=uav0] -->
<launch>
  <arg name="ns" default="uav0"/>
  <arg name="config" default="$(dirname)/rviz/uav_nav.rviz"/>
  <node pkg="rviz" type="rviz" name="rviz" ns="$(arg ns)" args="-d $(arg config)" output="log"/>
</launch>
