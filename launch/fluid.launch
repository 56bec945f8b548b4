<!-- Fluid stage (issue 6): loads fluid_in_video/FluidNodelet into `manager`.
       <include file="$(find fluid_in_video)/launch/fluid.launch">
         <arg name="manager" value="fiv_manager"/> <arg name="preset" value="water"/></include>
     in:  /fiv/object_mesh, /fiv/background/mesh (latched), tf fiv_world <- stereo_left_optical
     out: /fiv/fluid/surface (Mesh, stereo_left_optical), /fiv/fluid/volume (VoxelGrid, fiv_world),
          /fiv/markers/fluid, /fiv/stats -->
<launch>
  <arg name="manager" default="fiv_manager"/>               <!-- nodelet manager -->
  <arg name="standalone" default="false"/>                  <!-- start its own manager -->
  <arg name="preset" default="water"/>                      <!-- water | honey | smoke -->
  <arg name="scene" default=""/>                            <!-- scene YAML; "" = scene_walker_hose (liquids) / scene_walker_smoke (smoke) -->
  <arg name="output_dir" default=""/>                       <!-- .vdb/.ply per frame there when set -->
  <arg name="respawn" default="false"/>
  <arg name="scene_file" value="$(eval arg('scene') if arg('scene') else find('fluid_in_video') + ('/config/scene_walker_smoke.yaml' if arg('preset') == 'smoke' else '/config/scene_walker_hose.yaml'))"/>

  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="fiv_fluid" args="load fluid_in_video/FluidNodelet $(arg manager)"
        output="screen" respawn="$(arg respawn)">
    <rosparam file="$(find fluid_in_video)/config/fluid.yaml" command="load"/>
    <rosparam file="$(find fluid_in_video)/config/$(arg preset).yaml" command="load"/>
    <rosparam file="$(arg scene_file)" command="load"/>
    <param name="output_dir" value="$(arg output_dir)"/>
  </node>
</launch>
