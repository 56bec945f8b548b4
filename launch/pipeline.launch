<!-- The whole pipeline on a bag, in one nodelet manager `fiv_manager`:
       roslaunch fluid_in_video pipeline.launch bag:=/abs/file.bag output_dir:=/abs/dir [gui:=false] [live:=false]
     Offline (default): the lockstep player releases the next pair once the video writer has
     written the previous one (no frame dropped on any machine), and the launch ends by itself
     when the bag is done, leaving output_dir/<video_name>.mp4. live:=true plays with
     `rosbag play clock` at `rate` instead. -->
<launch>
  <!-- Input and output -->
  <arg name="bag"/>                                          <!-- absolute path of a contract bag (shared/DESIGN.md) -->
  <arg name="output_dir"/>                                   <!-- absolute folder for the video (created) -->
  <arg name="gui" default="false"/>                          <!-- rviz with config/fiv.rviz -->
  <arg name="live" default="false"/>                         <!-- play at input rate; frames may drop -->
  <arg name="live_player" default="rosbag"/>                 <!-- rosbag (rosbag play clock) | fiv (our player at rate: compressed bags) -->
  <arg name="rate" default="1.0"/>                           <!-- live playback speed factor -->
  <arg name="transport" default="raw"/>                      <!-- image transport rectify reads; Debian ships only raw: for compressed bags in live mode use live_player:=fiv (our player decodes them) -->
  <arg name="timeout" default="60.0"/>                       <!-- s (wall) the player waits for one frame to come out -->

  <!-- Video writer: which image topic becomes output_dir/<video_name>.mp4 -->
  <arg name="video_topic" default="/fiv/composite/image"/>     <!-- what becomes the video -->
  <arg name="video_name" default="composite"/>
  <arg name="video_fps" default="15.0"/>
  <arg name="video_codec" default="h264"/>                   <!-- h264 (ffmpeg libx264) | mp4v (OpenCV) -->
  <arg name="png_dir" default=""/>                           <!-- also PNG frames there when set -->
  <!-- The player's lockstep ack (any header-stamped topic of the last stage; the writer's is the sink). -->
  <arg name="wait_topic" default="/fiv_video_writer/written"/>
  <arg name="start_topics" default="/stereo/left/image_raw /stereo/right/image_raw"/>  <!-- need a subscriber before the first pair -->
  <arg name="start_delay" default="1.0"/>                    <!-- s (wall) before the first pair (live: rosbag play delay) -->

  <!-- Stage selection, passed through to the stage launch files (include points below). -->
  <arg name="input" default="stereo"/>                       <!-- stereo | multicam | pointcloud -->
  <arg name="segmentation" default="background_cut"/>        <!-- background_cut | mog2 -->
  <arg name="stereo" default="graphcut"/>                    <!-- graphcut | sgbm -->
  <arg name="flow" default="dis_fine"/>                      <!-- optical-flow back end of scene_flow -->
  <arg name="fluid" default="water"/>                        <!-- water | honey | smoke -->
  <arg name="scene" default=""/>                             <!-- YAML of emitters / initial volumes -->

  <!-- For tests: keep the graph up when the player / manager exits. -->
  <arg name="player_required" default="true"/>
  <arg name="manager_required" default="false"/>

  <arg name="manager" default="fiv_manager"/>
  <param name="/use_sim_time" value="true"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"
        required="$(arg manager_required)">
    <param name="num_worker_threads" value="4"/>
  </node>

  <!-- Rectification (image_proc/rectify, camera_info R and P). Lazy: a side is rectified only
       while something subscribes to its image_rect_color. -->
  <node pkg="nodelet" type="nodelet" name="rectify_left" args="load image_proc/rectify $(arg manager)" output="screen">
    <remap from="image_mono" to="/stereo/left/image_raw"/>
    <remap from="camera_info" to="/stereo/left/camera_info"/>
    <remap from="image_rect" to="/stereo/left/image_rect_color"/>
    <param name="image_transport" value="$(arg transport)"/>
    <param name="queue_size" value="10"/>
  </node>
  <node pkg="nodelet" type="nodelet" name="rectify_right" args="load image_proc/rectify $(arg manager)" output="screen">
    <remap from="image_mono" to="/stereo/right/image_raw"/>
    <remap from="camera_info" to="/stereo/right/camera_info"/>
    <remap from="image_rect" to="/stereo/right/image_rect_color"/>
    <param name="image_transport" value="$(arg transport)"/>
    <param name="queue_size" value="10"/>
  </node>

  <!-- ===== The stages (one nodelet manager; each stage launch file documents its parameters) ===== -->
  <arg name="stages" default="true"/>                       <!-- false: only play, rectify and record (transport tests) -->
  <arg name="background_frames" default="5"/>               <!-- leading pairs of the empty scene (§3.1) -->
  <group if="$(arg stages)">
  <include file="$(find fluid_in_video)/launch/segmentation.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="method" value="$(arg segmentation)"/>
    <arg name="background_frames" value="$(arg background_frames)"/>
  </include>
  <include file="$(find fluid_in_video)/launch/stereo.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="method" value="$(arg stereo)"/>
    <arg name="background_frames" value="$(arg background_frames)"/>
  </include>
  <include file="$(find fluid_in_video)/launch/scene_flow.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="flow_method" value="$(arg flow)"/>
  </include>
  <include file="$(find fluid_in_video)/launch/completion.launch">
    <arg name="manager" value="$(arg manager)"/>
  </include>
  <include file="$(find fluid_in_video)/launch/fluid.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="preset" value="$(arg fluid)"/>
    <arg name="scene" value="$(arg scene)"/>
  </include>
  <include file="$(find fluid_in_video)/launch/compositor.launch">
    <arg name="manager" value="$(arg manager)"/>
    <!-- offline: wait for this frame's fluid as long as the player waits; live: 5 s -->
    <arg name="sync_timeout" value="$(eval 5.0 if live else timeout)"/>
  </include>
  <!-- Interactive emitters in rviz (move, turn, toggle while the bag plays), paper §8 future work -->
  <arg name="authoring" default="false"/>
  <include if="$(arg authoring)" file="$(find fluid_in_video)/launch/authoring.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="preset" value="$(arg fluid)"/>
    <arg name="scene" value="$(arg scene)"/>
  </include>
  </group>

  <!-- Video writer (the sink): output_dir/<video_name>.mp4, acks on /fiv_video_writer/written. -->
  <node pkg="nodelet" type="nodelet" name="fiv_video_writer" args="load fluid_in_video/VideoWriter $(arg manager)"
        output="screen">
    <remap from="image" to="$(arg video_topic)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="name" value="$(arg video_name)"/>
    <param name="fps" value="$(arg video_fps)"/>
    <param name="codec" value="$(arg video_codec)"/>
    <param name="png_dir" value="$(arg png_dir)"/>
    <param name="queue_size" value="100"/>
  </node>

  <!-- Per-stage time and drop table at the end of the run (output_dir/stats.md). -->
  <node pkg="fluid_in_video" type="fiv_stats_summary" name="fiv_stats_summary" output="screen">
    <param name="output_file" value="$(arg output_dir)/stats.md"/>
  </node>

  <!-- Player: lockstep (offline) or rosbag play (live); required, so the launch ends with the bag. -->
  <include file="$(find fluid_in_video)/launch/play_bag.launch">
    <arg name="bag" value="$(arg bag)"/>
    <arg name="live" value="$(arg live)"/>
    <arg name="live_player" value="$(arg live_player)"/>
    <arg name="wait_topic" value="$(arg wait_topic)"/>
    <arg name="timeout" value="$(arg timeout)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="start_topics" value="$(arg start_topics)"/>
    <arg name="start_delay" value="$(arg start_delay)"/>
    <arg name="required" value="$(arg player_required)"/>
  </include>

  <!-- rviz: Mesh topics become MarkerArrays on /fiv/markers/{background_mesh,visible_mesh,object_mesh,fluid_surface}. -->
  <node if="$(arg gui)" pkg="nodelet" type="nodelet" name="fiv_mesh_markers"
        args="load fluid_in_video/MeshMarkers $(arg manager)" output="screen"/>
  <include if="$(arg gui)" file="$(find fluid_in_video)/launch/rviz.launch"/>
</launch>
