<!-- The ROS path of `make eval` (docs/evaluation.md): uav_sim_node in lockstep without auto reset,
     policy_node deterministic, and ppo_eval_node flying the set's planned episodes through
     reset_episode; the launch ends when the rows are written to csv.
     roslaunch launch/eval.launch weights:=FILE csv:=rows.csv [set:=static] [episodes:=5] [seed:=1]
     (python -m ppo_trainer.evaluate with its ros flag runs it per set on a master of its own) -->
<launch>
  <arg name="ns" default="uav0"/>
  <!-- weight file to fly (empty leaves /<ns>/policy/weights to be set elsewhere, e.g. by a test) -->
  <arg name="weights" default=""/>
  <!-- output CSV (the columns of the fast path; path metrics empty) -->
  <arg name="csv"/>
  <!-- static | unseen | dynamic | unseen-dynamic (ppo_trainer.evaluate.EVAL_SETS) -->
  <arg name="set" default="static"/>
  <arg name="episodes" default="5"/>
  <!-- episode j flies simulator seed seed * 1e6 + j (>= 1: reset_episode reads seed 0 as "next") -->
  <arg name="seed" default="1"/>
  <arg name="output" default="log"/>
  <!-- the launch ends with the eval node (false: a rostest that reads the rows keeps it up) -->
  <arg name="required" default="true"/>

  <include file="$(dirname)/sim.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="mode" value="lockstep"/>
    <arg name="auto_reset" value="false"/>
    <arg name="output" value="$(arg output)"/>
  </include>
  <include file="$(dirname)/policy.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="weights" value="$(arg weights)"/>
    <arg name="mode" value="deterministic"/>
    <arg name="enabled" value="true"/>
    <arg name="output" value="$(arg output)"/>
  </include>
  <!-- the first planned episode may start before the policy's episode topic connects: without
       its step 0 the policy would fly it on the previous episode's memory -->
  <param name="$(arg ns)/policy/wait_for_episode" type="bool" value="true"/>
  <node pkg="ppo_trainer" type="ppo_eval_node" name="ppo_eval" output="screen" required="$(arg required)">
    <param name="ns" value="$(arg ns)"/>
    <param name="set" value="$(arg set)"/>
    <param name="episodes" value="$(arg episodes)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="csv" value="$(arg csv)"/>
  </node>
</launch>
