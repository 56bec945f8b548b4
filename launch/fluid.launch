<!-- Fluid stage (issue 6): loads fluid_in_video/Fluid into `manager`.
       <include file="$(find fluid_in_video)/launch/fluid.launch">
         <arg name="manager" value="fiv_manager"/> <arg name="preset" value="water"/></include>
     in:  /fiv/object_mesh, /fiv/background/mesh (latched), tf fiv_world <- stereo_left_optical
          (estimate_gravity:=true: fiv_world from the floor plane of the background mesh)
     out: /fiv/fluid/surface (Mesh, stereo_left_optical), /fiv/fluid/volume (VoxelGrid, fiv_world),
          /fiv/markers/fluid, /fiv/stats -->
<launch>
  <arg name="manager" default="fiv_manager"/>               <!-- nodelet manager -->
  <arg name="standalone" default="false"/>                  <!-- start its own manager -->
  <arg name="preset" default="water"/>                      <!-- water | honey | smoke -->
  <arg name="scene" default=""/>                            <!-- scene YAML; "" = scene_default (liquids) / scene_default_smoke (smoke): placed in the footage -->
  <arg name="output_dir" default=""/>                       <!-- .vdb/.ply per frame there when set -->
  <arg name="respawn" default="false"/>
  <!-- the loader's bond only where it is respawned: under heavy load a missed heartbeat (4 s) made
       the manager unload a stage silently (docs/robustness.md "Bonds") -->
  <arg name="bond_flag" value="$(eval '' if respawn else '--no-bond')"/>
  <arg name="live" default="false"/>                        <!-- true: keep only the newest object mesh and keep pace with it (below) -->
  <arg name="estimate_gravity" default="false"/>            <!-- true: fiv_world from the floor plane of /fiv/background/mesh (FloorPlaneNodelet) -->
  <arg name="gravity_override" default="false"/>            <!-- with estimate_gravity: publish even when fiv_world is already on tf (e.g. from the bag) -->
  <arg name="floor_max_angle_deg" default="40.0"/>          <!-- deg: planes whose normal is farther from the down hint are not floors -->
  <arg name="scene_file" value="$(eval arg('scene') if arg('scene') else find('fluid_in_video') + ('/config/scene_default_smoke.yaml' if arg('preset') == 'smoke' else '/config/scene_default.yaml'))"/>

  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="fiv_fluid" args="load fluid_in_video/Fluid $(arg manager) $(arg bond_flag)"
        output="screen" respawn="$(arg respawn)">
    <rosparam file="$(find fluid_in_video)/config/fluid.yaml" command="load"/>
    <rosparam file="$(find fluid_in_video)/config/$(arg preset).yaml" command="load"/>
    <rosparam file="$(arg scene_file)" command="load"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param if="$(arg live)" name="queue_size" value="1"/>
    <!-- live: each state covers the stamp gap since the last (up to 1 s: under load the meshes come about
         once a second), FLIP at CFL 2 (sub-steps enough for 1 s of an 8 m/s jet on the placed grid), and
         cells an integer scale coarser when the steps take over 0.5 s of wall time per simulated second
         (docs/robustness.md "Session 13"); offline: every mesh, the placed grid, CFL 1 -->
    <param if="$(arg live)" name="max_frame_sim_time" value="1.0"/>
    <param if="$(arg live)" name="cfl" value="2.0"/>
    <param if="$(arg live)" name="max_substeps" value="160"/>
    <param if="$(arg live)" name="live_pace_target" value="0.5"/>
  </node>
  <node if="$(arg estimate_gravity)" pkg="nodelet" type="nodelet" name="fiv_floor_plane"
        args="load fluid_in_video/FloorPlane $(arg manager) $(arg bond_flag)" output="screen" respawn="$(arg respawn)">
    <param name="world_frame" value="fiv_world"/>
    <param name="override_existing" value="$(arg gravity_override)"/>
    <param name="wait_existing" value="0.3"/>              <!-- s (wall) to wait for an existing fiv_world before publishing (the bag's /tf_static came with its first frame) -->
    <param name="how_to_give" value="pipeline.launch world_transform:=&quot;x y z yaw pitch roll&quot; (fiv_world -&gt; stereo_left_optical, m and rad) or a bag whose /tf_static has fiv_world"/>
    <rosparam param="down_hint">[0.0, 1.0, 0.0]</rosparam> <!-- roughly down in the mesh frame (optical: +y) -->
    <param name="max_angle_deg" value="$(arg floor_max_angle_deg)"/>  <!-- deg: farther planes are not floors -->
    <param name="distance_threshold" value="0.02"/>        <!-- m: RANSAC inlier distance -->
    <param name="max_iterations" value="2000"/>            <!-- RANSAC iterations per plane -->
    <param name="max_planes" value="5"/>                   <!-- planes extracted in turn -->
    <param name="min_support" value="0.05"/>               <!-- fraction of the points a floor must hold -->
    <param name="mesh_samples" value="30000"/>             <!-- area-uniform samples on the mesh -->
  </node>
</launch>
