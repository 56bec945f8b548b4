<!-- The whole pipeline on a bag, in one nodelet manager `fiv_manager`:
       roslaunch fluid_in_video pipeline.launch bag:=/abs/file.bag output_dir:=/abs/dir [gui:=false] [live:=false]
     Offline (default): the lockstep player releases the next pair once the video writer has
     written the previous one (no frame dropped on any machine), and the launch ends by itself
     when the bag is done, leaving output_dir/<video_name>.mp4. live:=true plays with
     `rosbag play clock` at `rate` instead.
     Names: every node and every topic of the pipeline lives under the namespace `ns` (default
     fiv: /fiv/left/mask, /fiv/object_mesh, /fiv/composite/image, /fiv/stats, nodes /fiv/stereo,
     /fiv/fiv_video_writer ...); the stages use relative names. The camera topics live under
     `camera` (default /stereo: /stereo/left/image_raw, camera_info and the rectified
     image_rect_color); the bag's /stereo/* topics are played there. camera:=stereo and
     clock:=clock put the camera and the sim clock under ns too: two pipelines side by side are
     ns:=a camera:=stereo clock:=clock and ns:=b camera:=stereo clock:=clock
     (test/pipeline/pipeline_two_namespaces.test). tf (/tf, /tf_static) and /diagnostics stay
     global. -->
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
  <arg name="ns" default="fiv"/>                             <!-- namespace of the pipeline's nodes and topics -->
  <arg name="camera" default="/stereo"/>                     <!-- namespace of the camera topics (relative: under ns) -->
  <arg name="clock" default="/clock"/>                       <!-- sim clock the player publishes and the pipeline reads (relative: under ns) -->

  <!-- Video writer: which image topic becomes output_dir/<video_name>.mp4 -->
  <arg name="video_topic" default="composite/image"/>         <!-- what becomes the video (relative: under ns) -->
  <arg name="video_name" default="composite"/>
  <arg name="video_fps" default="15.0"/>
  <arg name="video_codec" default="h264"/>                   <!-- h264 (ffmpeg libx264) | mp4v (OpenCV) -->
  <arg name="png_dir" default=""/>                           <!-- also PNG frames there when set -->
  <!-- Export for Blender / Houdini (launch/export.launch, docs/export.md): per frame PLY meshes with
       velocities, .vdb liquid / smoke, camera JSON and image into this absolute folder; empty = none. -->
  <arg name="export_dir" default=""/>
  <arg name="export_images" default="true"/>
  <!-- The player's lockstep ack (any header-stamped topic of the last stage; the writer's is the sink). -->
  <arg name="wait_topic" default="fiv_video_writer/written"/>
  <!-- Input (see docs/pipeline.md): stereo = the contract bag of shared/DESIGN.md, the whole chain;
       multicam = /camN/image_raw + /camN/camera_info + /tf_static (fiv_make_multicam_bag): the
       visual hull (completion.launch input:=multicam, the segmentation core per camera)
       replaces segmentation/stereo/scene_flow/completion, the fluid is composited into multicam_camera;
       pointcloud = /stereo/left/image_raw + both camera_info + /fiv/left/mask + /fiv/right/mask +
       a PointCloud2 with normal_x/y/z on points_topic (played by scripts/fiv_cloud_player.py):
       completion.launch input:=points, no segmentation/stereo/scene_flow, composited on the left. -->
  <arg name="input" default="stereo"/>                       <!-- stereo | multicam | pointcloud -->
  <arg name="points_topic" default="/fiv/points"/>           <!-- input:=pointcloud: the bag's PointCloud2 topic (stamped like the left image), played into ns as points -->
  <arg name="multicam_camera" default="cam1"/>               <!-- input:=multicam: camera the fluid is rendered into (/<name>/image_raw) -->
  <arg name="multicam_cameras" default="cam1 cam2 cam3 cam4"/>  <!-- input:=multicam: cameras the player waits for (config/visual_hull.yaml lists the hull's) -->
  <arg name="start_topics" default="$(eval {'multicam': ' '.join('/' + c + '/image_raw' for c in arg('multicam_cameras').split()),
                                             'pointcloud': '/stereo/left/image_raw /fiv/left/mask /fiv/right/mask'}.get(arg('input'),
                                             '/stereo/left/image_raw /stereo/right/image_raw'))"/>  <!-- need a subscriber before the first pair -->
  <arg name="start_delay" default="1.0"/>                    <!-- s (wall) before the first pair (live: rosbag play delay) -->
  <arg name="subscriber_timeout" default="10.0"/>            <!-- s (wall) the lockstep player waits for the start topics' subscribers and the ack's publisher -->
  <!-- Lockstep player (launch/play_bag.launch); empty = the player's default. -->
  <arg name="reindex" default=""/>                           <!-- true: a truncated bag plays its complete chunks (default true) -->
  <arg name="watch_nodes" default=""/>                       <!-- true: notice a stage crash / restart while waiting for an ack (default true) -->
  <arg name="watch_period" default=""/>                      <!-- s (wall) between looks at the master while waiting (default 0.5) -->
  <arg name="recovery_settle" default=""/>                   <!-- s (wall) after the crashed nodes are back before the frame counts as lost (default 1.0) -->
  <arg name="dead_after" default=""/>                        <!-- s (wall) a crashed stage may stay away before it counts as gone: then unacked frames go on after recovery_settle (default 30) -->
  <arg name="max_in_flight" default="2"/>                    <!-- offline: frames in the pipeline at once (2: frame k+1 in segmentation/stereo while k is in the fluid; 3 makes stock image_proc drop image_rect to outside subscribers, docs/pipeline.md); each waits for its own ack, in order -->

  <!-- Stage selection, passed through to the stage launch files (include points below). -->
  <arg name="segmentation" default="background_cut"/>        <!-- background_cut | mog2 -->
  <arg name="stereo" default="graphcut"/>                    <!-- graphcut | sgbm -->
  <arg name="flow" default="dis"/>                           <!-- optical-flow back end of scene_flow -->
  <arg name="fluid" default="water"/>                        <!-- water | honey | smoke -->
  <arg name="scene" default=""/>                             <!-- YAML of emitters / initial volumes; "" = config/scene_default*.yaml (placed in the footage) -->
  <!-- Gravity (fiv_world, z up): from the bag's /tf_static when it has it, else from the
       background's floor plane (estimate_gravity), else from world_transform; without any, one
       ERROR and no fluid (every frame still goes to the video). -->
  <arg name="estimate_gravity" default="true"/>              <!-- no fiv_world in the bag: estimate it from the floor plane -->
  <arg name="world_transform" default=""/>                   <!-- "x y z yaw pitch roll" (m, rad): fiv_world -> stereo_left_optical, as static_transform_publisher takes it -->
  <arg name="floor_max_angle_deg" default="40.0"/>           <!-- deg: the floor's normal from the camera's "down" (+y) at most -->
  <arg name="max_disparity" default=""/>                     <!-- px, stereo's largest disparity; empty = stereo.launch's -->
  <!-- Per-stage YAML over config/<stage>.yaml (loaded after it, so its keys win); empty = none. -->
  <arg name="segmentation_config" default=""/>
  <arg name="stereo_config" default=""/>
  <arg name="scene_flow_config" default=""/>
  <arg name="completion_config" default=""/>                 <!-- input:=multicam: over config/visual_hull.yaml -->
  <arg name="fluid_config" default=""/>
  <arg name="compositor_config" default=""/>

  <!-- For tests: keep the graph up when the player / manager exits. -->
  <arg name="player_required" default="true"/>
  <arg name="manager_required" default="false"/>

  <arg name="manager" default="fiv_manager"/>
  <!-- glibc malloc of the manager process (docs/robustness.md, "Live memory"). Its heap in use is
       flat in live mode, but freed per-frame peaks (completion, fluid) stay resident: glibc raises
       its mmap threshold after freeing a big block (up to 32 MB), so later big buffers come from the
       arenas and are kept there (10 min: +49 MB retained). A fixed threshold (MALLOC_MMAP_THRESHOLD_,
       bytes) maps every block of that size or more on its own and returns it on free. Live: 1 MiB
       (128 KiB bounds it as well but costs the fluid 1.8x CPU in page faults; 1 MiB costs nothing
       measurable). 0 = glibc's dynamic default. malloc_arena_max: MALLOC_ARENA_MAX (0 = glibc's
       8 per core; 2 did not help). -->
  <arg name="malloc_mmap_threshold" default="$(eval 1048576 if live else 0)"/>
  <arg name="malloc_arena_max" default="0"/>
  <!-- malloc_trim(0) in the manager every this many wall seconds (fluid_in_video/MallocTrim): the
       sub-1 MiB freed blocks the threshold leaves in the arenas go back to the OS. It also logs
       the manager's resident memory once a minute. Live: 10 s; 0 = not loaded. -->
  <arg name="malloc_trim_period" default="$(eval 10.0 if live else 0.0)"/>
  <!-- rosconsole levels of the manager's nodelets from a log4cxx file (e.g. log4j.logger.ros.fluid_in_video=DEBUG):
       on Debian 12 `rosconsole set` / rqt_logger_level crash every roscpp process (liblog4cxx 1.0.0 in
       LogManager::getLoggerLS, also a bare `nodelet manager`; docs/robustness.md), so set levels at start. -->
  <arg name="rosconsole_config" default=""/>
  <arg name="manager_prefix" default=""/>                   <!-- launch-prefix of the manager process (e.g. "gdb -batch -ex run -ex bt -args", valgrind; empty: none) -->
  <param name="/use_sim_time" value="true"/>

  <arg name="stages" default="true"/>                       <!-- false: only play, rectify and record (transport tests) -->
  <arg name="isolate" default="none"/>                      <!-- none | scene_flow | completion: run that stage in its own respawning process (fault isolation, test/pipeline/pipeline_fault.test) -->
  <arg name="isolate_respawn" default="true"/>              <!-- false: the isolated stage's process is not respawned (pipeline_fault_gone.test) -->
  <arg name="background_frames" default="5"/>               <!-- leading pairs of the empty scene (§3.1) -->
  <arg name="frame_period" default="0.0"/>                  <!-- s between pairs for the background period, 0 = from the stamps -->
  <arg name="authoring" default="false"/>
  <arg name="diagnostics" default="true"/>
  <arg name="lockstep_stages" default="$(eval {'multicam': 'visual_hull', 'pointcloud': 'completion'}.get(arg('input'), ''))"/>

  <group ns="$(arg ns)">
  <!-- The stages read the camera as stereo/{left,right}/{image_rect_color,camera_info}; the bag's
       topics are played under `camera`, and every node of the pipeline reads `clock`. -->
  <!-- input:=multicam: the fluid is composited into one of the cameras (its raw image and
       camera_info). One remap per name: a nodelet keeps the first of two remaps of one name. -->
  <remap from="stereo/left/image_rect_color" to="$(eval '/' + multicam_camera + '/image_raw' if input == 'multicam' else camera + '/left/image_rect_color')"/>
  <remap from="stereo/right/image_rect_color" to="$(arg camera)/right/image_rect_color"/>
  <remap from="stereo/left/camera_info" to="$(eval '/' + multicam_camera + '/camera_info' if input == 'multicam' else camera + '/left/camera_info')"/>
  <!-- input:=pointcloud: completion's right camera_info from fiv_cloud_player (from the first frame on) -->
  <remap from="stereo/right/camera_info" to="$(eval 'fiv_cloud_player/stereo/right/camera_info' if input == 'pointcloud' and (not live or live_player == 'fiv') else camera + '/right/camera_info')"/>
  <remap from="/clock" to="$(arg clock)"/>
  <!-- live: each stage runs the newest complete frame instead of a backlog (fiv_ros/newest_frame.h) -->
  <param name="live" value="$(arg live)"/>

  <node pkg="nodelet" type="nodelet" name="$(arg manager)" args="manager" output="screen"
        required="$(arg manager_required)" launch-prefix="$(arg manager_prefix)">
    <env if="$(eval int(malloc_mmap_threshold) > 0)" name="MALLOC_MMAP_THRESHOLD_" value="$(arg malloc_mmap_threshold)"/>
    <env if="$(eval int(malloc_arena_max) > 0)" name="MALLOC_ARENA_MAX" value="$(arg malloc_arena_max)"/>
    <env if="$(eval rosconsole_config != '')" name="ROSCONSOLE_CONFIG_FILE" value="$(arg rosconsole_config)"/>
    <!-- live: more workers, so that the short callbacks (rectify, the compositor's) do not queue behind segmentation's and stereo's frames -->
    <param name="num_worker_threads" value="$(eval 8 if live else 4)"/>
  </node>
  <node if="$(eval float(malloc_trim_period) > 0)" pkg="nodelet" type="nodelet" name="malloc_trim"
        args="load fluid_in_video/MallocTrim $(arg manager) --no-bond" output="screen">
    <param name="period" value="$(arg malloc_trim_period)"/>
  </node>

  <!-- Rectification (image_proc/rectify, camera_info R and P). Lazy: a side is rectified only
       while something subscribes to its image_rect_color. Left: stereo and pointcloud input;
       right: stereo only; multicam renders into the raw camera image (the compositor ignores
       distortion). -->
  <node unless="$(eval input == 'multicam')" pkg="nodelet" type="nodelet" name="rectify_left" args="load image_proc/rectify $(arg manager) --no-bond" output="screen">
    <remap from="image_mono" to="$(arg camera)/left/image_raw"/>
    <remap from="camera_info" to="$(arg camera)/left/camera_info"/>
    <remap from="image_rect" to="$(arg camera)/left/image_rect_color"/>
    <param name="image_transport" value="$(arg transport)"/>
    <param name="queue_size" value="$(eval 30 if live else 10)"/>
  </node>
  <node if="$(eval input == 'stereo')" pkg="nodelet" type="nodelet" name="rectify_right" args="load image_proc/rectify $(arg manager) --no-bond" output="screen">
    <remap from="image_mono" to="$(arg camera)/right/image_raw"/>
    <remap from="camera_info" to="$(arg camera)/right/camera_info"/>
    <remap from="image_rect" to="$(arg camera)/right/image_rect_color"/>
    <param name="image_transport" value="$(arg transport)"/>
    <param name="queue_size" value="$(eval 30 if live else 10)"/>
  </node>

  <!-- ===== The stages (one nodelet manager; each stage launch file documents its parameters) ===== -->
  <group if="$(arg stages)">
  <!-- input:=stereo: segmentation, stereo, scene flow, completion of the scene-flow mesh -->
  <group if="$(eval input == 'stereo')">
  <include file="$(find fluid_in_video)/launch/segmentation.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="method" value="$(arg segmentation)"/>
    <arg name="background_frames" value="$(arg background_frames)"/>
    <arg name="frame_period" value="$(arg frame_period)"/>
  </include>
  <include file="$(find fluid_in_video)/launch/stereo.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="method" value="$(arg stereo)"/>
    <arg name="background_frames" value="$(arg background_frames)"/>
    <arg name="frame_period" value="$(arg frame_period)"/>
    <arg if="$(eval max_disparity != '')" name="max_disparity" value="$(arg max_disparity)"/>
    <arg name="camera" value="$(arg camera)"/>
  </include>
  <include file="$(find fluid_in_video)/launch/scene_flow.launch">
    <arg name="manager" value="$(eval 'fiv_scene_flow_manager' if isolate == 'scene_flow' else manager)"/>
    <arg name="respawn" value="$(eval isolate == 'scene_flow' and isolate_respawn)"/>
    <arg name="flow_method" value="$(arg flow)"/>
  </include>
  <include file="$(find fluid_in_video)/launch/completion.launch">
    <arg name="manager" value="$(eval 'fiv_completion_manager' if isolate == 'completion' else manager)"/>
    <arg name="respawn" value="$(eval isolate == 'completion' and isolate_respawn)"/>
  </include>
  <!-- isolate:=<stage>: that stage's own manager process, respawned (its loader too) when it dies -->
  <node if="$(eval isolate in ('scene_flow', 'completion'))" pkg="nodelet" type="nodelet"
        name="fiv_$(arg isolate)_manager" args="manager" respawn="$(arg isolate_respawn)" output="screen"/>
  </group>
  <!-- input:=multicam: the visual hull of all cameras (one segmenter per camera, learned on its
       first background_frames images, config/visual_hull.yaml) -->
  <include if="$(eval input == 'multicam')" file="$(find fluid_in_video)/launch/completion.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="input" value="multicam"/>
  </include>
  <!-- input:=pointcloud: the bag's oriented points (+ its masks) straight into completion -->
  <group if="$(eval input == 'pointcloud')">
    <arg name="cloud_player" value="$(eval not live or live_player == 'fiv')"/>  <!-- rosbag play plays the clouds itself -->
    <include file="$(find fluid_in_video)/launch/completion.launch">
      <arg name="manager" value="$(arg manager)"/>
      <arg name="input" value="points"/>
    </include>
    <node if="$(arg cloud_player)" pkg="fluid_in_video" type="fiv_cloud_player.py" name="fiv_cloud_player" output="screen">
      <param name="bag" value="$(arg bag)"/>
      <param name="topic" value="$(arg points_topic)"/>
      <param name="output_topic" value="points"/>
      <param name="trigger_topic" value="$(arg camera)/left/camera_info"/>
      <!-- completion's right camera_info, from the first frame on (see the script) -->
      <param name="extra_topics" value="/stereo/right/camera_info"/>
    </node>
  </group>
  <include file="$(find fluid_in_video)/launch/fluid.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="preset" value="$(arg fluid)"/>
    <arg name="scene" value="$(arg scene)"/>
    <arg name="live" value="$(arg live)"/>
    <arg name="estimate_gravity" value="$(arg estimate_gravity)"/>
    <arg name="floor_max_angle_deg" value="$(arg floor_max_angle_deg)"/>
  </include>
  <!-- world_transform:="x y z yaw pitch roll": fiv_world -> stereo_left_optical given by hand -->
  <node if="$(eval world_transform != '')" pkg="tf2_ros" type="static_transform_publisher" name="fiv_world_given"
        args="$(arg world_transform) fiv_world stereo_left_optical"/>
  <include file="$(find fluid_in_video)/launch/compositor.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="preset" value="$(arg fluid)"/>
    <!-- offline: wait for this frame's fluid as long as the player waits; live: 5 s -->
    <arg name="sync_timeout" value="$(eval 5.0 if live else timeout)"/>
  </include>
  <rosparam if="$(eval segmentation_config != '')" command="load" file="$(arg segmentation_config)" ns="segmentation"/>
  <rosparam if="$(eval stereo_config != '')" command="load" file="$(arg stereo_config)" ns="stereo"/>
  <rosparam if="$(eval scene_flow_config != '')" command="load" file="$(arg scene_flow_config)" ns="scene_flow"/>
  <rosparam if="$(eval completion_config != '')" command="load" file="$(arg completion_config)"
            ns="$(eval 'visual_hull' if input == 'multicam' else 'completion')"/>
  <rosparam if="$(eval fluid_config != '')" command="load" file="$(arg fluid_config)" ns="fiv_fluid"/>
  <rosparam if="$(eval compositor_config != '')" command="load" file="$(arg compositor_config)" ns="compositor"/>
  <!-- Interactive emitters in rviz (move, turn, toggle while the bag plays), paper §8 future work -->
  <include if="$(arg authoring)" file="$(find fluid_in_video)/launch/authoring.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="preset" value="$(arg fluid)"/>
    <arg name="scene" value="$(arg scene)"/>
  </include>
  </group>

  <!-- Video writer (the sink): output_dir/<video_name>.mp4, acks on fiv_video_writer/written. -->
  <node pkg="nodelet" type="nodelet" name="fiv_video_writer" args="load fluid_in_video/VideoWriter $(arg manager) --no-bond"
        output="screen">
    <remap from="image" to="$(arg video_topic)"/>
    <param name="output_dir" value="$(arg output_dir)"/>
    <param name="name" value="$(arg video_name)"/>
    <param name="fps" value="$(arg video_fps)"/>
    <param name="codec" value="$(arg video_codec)"/>
    <param name="png_dir" value="$(arg png_dir)"/>
    <param name="queue_size" value="100"/>
  </node>

  <!-- Export: after the writer's ack of a frame the exporter has written all of it, so the player
       waits for the exporter's ack instead. -->
  <arg name="ack_topic" value="$(eval 'fiv_exporter/written' if export_dir else wait_topic)"/>
  <include if="$(eval export_dir != '')" file="$(find fluid_in_video)/launch/export.launch">
    <arg name="manager" value="$(arg manager)"/>
    <arg name="export_dir" value="$(arg export_dir)"/>
    <arg name="images" value="$(arg export_images)"/>
    <arg name="frame_done" value="$(arg wait_topic)"/>
    <arg name="camera_info" value="$(eval '/' + multicam_camera + '/camera_info' if input == 'multicam' else camera + '/left/camera_info')"/>
    <arg name="image" value="$(eval '/' + multicam_camera + '/image_raw' if input == 'multicam' else camera + '/left/image_rect_color')"/>
  </include>

  <!-- The run summary at the end (frames, frames with fluid, drops by stage and cause, per-stage
       times, the video; output_dir/summary.txt) and the per-stage table (output_dir/stats.md). -->
  <node pkg="fluid_in_video" type="fiv_stats_summary" name="fiv_stats_summary" output="screen">
    <param name="output_file" value="$(arg output_dir)/stats.md"/>
    <param name="summary_file" value="$(arg output_dir)/summary.txt"/>
    <param name="video" value="$(arg output_dir)/$(arg video_name).mp4"/>
  </node>

  <!-- Every stage's rate, drops and time budget on /diagnostics (stage_diagnostics.h), grouped on
       /diagnostics_agg by config/diagnostics.yaml. -->
  <node if="$(arg diagnostics)" pkg="diagnostic_aggregator" type="aggregator_node" name="fiv_diagnostic_aggregator">
    <rosparam command="load" file="$(find fluid_in_video)/config/diagnostics.yaml"/>
  </node>

  <!-- Offline lockstep also on the stages that nothing downstream waits for (scripts/fiv_lockstep_gate.py):
       the visual hull (no output on background frames) and the points' completion. -->
  <arg name="use_gate" value="$(eval bool(arg('lockstep_stages').strip()) and arg('stages') and not arg('live'))"/>
  <node if="$(arg use_gate)" pkg="fluid_in_video" type="fiv_lockstep_gate.py" name="fiv_lockstep_gate" output="screen">
    <param name="stages" value="$(arg lockstep_stages)"/>
    <param name="stages_once_active" value="fluid"/>
    <param name="base_topic" value="$(arg ack_topic)"/>
  </node>

  <!-- Player: lockstep (offline) or rosbag play (live); required, so the launch ends with the bag.
       The bag's camera topics go to `camera`; input:=pointcloud: its masks and (rosbag play) its
       clouds into ns, where completion reads them. -->
  <group>
  <remap from="/stereo/left/image_raw" to="$(arg camera)/left/image_raw"/>
  <remap from="/stereo/right/image_raw" to="$(arg camera)/right/image_raw"/>
  <remap from="/stereo/left/camera_info" to="$(arg camera)/left/camera_info"/>
  <remap from="/stereo/right/camera_info" to="$(arg camera)/right/camera_info"/>
  <remap if="$(eval input == 'pointcloud')" from="/fiv/left/mask" to="left/mask"/>
  <remap if="$(eval input == 'pointcloud')" from="/fiv/right/mask" to="right/mask"/>
  <remap if="$(eval input == 'pointcloud')" from="$(arg points_topic)" to="points"/>
  <include file="$(find fluid_in_video)/launch/play_bag.launch">
    <arg name="bag" value="$(arg bag)"/>
    <arg name="live" value="$(arg live)"/>
    <arg name="live_player" value="$(arg live_player)"/>
    <arg name="wait_topic" value="$(eval 'fiv_lockstep_gate/ack' if arg('use_gate') else arg('ack_topic'))"/>
    <arg name="timeout" value="$(arg timeout)"/>
    <arg name="rate" value="$(arg rate)"/>
    <arg name="start_topics" value="$(arg start_topics)"/>
    <arg name="start_delay" value="$(arg start_delay)"/>
    <arg name="subscriber_timeout" value="$(arg subscriber_timeout)"/>
    <arg name="required" value="$(arg player_required)"/>
    <arg name="reindex" value="$(arg reindex)"/>
    <arg name="watch_nodes" value="$(arg watch_nodes)"/>
    <arg name="watch_period" value="$(arg watch_period)"/>
    <arg name="recovery_settle" value="$(arg recovery_settle)"/>
    <arg name="dead_after" value="$(arg dead_after)"/>
    <arg name="max_in_flight" value="$(arg max_in_flight)"/>
  </include>
  </group>

  <!-- rviz: Mesh topics become MarkerArrays on markers/{background_mesh,visible_mesh,object_mesh,fluid_surface}
       (config/fiv.rviz shows those of ns:=fiv). -->
  <node if="$(arg gui)" pkg="nodelet" type="nodelet" name="fiv_mesh_markers"
        args="load fluid_in_video/MeshMarkers $(arg manager) --no-bond" output="screen"/>
  <include if="$(arg gui)" file="$(find fluid_in_video)/launch/rviz.launch"/>
  </group>
</launch>
