<!-- Compositor (paper §6). Loads fluid_in_video/Compositor into `manager` (or into its own
     manager when standalone:=true); with output set, also loads fluid_in_video/VideoWriter
     (the bagtools stage's nodelet) on composite/image to write the MP4 (+ PNG frames).
     Parameters: config/compositor.yaml, overridable through the args below. -->
<launch>
  <arg name="manager" default="fiv_manager"/>
  <arg name="standalone" default="false"/>
  <arg name="egl_platform" default="auto"/>        <!-- auto | device | surfaceless -->
  <arg name="ior" default="1.33"/>
  <arg name="wait_for_fluid" default="true"/>
  <arg name="sync_timeout" default="5.0"/>         <!-- s, wall -->
  <arg name="output" default=""/>                  <!-- mp4 path; empty = no video file -->
  <arg name="png_dir" default=""/>                 <!-- also PNG frames there when set -->
  <arg name="fps" default="15.0"/>
  <arg name="respawn" default="false"/>
  <!-- the loader's bond only where it is respawned: under heavy load a missed heartbeat (4 s) made
       the manager unload a stage silently (docs/robustness.md "Bonds") -->
  <arg name="bond_flag" value="$(eval '' if respawn else '--no-bond')"/>
  <arg name="preset" default="water"/>             <!-- honey: also config/compositor_honey.yaml (its colour) -->

  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="compositor" args="load fluid_in_video/Compositor $(arg manager) $(arg bond_flag)"
        output="screen" respawn="$(arg respawn)">
    <rosparam command="load" file="$(find fluid_in_video)/config/compositor.yaml"/>
    <rosparam if="$(eval preset == 'honey')" command="load" file="$(find fluid_in_video)/config/compositor_honey.yaml"/>
    <param name="egl_platform" value="$(arg egl_platform)"/>
    <param name="ior" value="$(arg ior)"/>
    <param name="wait_for_fluid" value="$(arg wait_for_fluid)"/>
    <param name="sync_timeout" value="$(arg sync_timeout)"/>
  </node>
  <node unless="$(eval output == '')" pkg="nodelet" type="nodelet" name="composite_writer"
        args="load fluid_in_video/VideoWriter $(arg manager) --no-bond" output="screen">
    <remap from="image" to="composite/image"/>
    <param name="output" value="$(arg output)"/>
    <param name="png_dir" value="$(arg png_dir)"/>
    <param name="fps" value="$(arg fps)"/>
  </node>
</launch>
