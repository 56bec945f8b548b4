<!-- The whole pipeline on two machines (ROS is the distributed engine; docs/pipeline.md):
       roslaunch fluid_in_video pipeline_distributed.launch bag:=/abs/file.bag output_dir:=/abs/dir \
           vision_host:=hostA gpu_host:=hostB
     vision_host: the lockstep player (reads the bag there), rectification, segmentation, stereo,
                  scene flow, completion, in the nodelet manager fiv_vision_manager;
     gpu_host:    fluid, compositor (EGL on the GPU), video writer (output_dir is on that host),
                  stats summary, in fiv_gpu_manager.
     One manager per machine, so everything that crosses machines is a ROS topic over TCP
     (images, depth, meshes: 1.15 MB per frame of bags/walker.bag, measured, docs/pipeline.md).
     Both hosts default to localhost: then roslaunch starts everything locally, without ssh (the
     rostest pipeline_distributed.test); scripts/two_host_check.sh runs it over ssh.
     Remote hosts are started over ssh with scripts/fiv_env_loader.sh (same build path on both).
     Offline lockstep as in pipeline.launch: the player waits for the writer's ack of each frame. -->
<launch>
  <arg name="bag"/>                                          <!-- absolute path on vision_host -->
  <arg name="output_dir"/>                                   <!-- absolute folder on gpu_host -->
  <arg name="vision_host" default="localhost"/>              <!-- address of the vision machine -->
  <arg name="gpu_host" default="localhost"/>                 <!-- address of the fluid/compositing machine -->
  <arg name="vision_user" default=""/>                       <!-- ssh user there ("" = yours) -->
  <arg name="gpu_user" default=""/>
  <arg name="env_loader" default="$(find fluid_in_video)/scripts/fiv_env_loader.sh"/>  <!-- same path on every host -->
  <arg name="machine_timeout" default="30"/>                 <!-- s to wait for a remote roslaunch to come up -->

  <!-- Stage selection and offline settings, as in pipeline.launch -->
  <arg name="segmentation" default="background_cut"/>        <!-- background_cut | mog2 -->
  <arg name="stereo" default="graphcut"/>                    <!-- graphcut | sgbm -->
  <arg name="flow" default="dis"/>                           <!-- optical-flow back end of scene_flow -->
  <arg name="fluid" default="water"/>                        <!-- water | honey | smoke -->
  <arg name="scene" default=""/>                             <!-- YAML of emitters / initial volumes (path on gpu_host) -->
  <arg name="background_frames" default="5"/>
  <arg name="timeout" default="60.0"/>                       <!-- s (wall) the player waits for one frame -->
  <arg name="start_delay" default="1.0"/>
  <arg name="subscriber_timeout" default="60.0"/>            <!-- s the player waits for the start topics' subscribers and the writer
                                                                  (two managers load slowly: 10 s was too short here under load) -->
  <arg name="start_topics" default="/stereo/left/image_raw /stereo/right/image_raw"/>  <!-- need a subscriber before the first pair -->
  <arg name="video_name" default="composite"/>
  <arg name="video_fps" default="15.0"/>
  <arg name="video_codec" default="h264"/>
  <arg name="png_dir" default=""/>
  <arg name="player_required" default="true"/>
  <arg name="manager_required" default="false"/>
  <arg name="vision_manager" default="fiv_vision_manager"/>
  <arg name="gpu_manager" default="fiv_gpu_manager"/>
  <arg name="ns" default="fiv"/>                             <!-- namespace of the nodes and topics (pipeline.launch's) -->

  <param name="/use_sim_time" value="true"/>

  <!-- ===== vision_host ===== -->
  <group ns="$(arg ns)">
    <remap from="stereo/left/image_rect_color" to="/stereo/left/image_rect_color"/>
    <remap from="stereo/right/image_rect_color" to="/stereo/right/image_rect_color"/>
    <remap from="stereo/left/camera_info" to="/stereo/left/camera_info"/>
    <remap from="stereo/right/camera_info" to="/stereo/right/camera_info"/>
    <!-- default: the nodes of the included stage launch files below run there -->
    <machine name="vision" address="$(arg vision_host)" user="$(arg vision_user)" env-loader="$(arg env_loader)"
             timeout="$(arg machine_timeout)" default="true"/>
    <node machine="vision" pkg="nodelet" type="nodelet" name="$(arg vision_manager)" args="manager" output="screen"
          required="$(arg manager_required)">
      <param name="num_worker_threads" value="4"/>
    </node>
    <node machine="vision" pkg="nodelet" type="nodelet" name="rectify_left" args="load image_proc/rectify $(arg vision_manager) --no-bond" output="screen">
      <remap from="image_mono" to="/stereo/left/image_raw"/>
      <remap from="camera_info" to="/stereo/left/camera_info"/>
      <remap from="image_rect" to="/stereo/left/image_rect_color"/>
      <param name="queue_size" value="10"/>
    </node>
    <node machine="vision" pkg="nodelet" type="nodelet" name="rectify_right" args="load image_proc/rectify $(arg vision_manager) --no-bond" output="screen">
      <remap from="image_mono" to="/stereo/right/image_raw"/>
      <remap from="camera_info" to="/stereo/right/camera_info"/>
      <remap from="image_rect" to="/stereo/right/image_rect_color"/>
      <param name="queue_size" value="10"/>
    </node>
    <include file="$(find fluid_in_video)/launch/segmentation.launch">
      <arg name="manager" value="$(arg vision_manager)"/>
      <arg name="method" value="$(arg segmentation)"/>
      <arg name="background_frames" value="$(arg background_frames)"/>
    </include>
    <include file="$(find fluid_in_video)/launch/stereo.launch">
      <arg name="manager" value="$(arg vision_manager)"/>
      <arg name="method" value="$(arg stereo)"/>
      <arg name="background_frames" value="$(arg background_frames)"/>
    </include>
    <include file="$(find fluid_in_video)/launch/scene_flow.launch">
      <arg name="manager" value="$(arg vision_manager)"/>
      <arg name="flow_method" value="$(arg flow)"/>
    </include>
    <include file="$(find fluid_in_video)/launch/completion.launch">
      <arg name="manager" value="$(arg vision_manager)"/>
    </include>
  </group>

  <!-- ===== gpu_host ===== -->
  <group ns="$(arg ns)">
    <remap from="stereo/left/image_rect_color" to="/stereo/left/image_rect_color"/>
    <remap from="stereo/right/image_rect_color" to="/stereo/right/image_rect_color"/>
    <remap from="stereo/left/camera_info" to="/stereo/left/camera_info"/>
    <remap from="stereo/right/camera_info" to="/stereo/right/camera_info"/>
    <machine name="gpu" address="$(arg gpu_host)" user="$(arg gpu_user)" env-loader="$(arg env_loader)"
             timeout="$(arg machine_timeout)" default="true"/>
    <node machine="gpu" pkg="nodelet" type="nodelet" name="$(arg gpu_manager)" args="manager" output="screen"
          required="$(arg manager_required)">
      <param name="num_worker_threads" value="4"/>
    </node>
    <include file="$(find fluid_in_video)/launch/fluid.launch">
      <arg name="manager" value="$(arg gpu_manager)"/>
      <arg name="preset" value="$(arg fluid)"/>
      <arg name="scene" value="$(arg scene)"/>
    </include>
    <include file="$(find fluid_in_video)/launch/compositor.launch">
      <arg name="manager" value="$(arg gpu_manager)"/>
      <arg name="preset" value="$(arg fluid)"/>
      <arg name="sync_timeout" value="$(arg timeout)"/>
    </include>
    <node machine="gpu" pkg="nodelet" type="nodelet" name="fiv_video_writer" args="load fluid_in_video/VideoWriter $(arg gpu_manager) --no-bond"
          output="screen">
      <remap from="image" to="composite/image"/>
      <param name="output_dir" value="$(arg output_dir)"/>
      <param name="name" value="$(arg video_name)"/>
      <param name="fps" value="$(arg video_fps)"/>
      <param name="codec" value="$(arg video_codec)"/>
      <param name="png_dir" value="$(arg png_dir)"/>
      <param name="queue_size" value="100"/>
    </node>
    <node machine="gpu" pkg="fluid_in_video" type="fiv_stats_summary" name="fiv_stats_summary" output="screen">
      <param name="output_file" value="$(arg output_dir)/stats.md"/>
    </node>
  </group>

  <!-- Player on vision_host (the bag is there), started last; required: the launch ends with the bag. -->
  <group ns="$(arg ns)">
    <machine name="vision" address="$(arg vision_host)" user="$(arg vision_user)" env-loader="$(arg env_loader)"
             timeout="$(arg machine_timeout)" default="true"/>
    <include file="$(find fluid_in_video)/launch/play_bag.launch">
      <arg name="bag" value="$(arg bag)"/>
      <arg name="wait_topic" value="fiv_video_writer/written"/>
      <arg name="timeout" value="$(arg timeout)"/>
      <arg name="start_topics" value="$(arg start_topics)"/>
      <arg name="start_delay" value="$(arg start_delay)"/>
      <arg name="subscriber_timeout" value="$(arg subscriber_timeout)"/>
      <arg name="required" value="$(arg player_required)"/>
    </include>
  </group>
</launch>
