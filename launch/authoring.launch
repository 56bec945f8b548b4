<!-- Interactive authoring (issue 8): one 6-DOF rviz interactive marker per fluid emitter of the
     scene YAML, right-click menu "enabled" toggles it; the edited set goes to /fiv/fluid/emitters
     (visualization_msgs/MarkerArray, latched) and the fluid nodelet applies it live.
     Beside a running pipeline (same manager, same preset and scene as the pipeline's fluid):
       roslaunch fluid_in_video pipeline.launch bag:=/abs/file.bag output_dir:=/abs/dir live:=true gui:=true
       roslaunch fluid_in_video authoring.launch
     In rviz: fixed frame fiv_world, add an InteractiveMarkers display on /fiv/fiv_emitters/update (under pipeline.launch ns).
     Fluid parameters live: rosrun dynamic_reconfigure dynparam set /fiv_fluid viscosity 0.5
     (or rqt_reconfigure), see docs/authoring.md. -->
<launch>
  <arg name="manager" default="fiv_manager"/>               <!-- nodelet manager -->
  <arg name="standalone" default="false"/>                  <!-- start its own manager -->
  <arg name="preset" default="water"/>                      <!-- as fluid.launch: picks the default scene -->
  <arg name="scene" default=""/>                            <!-- scene YAML; "" = the fluid stage's default for the preset -->
  <arg name="frame" default="fiv_world"/>                   <!-- frame of the markers (the solver's world frame) -->
  <arg name="server_name" default="fiv_emitters"/>          <!-- interactive marker server: <ns>/<server_name>/update -->
  <arg name="scale" default="0.3"/>                         <!-- m, size of the markers' handles -->
  <arg name="clamp_to_domain" default="true"/>              <!-- keep the markers inside domain_min..domain_max of the scene -->
  <arg name="rviz" default="false"/>                        <!-- also start rviz (config/fiv.rviz) -->
  <arg name="scene_file" value="$(eval arg('scene') if arg('scene') else find('fluid_in_video') + ('/config/scene_walker_smoke.yaml' if arg('preset') == 'smoke' else '/config/scene_walker_hose.yaml'))"/>

  <node if="$(arg standalone)" pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"/>
  <node pkg="nodelet" type="nodelet" name="fiv_emitter_markers" args="load fluid_in_video/EmitterMarkers $(arg manager) --no-bond"
        output="screen">
    <rosparam file="$(arg scene_file)" command="load"/>
    <param name="frame" value="$(arg frame)"/>
    <param name="server_name" value="$(arg server_name)"/>
    <param name="scale" value="$(arg scale)"/>
    <param name="clamp_to_domain" value="$(arg clamp_to_domain)"/>
  </node>
  <include if="$(arg rviz)" file="$(find fluid_in_video)/launch/rviz.launch"/>
</launch>
