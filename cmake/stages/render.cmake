# Stage "render": the compositor (paper §6), headless OpenGL 4.3 through EGL (EGL device
# platform for NVIDIA GPUs, Mesa surfaceless / llvmpipe as the fallback).
set(OpenGL_GL_PREFERENCE GLVND)
find_package(OpenGL REQUIRED COMPONENTS OpenGL EGL)

fiv_add_core_library(render
  SOURCES
    ${PROJECT_SOURCE_DIR}/src/core/render/compositor.cpp
    ${PROJECT_SOURCE_DIR}/src/core/render/continued_faces.cpp
    ${PROJECT_SOURCE_DIR}/src/core/render/empty_space.cpp
    ${PROJECT_SOURCE_DIR}/src/core/render/egl_context.cpp
    ${PROJECT_SOURCE_DIR}/src/core/render/light_estimate.cpp
    ${PROJECT_SOURCE_DIR}/src/core/render/mesh_level_set.cpp
    ${PROJECT_SOURCE_DIR}/src/core/render/scene_depth.cpp
  LIBS OpenGL::OpenGL OpenGL::EGL)
# The background's planes (planar_depth.h: PCL RANSAC in disparity space).
find_package(PCL 1.13 REQUIRED COMPONENTS common sample_consensus)
target_sources(fiv_core_render PRIVATE ${PROJECT_SOURCE_DIR}/src/core/render/planar_depth.cpp)
target_include_directories(fiv_core_render SYSTEM PRIVATE ${PCL_INCLUDE_DIRS})
target_link_libraries(fiv_core_render PRIVATE ${PCL_COMMON_LIBRARIES} ${PCL_SAMPLE_CONSENSUS_LIBRARIES})
# The stage layer (compositor_stage.h).
target_sources(fiv_core_render PRIVATE ${PROJECT_SOURCE_DIR}/src/core/render/compositor_stage.cpp)

fiv_add_nodelet(fiv_compositor_nodelet
  CLASS fluid_in_video/Compositor
  SOURCES ${PROJECT_SOURCE_DIR}/src/nodes/compositor_nodelet.cpp
  LIBS fiv_core_render
  NODE compositor_node)

fiv_add_tool(fiv_render_bench
  SOURCES ${PROJECT_SOURCE_DIR}/src/tools/render_bench/render_bench.cpp
  LIBS fiv_core_render)

fiv_add_unit_test(test_render
  SOURCES
    ${PROJECT_SOURCE_DIR}/test/core/render/test_compositor.cpp
    ${PROJECT_SOURCE_DIR}/test/core/render/test_scene_depth.cpp
    ${PROJECT_SOURCE_DIR}/test/core/render/test_planar_depth.cpp
    ${PROJECT_SOURCE_DIR}/test/core/render/test_mesh_level_set.cpp
    ${PROJECT_SOURCE_DIR}/test/core/render/test_continued_faces.cpp
    ${PROJECT_SOURCE_DIR}/test/core/render/test_empty_space.cpp
    ${PROJECT_SOURCE_DIR}/test/core/render/test_frame_sync.cpp
  LIBS fiv_core_render)

# An analytic demo of the shaders on the synthetic walker scene (needs the synthetic stage).
if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  fiv_add_tool(fiv_render_demo
    SOURCES ${PROJECT_SOURCE_DIR}/src/tools/render_bench/render_demo.cpp
    LIBS fiv_core_render fiv_core_synthetic)
  # The exact reference render of a liquid mesh in a synthetic scene (CGAL's AABB tree, one
  # translation unit) and the compositor scored against it (needs the stereo stage too).
  find_package(CGAL QUIET)
  if(CGAL_FOUND AND (FIV_ONLY_STAGES STREQUAL "" OR "stereo" IN_LIST FIV_ONLY_STAGES))
    fiv_add_core_library(synthetic_reference
      SOURCES ${PROJECT_SOURCE_DIR}/src/core/synthetic/reference_render.cpp
      LIBS fiv_core_synthetic CGAL::CGAL)
    set(FIV_REFERENCE_CASE ${PROJECT_SOURCE_DIR}/src/tools/render_bench/reference_case.cpp)
    fiv_add_tool(fiv_render_reference
      SOURCES ${PROJECT_SOURCE_DIR}/src/tools/render_bench/render_reference.cpp ${FIV_REFERENCE_CASE}
      LIBS fiv_core_render fiv_core_synthetic_reference fiv_core_stereo)
    fiv_add_unit_test(test_reference_render
      SOURCES ${PROJECT_SOURCE_DIR}/test/core/render/test_reference_render.cpp
              ${PROJECT_SOURCE_DIR}/test/core/render/test_light_estimate.cpp ${FIV_REFERENCE_CASE}
      LIBS fiv_core_render fiv_core_synthetic_reference fiv_core_stereo)
    if(TARGET fiv_core_fluid)  # the hose scene's liquid, before / after issue 18
      fiv_add_tool(fiv_liquid_look
        SOURCES ${PROJECT_SOURCE_DIR}/src/tools/render_bench/liquid_look.cpp
        LIBS fiv_core_render fiv_core_synthetic fiv_core_fluid)
    endif()
    if(TARGET test_reference_render)
      target_include_directories(test_reference_render PRIVATE ${PROJECT_SOURCE_DIR}/src/tools/render_bench)
    endif()
  endif()
endif()

# The nodelet in its own manager (rostest, python checker).
fiv_add_integration_test(test/nodes/compositor_nodelet.test
  DEPENDENCIES fiv_compositor_nodelet ${PROJECT_NAME}_generate_messages_py)
fiv_add_integration_test(test/nodes/compositor_live.test
  DEPENDENCIES fiv_compositor_nodelet ${PROJECT_NAME}_generate_messages_py)

# The liquid drawn over the real object through fiv_batch's pipeline, against fiv_synth's truth.
if(TARGET fiv_core_pipeline AND TARGET fiv_core_eval_pipeline)
  fiv_add_tool(fiv_batch_occlusion
    SOURCES ${PROJECT_SOURCE_DIR}/src/tools/render_bench/batch_occlusion.cpp ${PROJECT_SOURCE_DIR}/src/tools/batch/bag_frames.cpp
    LIBS fiv_core_pipeline fiv_core_eval_pipeline fiv_core_bagtools ${catkin_LIBRARIES})
  find_package(roslib REQUIRED)
  target_include_directories(fiv_batch_occlusion PRIVATE ${roslib_INCLUDE_DIRS})
  target_link_libraries(fiv_batch_occlusion ${roslib_LIBRARIES})
endif()
