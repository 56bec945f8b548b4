<!-- Stereo (paper 3.3). method (alias stereo) = graphcut | sgbm:
       graphcut: fluid_in_video/Stereo (our alpha-expansion graph cut on the foreground).
       sgbm:     stereo_image_proc/disparity (OpenCV SGBM, stock nodelet) on mono versions of the
                 rectified images (image_proc/debayer turns rgb8 into mono8), and
                 fluid_in_video/SgbmAdapter, which masks it by left/mask and builds
                 the same disparity, depth, points, visible_mesh, background topics.
     Parameters: config/stereo.yaml (both back ends), config/sgbm.yaml (the stock nodelet's SGBM settings).
       roslaunch fluid_in_video stereo.launch standalone:=true stereo:=sgbm -->
<launch>
  <arg name="manager" default="fiv_manager"/>
  <arg name="standalone" default="false"/>
  <arg name="stereo" default="graphcut"/>                       <!-- graphcut | sgbm -->
  <arg name="method" default="$(arg stereo)"/>                  <!-- same, the pipeline's name -->
  <arg name="background_frames" default="5"/>                   <!-- frames of the empty scene at the start (by stamp) -->
  <arg name="frame_period" default="0.0"/>                      <!-- s between frames, 0 = from the stamps (live sources that drop at start: set it) -->
  <arg name="max_disparity" default="63"/>                      <!-- pixels, largest graph-cut label (SGBM: disparity_range in config/sgbm.yaml) -->
  <arg name="respawn" default="false"/>
  <!-- the loader's bond only where it is respawned: under heavy load a missed heartbeat (4 s) made
       the manager unload a stage silently (docs/robustness.md "Bonds") -->
  <arg name="bond_flag" value="$(eval '' if respawn else '--no-bond')"/>
  <arg name="camera" default="/stereo"/>                        <!-- namespace of the camera topics (pipeline.launch's) -->
  <!-- sgbm: the stock nodes in their own respawning manager process (false: in `manager`) -->
  <arg name="sgbm_isolated" default="true"/>
  <arg name="sgbm_manager" default="fiv_sgbm_manager"/>
  <arg name="sgbm_manager_used" value="$(eval sgbm_manager if sgbm_isolated else manager)"/>
  <arg name="sgbm_respawn" value="$(eval sgbm_isolated or respawn)"/>
  <arg name="sgbm_bond_flag" value="$(eval '' if sgbm_respawn else '--no-bond')"/>

  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>

  <group if="$(eval method == 'graphcut')">
    <node pkg="nodelet" type="nodelet" name="stereo" args="load fluid_in_video/Stereo $(arg manager) $(arg bond_flag)"
          output="screen" respawn="$(arg respawn)">
      <rosparam command="load" file="$(find fluid_in_video)/config/stereo.yaml"/>
      <rosparam command="load" file="$(find fluid_in_video)/config/sgbm.yaml" ns="sgbm"/>
      <param name="background_frames" value="$(arg background_frames)"/>
      <param name="frame_period" value="$(arg frame_period)"/>
      <param name="max_disparity" value="$(arg max_disparity)"/>
    </node>
  </group>

  <group if="$(eval method == 'sgbm')">
    <!-- The stock nodes run in their own process (an assert there cannot take our stages down),
         respawned with their loaders, and get the right camera_info in the left's frame (a driver
         stamps it with its own; image_geometry asserts on that). -->
    <node if="$(arg sgbm_isolated)" pkg="nodelet" type="nodelet" name="$(arg sgbm_manager)" args="manager"
          output="screen" respawn="true"/>
    <node pkg="nodelet" type="nodelet" name="sgbm_right_info" args="load fluid_in_video/CameraInfoRelay $(arg sgbm_manager_used) $(arg sgbm_bond_flag)"
          output="screen" respawn="$(arg sgbm_respawn)">
      <remap from="reference" to="$(arg camera)/left/camera_info"/>
      <remap from="in" to="$(arg camera)/right/camera_info"/>
      <remap from="out" to="sgbm/right/camera_info"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="sgbm_mono_left" args="load image_proc/debayer $(arg sgbm_manager_used) $(arg sgbm_bond_flag)" output="screen"
          respawn="$(arg sgbm_respawn)">
      <remap from="image_raw" to="$(arg camera)/left/image_rect_color"/>
      <remap from="image_mono" to="sgbm/left/image_rect"/>
      <remap from="image_color" to="sgbm/left/image_rect_color_unused"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="sgbm_mono_right" args="load image_proc/debayer $(arg sgbm_manager_used) $(arg sgbm_bond_flag)" output="screen"
          respawn="$(arg sgbm_respawn)">
      <remap from="image_raw" to="$(arg camera)/right/image_rect_color"/>
      <remap from="image_mono" to="sgbm/right/image_rect"/>
      <remap from="image_color" to="sgbm/right/image_rect_color_unused"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="sgbm_disparity" args="load stereo_image_proc/disparity $(arg sgbm_manager_used) $(arg sgbm_bond_flag)"
          output="screen" respawn="$(arg sgbm_respawn)">
      <remap from="left/image_rect" to="sgbm/left/image_rect"/>
      <remap from="right/image_rect" to="sgbm/right/image_rect"/>
      <remap from="left/camera_info" to="$(arg camera)/left/camera_info"/>
      <remap from="right/camera_info" to="sgbm/right/camera_info"/>
      <remap from="disparity" to="sgbm/disparity"/>
      <rosparam command="load" file="$(find fluid_in_video)/config/sgbm.yaml"/>
    </node>
    <node pkg="nodelet" type="nodelet" name="stereo" args="load fluid_in_video/SgbmAdapter $(arg manager) $(arg bond_flag)"
          output="screen" respawn="$(arg respawn)">
      <rosparam command="load" file="$(find fluid_in_video)/config/stereo.yaml"/>
      <param name="background_frames" value="$(arg background_frames)"/>
      <param name="frame_period" value="$(arg frame_period)"/>
    </node>
  </group>
</launch>
