<!-- Plays a contract bag: the lockstep player (offline, no frame dropped; default) or plain
     `rosbag play clock` (live:=true). Included by pipeline.launch; usable alone:
       roslaunch fluid_in_video play_bag.launch bag:=/abs/file.bag wait_topic:=/some/stamped/topic
     Both publish /clock: set /use_sim_time (pipeline.launch does). -->
<launch>
  <arg name="bag"/>                                   <!-- absolute path of the bag -->
  <arg name="live" default="false"/>                  <!-- true: play at `rate`, no waiting for the pipeline -->
  <arg name="live_player" default="rosbag"/>          <!-- live player: rosbag (rosbag play clock) | fiv (fiv_lockstep_player at rate;
                                                           needed for compressed bags: Debian has no compressed image_transport plugin) -->
  <arg name="wait_topic" default=""/>                 <!-- lockstep ack topic (header-stamped); empty = play at rate -->
  <arg name="timeout" default="30.0"/>                <!-- s (wall) to wait for one frame's ack -->
  <arg name="rate" default="1.0"/>                    <!-- playback speed factor (live, or lockstep without wait_topic) -->
  <arg name="start_topics" default=""/>               <!-- topics that need a subscriber before the first frame; empty = every image topic -->
  <arg name="start_delay" default="1.0"/>             <!-- s (wall) settle time before the first frame -->
  <arg name="subscriber_timeout" default="10.0"/>     <!-- s (wall) to wait for those subscribers -->
  <arg name="max_consecutive_timeouts" default="10"/>  <!-- lockstep: exit 1 after this many frames in a row without ack; 0 = never -->
  <arg name="required" default="true"/>               <!-- the launch ends when the player exits -->
  <!-- Lockstep player only; empty = the player's default (src/tools/player/lockstep_player.cpp). -->
  <arg name="reindex" default=""/>                    <!-- true: a truncated bag plays what `rosbag reindex` of a copy recovers (default true) -->
  <arg name="watch_nodes" default=""/>                <!-- true: notice a stage crash / restart while waiting for an ack (default true) -->
  <arg name="watch_period" default=""/>               <!-- s (wall) between looks at the master while waiting (default 0.5) -->
  <arg name="recovery_settle" default=""/>            <!-- s (wall) after every crashed node is back before the frame counts as lost (default 1.0) -->
  <arg name="dead_after" default=""/>                 <!-- s (wall) a crashed node may stay away before it counts as gone: then unacked frames go on after recovery_settle (default 30) -->
  <arg name="max_in_flight" default=""/>              <!-- frames let into the pipeline before the oldest is acked, each still waits for its own ack in order (default 1) -->
  <arg name="name" default="fiv_player"/>

  <arg name="use_fiv_player" value="$(eval not arg('live') or arg('live_player') == 'fiv')"/>
  <node if="$(arg use_fiv_player)" pkg="fluid_in_video" type="fiv_lockstep_player" name="$(arg name)"
        required="$(arg required)" output="screen">
    <param name="bag" value="$(arg bag)"/>
    <param name="wait_topic" value="$(eval '' if arg('live') else arg('wait_topic'))"/>
    <param name="timeout" value="$(arg timeout)"/>
    <param name="rate" value="$(arg rate)"/>
    <param name="start_topics" value="$(arg start_topics)"/>
    <param name="start_delay" value="$(arg start_delay)"/>
    <param name="subscriber_timeout" value="$(arg subscriber_timeout)"/>
    <param name="end_delay" value="0.5"/>
    <param name="max_consecutive_timeouts" value="$(arg max_consecutive_timeouts)"/>
    <param if="$(eval arg('reindex') != '')" name="reindex" value="$(arg reindex)"/>
    <param if="$(eval arg('watch_nodes') != '')" name="watch_nodes" value="$(arg watch_nodes)"/>
    <param if="$(eval arg('watch_period') != '')" name="watch_period" value="$(arg watch_period)"/>
    <param if="$(eval arg('recovery_settle') != '')" name="recovery_settle" value="$(arg recovery_settle)"/>
    <param if="$(eval arg('dead_after') != '')" name="dead_after" value="$(arg dead_after)"/>
    <param if="$(eval arg('max_in_flight') != '')" name="max_in_flight" value="$(arg max_in_flight)"/>
  </node>

  <node unless="$(arg use_fiv_player)" pkg="rosbag" type="play" name="$(arg name)" required="$(arg required)" output="screen"
        args="--clock --delay=$(arg start_delay) --rate=$(arg rate) $(arg bag)"/>
</launch>
