<!-- fleet.launch's vehicles uav<k> .. uav<n-1>: policy_node (and with record its bag) for uav<k>,
     then this file again for k + 1 (roslaunch has no loops). Not for use on its own. -->
<launch>
  <arg name="k"/>
  <arg name="n"/>
  <arg name="weights"/>
  <arg name="record"/>
  <arg name="bag"/>

  <include file="$(dirname)/../policy.launch">
    <arg name="ns" value="uav$(arg k)"/>
    <arg name="weights" value="$(arg weights)"/>
    <arg name="enabled" value="true"/>
    <arg name="output" value="log"/>
  </include>
  <include if="$(arg record)" file="$(dirname)/../record.launch">
    <arg name="ns" value="uav$(arg k)"/>
    <arg name="prefix" value="$(arg bag)_uav$(arg k)"/>
  </include>
  <include if="$(eval k + 1 &lt; n)" file="$(dirname)/vehicles.launch">
    <arg name="k" value="$(eval k + 1)"/>
    <arg name="n" value="$(arg n)"/>
    <arg name="weights" value="$(arg weights)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag" value="$(arg bag)"/>
  </include>
</launch>
