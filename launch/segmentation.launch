<!-- Segmentation (paper 3.1-3.2). Loads fluid_in_video/Segmentation into `manager`
     (or its own manager with standalone:=true). Back end: method (alias segmentation) =
     background_cut | mog2. Parameters: config/segmentation.yaml, overridable by the args below;
     live tuning with rqt_reconfigure (config/Segmentation.cfg).
       roslaunch fluid_in_video segmentation.launch standalone:=true segmentation:=mog2 -->
<launch>
  <arg name="manager" default="fiv_manager"/>
  <arg name="standalone" default="false"/>
  <arg name="segmentation" default="background_cut"/>           <!-- background_cut | mog2 -->
  <arg name="method" default="$(arg segmentation)"/>            <!-- same, the pipeline's name -->
  <arg name="background_frames" default="5"/>                   <!-- frames of the empty scene at the start (by stamp) -->
  <arg name="frame_period" default="0.0"/>                      <!-- s between frames, 0 = from the stamps (live sources that drop at start: set it) -->
  <arg name="respawn" default="false"/>
  <!-- the loader's bond only where it is respawned: under heavy load a missed heartbeat (4 s) made
       the manager unload a stage silently (docs/robustness.md "Bonds") -->
  <arg name="bond_flag" value="$(eval '' if respawn else '--no-bond')"/>

  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="segmentation" args="load fluid_in_video/Segmentation $(arg manager) $(arg bond_flag)"
        output="screen" respawn="$(arg respawn)">
    <rosparam command="load" file="$(find fluid_in_video)/config/segmentation.yaml"/>
    <param name="backend" value="$(arg method)"/>
    <param name="background_frames" value="$(arg background_frames)"/>
    <param name="frame_period" value="$(arg frame_period)"/>
  </node>
</launch>
