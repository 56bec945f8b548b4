<!-- pipeline.launch on a bag, recording the pipeline's own outputs for fiv_score_pipeline
     (docs/evaluation.md):
       roslaunch fluid_in_video record_pipeline.launch bag:=/abs/scene.bag output_dir:=/abs/dir
     leaves output_dir/pipeline_outputs.bag (lz4) beside composite.mp4 and stats.md; the launch
     ends by itself when the bag is done (the recorder closes its bag on the shutdown). ns:= and
     camera:= are pipeline.launch's: the recording keeps their names (<ns>/left/mask ...), so give
     fiv_score_pipeline the same ns and camera options. -->
<launch>
  <arg name="bag"/>                                           <!-- absolute path of a contract bag -->
  <arg name="output_dir"/>                                    <!-- absolute folder: video, stats, recording -->
  <arg name="record" default="$(arg output_dir)/pipeline_outputs.bag"/>  <!-- absolute path of the recording -->
  <!-- A topic of the bag that only the recorder subscribes to (test/pipeline/add_start_topic.py
       adds /fiv_test/start): the player then waits for the recorder before the first pair. Empty:
       none (the recorder, a C++ node, subscribes within the time the stages take to load). -->
  <arg name="start_topic" default=""/>
  <!-- pipeline.launch's arguments most runs change -->
  <arg name="segmentation" default="background_cut"/>
  <arg name="stereo" default="graphcut"/>
  <arg name="flow" default="dis"/>
  <arg name="fluid" default="water"/>
  <arg name="scene" default=""/>
  <arg name="background_frames" default="5"/>
  <arg name="timeout" default="60.0"/>
  <arg name="subscriber_timeout" default="10.0"/>
  <arg name="player_required" default="true"/>
  <arg name="ns" default="fiv"/>                              <!-- namespace of the pipeline's nodes and topics -->
  <arg name="camera" default="/stereo"/>                      <!-- namespace of the camera topics (relative: under ns) -->
  <!-- the global names of both, as the recorder (outside ns) needs them -->
  <arg name="ns_" value="$(eval '/' + arg('ns').strip('/') if arg('ns').strip('/') else '')"/>
  <arg name="camera_" value="$(eval '/' + arg('camera').strip('/') if arg('camera').startswith('/') else arg('ns_') + '/' + arg('camera').strip('/'))"/>
  <arg name="max_in_flight" default="2"/>                      <!-- pipeline.launch's: frames in the pipeline at once -->
  <arg name="scene_flow_config" default=""/>                   <!-- a YAML over config/scene_flow.yaml (a held-out check of its keys) -->
  <arg name="completion_config" default=""/>                   <!-- a YAML over config/completion.yaml -->
  <arg name="extra_topics" default=""/>                        <!-- more topics to record, e.g. "/fiv/scene_flow /stereo/right/camera_info" (scripts/fiv_completion_inputs.py) -->

  <include file="$(find fluid_in_video)/launch/pipeline.launch">
    <arg name="bag" value="$(arg bag)"/>
    <arg name="output_dir" value="$(arg output_dir)"/>
    <arg name="segmentation" value="$(arg segmentation)"/>
    <arg name="stereo" value="$(arg stereo)"/>
    <arg name="flow" value="$(arg flow)"/>
    <arg name="fluid" value="$(arg fluid)"/>
    <arg name="scene" value="$(arg scene)"/>
    <arg name="background_frames" value="$(arg background_frames)"/>
    <arg name="timeout" value="$(arg timeout)"/>
    <arg name="subscriber_timeout" value="$(arg subscriber_timeout)"/>
    <arg name="player_required" value="$(arg player_required)"/>
    <arg name="ns" value="$(arg ns)"/>
    <arg name="camera" value="$(arg camera)"/>
    <arg name="max_in_flight" value="$(arg max_in_flight)"/>
    <arg name="scene_flow_config" value="$(arg scene_flow_config)"/>
    <arg name="completion_config" value="$(arg completion_config)"/>
    <arg name="start_topics" value="/stereo/left/image_raw /stereo/right/image_raw $(arg start_topic)"/>
  </include>

  <!-- What fiv_score_pipeline reads: the outputs it scores, the image the compositor drew on,
       the camera and the frames (fiv_world of the fluid's volume). The prefix makes the bag's folder
       first (${3%/*}: the path after -O): rosbag record exits when it is missing, and the video writer
       makes it only later. -->
  <node pkg="rosbag" type="record" name="fiv_eval_recorder" output="screen"
        launch-prefix="bash -c 'mkdir -p &quot;${3%/*}&quot; &amp;&amp; exec &quot;$0&quot; &quot;$@&quot;'"
        args="--lz4 -O $(arg record) $(arg ns_)/left/mask $(arg ns_)/right/mask $(arg ns_)/disparity
              $(arg ns_)/object_mesh $(arg ns_)/fluid/volume $(arg ns_)/fluid/surface $(arg ns_)/composite/image
              $(arg camera_)/left/image_rect_color $(arg camera_)/left/camera_info /tf_static $(arg ns_)/stats
              $(arg start_topic) $(arg extra_topics)"/>
</launch>
