# Stage stereo (paper §3.3): graph-cut stereo, triangulation to the visible mesh, SGBM adapter.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FIV_MAXFLOW REQUIRED IMPORTED_TARGET maxflow)

fiv_add_core_library(stereo
  SOURCES src/core/stereo/graph_cut_stereo.cpp
          src/core/stereo/triangulate.cpp
          src/core/stereo/evaluation.cpp
          src/core/stereo/grid_maxflow.cpp
  LIBS PkgConfig::FIV_MAXFLOW)
# The stage layer (stereo_stage.h): graph cut / SGBM with their policies over time.
target_sources(fiv_core_stereo PRIVATE src/core/stereo/stereo_stage.cpp)
# No value changes (no reassociation, same rounding): it only lets the compiler evaluate both
# sides of a float select, so that the branch-free discontinuity-preserving filter vectorises.
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_source_files_properties(src/core/stereo/graph_cut_stereo.cpp PROPERTIES COMPILE_OPTIONS -fno-trapping-math)
endif()

fiv_add_tool(fiv_eval_stereo SOURCES src/tools/eval_stereo/eval_stereo.cpp LIBS fiv_core_stereo)

fiv_add_unit_test(test_stereo_core
  SOURCES test/core/stereo/test_graph_cut_stereo.cpp
          test/core/stereo/test_triangulate.cpp
          test/core/stereo/test_grid_maxflow.cpp
  LIBS fiv_core_stereo)

fiv_add_unit_test(test_stereo_middlebury
  SOURCES test/core/accuracy/test_stereo_middlebury.cpp
  LIBS fiv_core_stereo)

if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  fiv_add_unit_test(test_stereo_synthetic
    SOURCES test/core/accuracy/test_stereo_synthetic.cpp
    LIBS fiv_core_stereo fiv_core_synthetic)
  fiv_add_tool(fiv_stereo_foreground_bench SOURCES src/tools/eval_stereo/stereo_foreground_bench.cpp
    LIBS fiv_core_stereo fiv_core_synthetic)
endif()

# Both stereo nodelets (graph cut, SGBM adapter) share one library and one output path.
fiv_add_nodelet(fiv_stereo_nodelet CLASS fluid_in_video/Stereo
  SOURCES src/nodes/stereo_nodelet.cpp
  LIBS fiv_core_stereo
  NODE stereo_node)
# stereo:=sgbm: the right camera_info relayed in the left's frame for stock stereo_image_proc.
fiv_add_nodelet(fiv_camera_info_relay_nodelet CLASS fluid_in_video/CameraInfoRelay
  SOURCES src/nodes/camera_info_relay_nodelet.cpp)

# Integration: the same topics from stereo:=graphcut and stereo:=sgbm on the committed bag.
if(FIV_ONLY_STAGES STREQUAL "" OR "segmentation" IN_LIST FIV_ONLY_STAGES)
  fiv_add_integration_test(test/nodes/stereo_topics.test
    ARGS bag:=${PROJECT_SOURCE_DIR}/bags/walker.bag stereo:=graphcut
    DEPENDENCIES fiv_stereo_nodelet fiv_segmentation_nodelet)
endif()
if(FIV_ONLY_STAGES STREQUAL "" OR "segmentation" IN_LIST FIV_ONLY_STAGES)
  fiv_add_integration_test(test/nodes/stereo_topics_sgbm.test
    ARGS bag:=${PROJECT_SOURCE_DIR}/bags/walker.bag
    DEPENDENCIES fiv_stereo_nodelet fiv_segmentation_nodelet)
endif()
fiv_add_integration_test(test/nodes/stereo_bad_input.test DEPENDENCIES fiv_stereo_nodelet)
# Live conditions: dropped background pairs, dynamic_reconfigure, respawn with a restored background.
fiv_add_integration_test(test/nodes/stereo_live.test DEPENDENCIES fiv_stereo_nodelet stereo_node)
