# Stage export (issue 19): each frame of a run for Blender / Houdini (PLY meshes with velocity,
# .vdb liquid level set and smoke density, camera JSON, images); scripts/blender_import_fiv.py
# loads a frame range. OpenVDB lives in src/core/export/vdb_export.cpp only.
fiv_find_openvdb()

fiv_add_core_library(export SOURCES
  src/core/export/camera_json.cpp
  src/core/export/vdb_export.cpp
  src/core/export/frame_exporter.cpp
  LIBS OpenVDB::openvdb TBB::tbb)

fiv_add_nodelet(fiv_export_nodelet CLASS fluid_in_video/Exporter
  SOURCES src/nodes/export_nodelet.cpp LIBS fiv_core_export NODE export_node)

fiv_add_unit_test(test_export SOURCES test/core/export/test_export.cpp LIBS fiv_core_export)

# Reads an export folder back (every file: PLY, VDB, JSON, PNG): the export rostest's checker.
fiv_add_tool(fiv_export_check SOURCES src/tools/export_check/export_check.cpp LIBS fiv_core_export)

# The exporter in the whole pipeline on the small walker bag (pipeline.cmake makes it): every
# frame exported and read back (test/pipeline/check_pipeline_export.py, fiv_export_check).
if(CATKIN_ENABLE_TESTING AND FIV_ONLY_STAGES STREQUAL "")
  fiv_add_integration_test(test/pipeline/pipeline_export.test
    ARGS bag:=${CMAKE_BINARY_DIR}/test_data/swaps/walker_small.bag
    DEPENDENCIES pipeline_swap_bags fiv_export_nodelet fiv_export_check)
  if(TARGET tests)
    add_dependencies(tests fiv_export_nodelet fiv_export_check)
  endif()
endif()

# fiv_batch --export (no ROS master): the same files, read back by fiv_export_check. Of the first
# 12 walker pairs 7 have an object (5 are background); the default scene is placed at the third
# object mesh, so 5 frames have liquid.
if(CATKIN_ENABLE_TESTING AND TARGET fiv_batch)
  add_test(NAME batch_export
           COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh ${PROJECT_SOURCE_DIR}/test/pipeline/test_batch_export.sh
                   $<TARGET_FILE:fiv_batch> $<TARGET_FILE:fiv_export_check> ${PROJECT_SOURCE_DIR}/bags/walker.bag 12 6 5)
  set_tests_properties(batch_export PROPERTIES TIMEOUT 300)
endif()
