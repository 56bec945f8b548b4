<!-- Export for Blender / Houdini (fluid_in_video/Exporter, src/nodes/export_nodelet.cpp): every
     frame's object meshes (PLY, per-vertex velocity), liquid level set (.vdb) and surface (PLY),
     smoke density (.vdb), camera (JSON) and image (PNG) into export_dir, in fiv_world.
     scripts/blender_import_fiv.py loads a frame range (docs/export.md). Included by
     pipeline.launch export_dir:=/abs/dir; it acks each frame on fiv_exporter/written (in the
     pipeline's namespace) once the frame is written (the lockstep player then waits for that). -->
<launch>
  <arg name="manager" default="fiv_manager"/>
  <arg name="export_dir"/>                                         <!-- absolute folder (created) -->
  <arg name="images" default="true"/>                              <!-- also the camera image per frame -->
  <arg name="camera_info" default="/stereo/left/camera_info"/>     <!-- the composited camera -->
  <arg name="image" default="/stereo/left/image_rect_color"/>
  <arg name="frame_done" default="fiv_video_writer/written"/>     <!-- a frame's last message -->
  <arg name="world_frame" default="fiv_world"/>
  <node pkg="nodelet" type="nodelet" name="fiv_exporter" args="load fluid_in_video/Exporter $(arg manager) --no-bond" output="screen">
    <remap from="fluid_surface" to="fluid/surface"/>
    <remap from="fluid_volume" to="fluid/volume"/>
    <remap from="camera_info" to="$(arg camera_info)"/>
    <remap from="image" to="$(arg image)"/>
    <remap from="frame_done" to="$(arg frame_done)"/>
    <param name="export_dir" value="$(arg export_dir)"/>
    <param name="images" value="$(arg images)"/>
    <param name="world_frame" value="$(arg world_frame)"/>
  </node>
</launch>
