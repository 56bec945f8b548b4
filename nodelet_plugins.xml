<!-- One library per stage, so that each stage's heavy dependencies load only when used. Plugin names
     fluid_in_video/<Name> without a "Nodelet" suffix; the old fluid_in_video/<Name>Nodelet names stay
     loadable as aliases of the same class. -->
<class_libraries>
  <library path="lib/libfiv_fluid_nodelet">
    <class name="fluid_in_video/Fluid" type="fiv::FluidNodelet" base_class_type="nodelet::Nodelet">
      <description>Fluid simulation (paper 5): liquid (FLIP) or smoke on a MAC grid in fiv_world, pushed by /fiv/object_mesh (OpenVDB SDF + FastSweeping velocity, variational moving-solid pressure); publishes /fiv/fluid/surface, /fiv/fluid/volume, /fiv/markers/fluid once per object-mesh stamp.</description>
    </class>
    <class name="fluid_in_video/FluidNodelet" type="fiv::FluidNodelet" base_class_type="nodelet::Nodelet">
      <description>Old name of fluid_in_video/Fluid, still loadable.</description>
    </class>
  </library>
  <library path="lib/libfiv_floor_plane_nodelet">
    <class name="fluid_in_video/FloorPlane" type="fiv::FloorPlaneNodelet" base_class_type="nodelet::Nodelet">
      <description>Gravity from the floor (issue 6): PCL RANSAC planes on /fiv/background/mesh, the one nearest a "roughly down" hint with most support; publishes fiv_world (z up, origin on the floor) on /tf_static unless the tf tree already has it (or override_existing).</description>
    </class>
    <class name="fluid_in_video/FloorPlaneNodelet" type="fiv::FloorPlaneNodelet" base_class_type="nodelet::Nodelet">
      <description>Old name of fluid_in_video/FloorPlane, still loadable.</description>
    </class>
  </library>
  <library path="lib/libfiv_segmentation_nodelet">
    <class name="fluid_in_video/Segmentation" type="fiv::SegmentationNodelet" base_class_type="nodelet::Nodelet">
      <description>Segmentation (paper 3.1-3.2): per-camera background model from the first background_frames pairs, then Background Cut (or MOG2) masks on /fiv/left/mask and /fiv/right/mask.</description>
    </class>
    <class name="fluid_in_video/SegmentationNodelet" type="fiv::SegmentationNodelet" base_class_type="nodelet::Nodelet">
      <description>Old name of fluid_in_video/Segmentation, still loadable.</description>
    </class>
  </library>
  <library path="lib/libfiv_stereo_nodelet">
    <class name="fluid_in_video/Stereo" type="fiv::StereoNodelet" base_class_type="nodelet::Nodelet">
      <description>Graph-cut stereo (paper 3.3) on the foreground, background geometry once; publishes /fiv/disparity, /fiv/depth, /fiv/points, /fiv/visible_mesh, /fiv/background/{disparity,mesh}.</description>
    </class>
    <class name="fluid_in_video/StereoNodelet" type="fiv::StereoNodelet" base_class_type="nodelet::Nodelet">
      <description>Old name of fluid_in_video/Stereo, still loadable.</description>
    </class>
    <class name="fluid_in_video/SgbmAdapter" type="fiv::SgbmAdapterNodelet" base_class_type="nodelet::Nodelet">
      <description>Masks stereo_image_proc's SGBM disparity (/fiv/sgbm/disparity) and publishes the same outputs as fluid_in_video/StereoNodelet with the same triangulation code.</description>
    </class>
    <class name="fluid_in_video/SgbmAdapterNodelet" type="fiv::SgbmAdapterNodelet" base_class_type="nodelet::Nodelet">
      <description>Old name of fluid_in_video/SgbmAdapter, still loadable.</description>
    </class>
  </library>
  <library path="lib/libfiv_camera_info_relay_nodelet">
    <class name="fluid_in_video/CameraInfoRelay" type="fiv::CameraInfoRelayNodelet" base_class_type="nodelet::Nodelet">
      <description>Republishes a camera_info with the frame_id of a reference camera_info (stereo:=sgbm: stock stereo_image_proc asserts when the left and right camera_info frames differ, as a stereo driver records them).</description>
    </class>
  </library>
  <library path="lib/libfiv_malloc_trim_nodelet">
    <class name="fluid_in_video/MallocTrim" type="fiv::MallocTrimNodelet" base_class_type="nodelet::Nodelet">
      <description>Returns the nodelet manager's freed heap memory to the OS (glibc malloc_trim) every ~period seconds and logs its resident memory (live runs: bounded memory).</description>
    </class>
  </library>
  <library path="lib/libfiv_mesh_markers_nodelet">
    <class name="fluid_in_video/MeshMarkers" type="fiv::MeshMarkersNodelet" base_class_type="nodelet::Nodelet">
      <description>fluid_in_video/Mesh topics to rviz MarkerArrays on /fiv/markers/NAME (triangles and velocity arrows).</description>
    </class>
  </library>
  <library path="lib/libfiv_video_writer_nodelet">
    <class name="fluid_in_video/VideoWriter" type="fiv::VideoWriterNodelet" base_class_type="nodelet::Nodelet">
      <description>Writes every image it receives to an mp4 (ffmpeg libx264 or cv::VideoWriter mp4v) and acknowledges each frame on ~written.</description>
    </class>
  </library>
  <library path="lib/libfiv_visual_hull_nodelet">
    <class name="fluid_in_video/VisualHull" type="fiv::VisualHullNodelet" base_class_type="nodelet::Nodelet">
      <description>Multi-camera visual hull (paper 7): the segmentation stage's segmenter per camera, voxel carving with N calibrated cameras (camera_info + tf), closed object_mesh with velocities in the world frame.</description>
    </class>
    <class name="fluid_in_video/VisualHullNodelet" type="fiv::VisualHullNodelet" base_class_type="nodelet::Nodelet">
      <description>Old name of fluid_in_video/VisualHull, still loadable.</description>
    </class>
  </library>
  <library path="lib/libfiv_completion_nodelet">
    <class name="fluid_in_video/Completion" type="fiv::CompletionNodelet" base_class_type="nodelet::Nodelet">
      <description>Completion (paper 3.4, 4.2, 4.3): screened Poisson completion of the visible surface with viewing-line points, shape prediction (advect, merge, carve by both silhouettes), velocity completion; publishes the closed /fiv/object_mesh with velocities and /fiv/markers/completion.</description>
    </class>
    <class name="fluid_in_video/CompletionNodelet" type="fiv::CompletionNodelet" base_class_type="nodelet::Nodelet">
      <description>Old name of fluid_in_video/Completion, still loadable.</description>
    </class>
  </library>
  <library path="lib/libfiv_scene_flow_nodelet">
    <class name="fluid_in_video/SceneFlow" type="fiv::SceneFlowNodelet" base_class_type="nodelet::Nodelet">
      <description>Partial scene flow (paper 4.1): optical flow per camera on the segmented images, lifted to vertex velocities of /fiv/visible_mesh with the depth maps; publishes /fiv/{left,right}/flow and /fiv/scene_flow.</description>
    </class>
    <class name="fluid_in_video/SceneFlowNodelet" type="fiv::SceneFlowNodelet" base_class_type="nodelet::Nodelet">
      <description>Old name of fluid_in_video/SceneFlow, still loadable.</description>
    </class>
  </library>
  <library path="lib/libfiv_emitter_markers_nodelet">
    <class name="fluid_in_video/EmitterMarkers" type="fiv::EmitterMarkersNodelet" base_class_type="nodelet::Nodelet">
      <description>Interactive authoring: one 6-DOF rviz interactive marker per fluid emitter of the scene (context menu "enabled" toggles it); publishes the edited set on /fiv/fluid/emitters (MarkerArray, latched), which the fluid nodelet applies live.</description>
    </class>
  </library>
  <library path="lib/libfiv_compositor_nodelet">
    <class name="fluid_in_video/Compositor" type="fiv::CompositorNodelet" base_class_type="nodelet::Nodelet">
      <description>Compositor (paper 6): renders the liquid level set or smoke density of /fiv/fluid/volume into /stereo/left/image_rect_color with headless OpenGL through EGL (NVIDIA EGL device or Mesa surfaceless); publishes /fiv/composite/image for every frame.</description>
    </class>
  </library>
  <library path="lib/libfiv_export_nodelet">
    <class name="fluid_in_video/Exporter" type="fiv::ExportNodelet" base_class_type="nodelet::Nodelet">
      <description>Export for Blender / Houdini (issue 19): per frame object meshes (PLY, per-vertex velocity), liquid level set (.vdb) and surface (PLY), smoke density (.vdb), camera JSON and image into ~export_dir, in fiv_world; acks each frame on ~written.</description>
    </class>
  </library>
</class_libraries>
