<!-- Training through ROS (DESIGN 3, issue 4; docs/training_ros.md): the simulator in lockstep
     (one 50 ms step per answered scan, /clock), policy_node in explore mode streaming its
     experience over LCM (~stream) and ppo_trainer_node, which trains on it and announces every
     new weight file; the policy node flies each announced version as soon as it verifies, and
     waits (so the simulator waits) whenever the version's step quota is used up.
     The trainer's log line at start names where the weights, checkpoint and logs go.

     roslaunch launch/train.launch [variant:=dual] [fusion:=gate] [steps:=3000000] [out:=runs/ros_dual]
       [seed:=1] [layouts:="[0,1,2,3,4,5]"] [steps_per_update:=2048] [prefix:=UAVNAV_ROS_] -->
<launch>
  <!-- model: mlp | lstm | transformer | dual -->
  <arg name="variant" default="dual"/>
  <!-- dual only: gate | sum | concat; empty = the variant's default (gate) -->
  <arg name="fusion" default=""/>
  <!-- training steps before the trainer stops (and with it this launch) -->
  <arg name="steps" default="3000000"/>
  <!-- updates before the trainer stops; 0 = until steps -->
  <arg name="max_updates" default="0"/>
  <!-- fresh steps per PPO update (the paper's 2048) -->
  <arg name="steps_per_update" default="2048"/>
  <!-- output directory: weights/, checkpoint.pt, logs/ (absolute, or relative to ROS_HOME);
       an existing run there is resumed -->
  <arg name="out" default="$(dirname)/../runs/ros_$(arg variant)"/>
  <!-- first simulator seed; the trainer's and the sampler's seeds derive from it -->
  <arg name="seed" default="1"/>
  <!-- layouts the episodes cycle through (0..5 static, 6..11 moving obstacles) -->
  <arg name="layouts" default="[0, 1, 2, 3, 4, 5]"/>
  <!-- vehicle namespace and its producer id (distinct from the rollout workers' 1, 2, ...) -->
  <arg name="ns" default="uav0"/>
  <arg name="producer_id" default="100"/>
  <!-- LCM: channels <prefix>ROLLOUT / <prefix>STATUS / <prefix>POLICY (a run of its own on a shared network) -->
  <arg name="prefix" default="UAVNAV_ROS_"/>
  <arg name="lcm_url" default="udpm://239.255.76.67:7667?ttl=0&amp;recv_buf_size=8388608"/>
  <arg name="key_file" default="$(dirname)/../config/lcm_hmac.key"/>
  <arg name="trainer_config" default="$(find ppo_trainer)/config/trainer.yaml"/>
  <arg name="output" default="screen"/>

  <include file="$(dirname)/sim.launch">
    <arg name="ns" value="$(arg ns)"/>
    <arg name="mode" value="lockstep"/>
    <arg name="layouts" value="$(arg layouts)"/>
    <arg name="seed" value="$(arg seed)"/>
    <arg name="output" value="$(arg output)"/>
  </include>

  <group ns="$(arg ns)">
    <!-- No ~weights: the node waits for the trainer's first announce and flies its file. -->
    <node pkg="dual_memory_policy" type="policy_node" name="policy" output="$(arg output)" required="true">
      <rosparam command="load" file="$(find dual_memory_policy)/config/policy_node.yaml"/>
      <param name="mode" value="explore"/>
      <param name="enabled" value="true"/>
      <param name="seed" value="$(arg seed)"/>
      <param name="stream" value="true"/>
      <param name="producer_id" value="$(arg producer_id)"/>
      <param name="lcm_url" value="$(arg lcm_url)"/>
      <param name="lcm_channel_prefix" value="$(arg prefix)"/>
      <param name="lcm_key_file" value="$(arg key_file)"/>
    </node>
  </group>

  <node pkg="ppo_trainer" type="ppo_trainer_node" name="ppo_trainer" output="$(arg output)" required="true">
    <param name="config" value="$(arg trainer_config)"/>
    <param name="variant" value="$(arg variant)"/>
    <param name="fusion" value="$(arg fusion)"/>
    <param name="total_steps" value="$(arg steps)"/>
    <param name="max_updates" value="$(arg max_updates)"/>
    <param name="steps_per_update" value="$(arg steps_per_update)"/>
    <param name="out_dir" value="$(arg out)"/>
    <param name="seed" value="$(arg seed)"/>
    <param name="expected_producers" value="1"/>
    <param name="lcm_url" value="$(arg lcm_url)"/>
    <param name="channel_prefix" value="$(arg prefix)"/>
    <param name="key_file" value="$(arg key_file)"/>
  </node>
</launch>
