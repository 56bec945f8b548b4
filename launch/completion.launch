<!-- Completion (paper §3.4, §4.2, §4.3). Loads fluid_in_video/Completion into `manager`
     (or into its own manager when standalone:=true). Parameters: config/completion.yaml,
     overridable through the args below. Publishes /fiv/object_mesh and /fiv/markers/completion.
     input:=multicam loads fluid_in_video/VisualHull instead (paper §7: /camN/image_raw,
     /camN/camera_info, /tf_static of fiv_make_multicam_bag; config/visual_hull.yaml).
     input:=implicit subscribes a fluid_in_video/VoxelGrid (indicator or signed distance) on
     ~implicit_topic (default fiv/object_field) and needs no masks or camera_info. -->
<launch>
  <arg name="manager" default="fiv_manager"/>
  <arg name="standalone" default="false"/>
  <arg name="input" default="scene_flow"/>          <!-- scene_flow | visible_mesh | points | implicit | multicam -->
  <arg name="use_prediction" default="true"/>       <!-- shape prediction (§4.3) -->
  <arg name="preserve_volume" default="false"/>     <!-- volume constraint (§8) -->
  <arg name="resolution" default="72"/>             <!-- Poisson grid cells along the longest side -->
  <arg name="respawn" default="false"/>
  <!-- the loader's bond only where it is respawned: under heavy load a missed heartbeat (4 s) made
       the manager unload a stage silently (docs/robustness.md "Bonds") -->
  <arg name="bond_flag" value="$(eval '' if respawn else '--no-bond')"/>
  <arg name="hull_params" default=""/>              <!-- input:=multicam: YAML dict over config/visual_hull.yaml, e.g. "{background_frames: 3}" -->
  <arg name="camera_namespace" default="/"/>        <!-- input:=multicam: namespace of the <camN>/image_raw, camera_info topics -->

  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node if="$(eval input == 'multicam')" pkg="nodelet" type="nodelet" name="visual_hull"
        args="load fluid_in_video/VisualHull $(arg manager) $(arg bond_flag)" output="screen" respawn="$(arg respawn)">
    <rosparam command="load" file="$(find fluid_in_video)/config/visual_hull.yaml"/>
    <param name="camera_namespace" value="$(arg camera_namespace)"/>
    <rosparam if="$(eval hull_params != '')" subst_value="true">$(arg hull_params)</rosparam>
  </node>
  <node unless="$(eval input == 'multicam')" pkg="nodelet" type="nodelet" name="completion"
        args="load fluid_in_video/Completion $(arg manager) $(arg bond_flag)" output="screen" respawn="$(arg respawn)">
    <rosparam command="load" file="$(find fluid_in_video)/config/completion.yaml"/>
    <param name="input" value="$(arg input)"/>
    <param name="use_prediction" value="$(arg use_prediction)"/>
    <param name="preserve_volume" value="$(arg preserve_volume)"/>
    <param name="resolution" value="$(arg resolution)"/>
  </node>
</launch>
