# Batch runner fiv_batch (issue 8 item 3): the whole pipeline on a bag without a ROS master,
# calling the same core functions as the nodelets. See docs/batch.md.
if(FIV_ONLY_STAGES STREQUAL "")
  find_package(yaml-cpp QUIET)
  if(yaml-cpp_FOUND)
    fiv_add_tool(fiv_batch
      SOURCES ${PROJECT_SOURCE_DIR}/src/tools/batch/batch_main.cpp
      LIBS fiv_core_segmentation fiv_core_stereo fiv_core_flow fiv_core_completion fiv_core_fluid
           fiv_core_render fiv_core_bagtools yaml-cpp ${catkin_LIBRARIES})
    target_compile_definitions(fiv_batch PRIVATE FIV_CONFIG_DIR="${PROJECT_SOURCE_DIR}/config")

    # fiv_batch on 12 frames of bags/walker.bag: composite.mp4 has 12 frames, stats.md every stage.
    if(CATKIN_ENABLE_TESTING)
      add_test(NAME batch_walker_frames
               COMMAND ${PROJECT_SOURCE_DIR}/test/unit/batch/test_batch_walker.sh
                       $<TARGET_FILE:fiv_batch> ${PROJECT_SOURCE_DIR}/bags/walker.bag 12)
      set_tests_properties(batch_walker_frames PROPERTIES TIMEOUT 120)
    endif()
  else()
    message(WARNING "fiv_batch not built: yaml-cpp (libyaml-cpp-dev) not found")
  endif()
endif()
