<!-- Partial scene flow (paper §4.1). Loads fluid_in_video/SceneFlow into `manager`
     (or into its own manager when standalone:=true). Parameters: config/scene_flow.yaml,
     overridable through the args below. -->
<launch>
  <arg name="manager" default="fiv_manager"/>
  <arg name="standalone" default="false"/>
  <arg name="flow_method" default="dis"/>
  <arg name="mask_mode" default="fill"/>
  <arg name="difference" default="backward"/>
  <arg name="respawn" default="false"/>
  <!-- the loader's bond only where it is respawned: under heavy load a missed heartbeat (4 s) made
       the manager unload a stage silently (docs/robustness.md "Bonds") -->
  <arg name="bond_flag" value="$(eval '' if respawn else '--no-bond')"/>

  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="scene_flow" args="load fluid_in_video/SceneFlow $(arg manager) $(arg bond_flag)"
        output="screen" respawn="$(arg respawn)">
    <rosparam command="load" file="$(find fluid_in_video)/config/scene_flow.yaml"/>
    <param name="flow_method" value="$(arg flow_method)"/>
    <param name="mask_mode" value="$(arg mask_mode)"/>
    <param name="difference" value="$(arg difference)"/>
  </node>
</launch>
