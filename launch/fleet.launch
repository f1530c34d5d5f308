<!-- A fleet: one uav_sim_node with n vehicles /uav0 .. /uav<n-1> (one Simulator each, so each
     flies its own corridor and episode sequence; frames uav<k>/...), and one policy_node per
     vehicle, deterministic and enabled from the start. Realtime, or lockstep on one shared
     /clock that advances when every vehicle has answered. The simulator prints each vehicle's
     counters every 10 s (and, realtime, the control periods that missed their slot).
     roslaunch launch/fleet.launch [n:=4] [weights:=FILE] [lockstep:=true] [layouts:="[0,6]"]
       [seed:=1] [viz:=true] [record:=true] [bag:=runs/bags/fleet] -->
<launch>
  <!-- vehicles (>= 1) -->
  <arg name="n" default="4"/>
  <!-- weight file every vehicle flies (docs/weight_format.md); default: the shipped dual-memory policy -->
  <arg name="weights" default="$(find dual_memory_policy)/weights/dual_gate.uavw"/>
  <!-- false: 20 Hz wall clock; true: one 50 ms step per answered scan of every vehicle, /clock published -->
  <arg name="lockstep" default="false"/>
  <!-- layouts the episodes cycle through; vehicle k starts on the k-th (0..5 static, 6..11 moving obstacles) -->
  <arg name="layouts" default="[0, 1, 2, 3, 4, 5]"/>
  <!-- first seed; vehicle k of n flies seeds seed + k, seed + k + n, ... -->
  <arg name="seed" default="1"/>
  <!-- rviz (launch/rviz/uav_nav.rviz) on uav0's topics; the tf of every vehicle shows in it -->
  <arg name="viz" default="false"/>
  <!-- record each vehicle into <bag>_uav<k>_<date>.bag (launch/record.launch) -->
  <arg name="record" default="false"/>
  <arg name="bag" default="$(dirname)/../runs/bags/fleet"/>
  <arg name="output" default="screen"/>

  <!-- n < 1 stops roslaunch with "arg 'n_must_be_at_least_1' is not defined" (it has no assert) -->
  <arg if="$(eval int(n) &lt; 1)" name="refused" value="$(arg n_must_be_at_least_1)"/>
  <!-- "[uav0, uav1, ...]"; roslaunch takes $(eval) only as a whole attribute value -->
  <arg name="vehicles" value="$(eval '[' + ', '.join(['uav%d' % k for k in range(int(n))]) + ']')"/>

  <param name="/use_sim_time" value="$(arg lockstep)"/>
  <node pkg="uav_sim" type="uav_sim_node" name="uav_sim" output="$(arg output)" required="true">
    <rosparam command="load" file="$(find uav_sim)/config/uav_sim.yaml"/>
    <param name="mode" value="$(eval 'lockstep' if lockstep else 'realtime')"/>
    <param name="seed" value="$(arg seed)"/>
    <rosparam param="layouts" subst_value="true">$(arg layouts)</rosparam>
    <rosparam param="vehicles" subst_value="true">$(arg vehicles)</rosparam>
  </node>
  <include file="$(dirname)/fleet/vehicles.launch">
    <arg name="k" value="0"/>
    <arg name="n" value="$(arg n)"/>
    <arg name="weights" value="$(arg weights)"/>
    <arg name="record" value="$(arg record)"/>
    <arg name="bag" value="$(arg bag)"/>
  </include>
  <include if="$(arg viz)" file="$(dirname)/rviz.launch">
    <arg name="ns" value="uav0"/>
  </include>
</launch>
