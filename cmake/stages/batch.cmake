# The offline pipeline (include/fluid_in_video/pipeline: the stages composed, threads across
# frames, parameters from config/*.yaml) and fiv_batch, its front end on a bag without a ROS
# master. See docs/batch.md. Needs every stage, so only in a full configure.
if(FIV_ONLY_STAGES STREQUAL "")
  find_package(yaml-cpp QUIET)
  find_package(Threads REQUIRED)
  if(yaml-cpp_FOUND)
    fiv_add_core_library(pipeline SOURCES
      ${PROJECT_SOURCE_DIR}/src/core/pipeline/offline_pipeline.cpp
      ${PROJECT_SOURCE_DIR}/src/core/pipeline/pipeline_config.cpp
      LIBS fiv_core_segmentation fiv_core_stereo fiv_core_flow fiv_core_completion fiv_core_fluid fiv_core_render
           yaml-cpp Threads::Threads)

    fiv_add_tool(fiv_batch
      SOURCES ${PROJECT_SOURCE_DIR}/src/tools/batch/batch_main.cpp ${PROJECT_SOURCE_DIR}/src/tools/batch/bag_frames.cpp
      LIBS fiv_core_pipeline fiv_core_bagtools fiv_core_export ${catkin_LIBRARIES})
    # config/ is found through the package path (ros::package::getPath), not compiled in.
    find_package(roslib REQUIRED)
    target_include_directories(fiv_batch PRIVATE ${roslib_INCLUDE_DIRS})
    target_link_libraries(fiv_batch ${roslib_LIBRARIES})

    # fiv_batch on 12 frames of bags/walker.bag: composite.mp4 has 12 frames, stats.md every stage.
    if(CATKIN_ENABLE_TESTING)
      add_test(NAME batch_walker_frames
               COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh ${PROJECT_SOURCE_DIR}/test/pipeline/test_batch_walker.sh
                       $<TARGET_FILE:fiv_batch> ${PROJECT_SOURCE_DIR}/bags/walker.bag 12)
      set_tests_properties(batch_walker_frames PROPERTIES TIMEOUT 120)
    endif()
  else()
    message(WARNING "fiv_batch and the offline pipeline not built: yaml-cpp (libyaml-cpp-dev) not found")
  endif()
endif()

# The stage layer and the offline pipeline (test/core/pipeline).
if(FIV_ONLY_STAGES STREQUAL "" AND TARGET fiv_core_pipeline)
  fiv_add_unit_test(test_pipeline SOURCES
    test/core/pipeline/test_param_list.cpp
    test/core/pipeline/test_stage_policies.cpp
    test/core/pipeline/test_offline_pipeline.cpp
    LIBS fiv_core_pipeline fiv_core_synthetic)
endif()

# Structs, config/*.yaml and config/*.cfg agree (test/nodes/test_param_agreement.cpp).
if(FIV_ONLY_STAGES STREQUAL "" AND TARGET fiv_core_pipeline)
  fiv_add_unit_test(test_param_agreement SOURCES test/nodes/test_param_agreement.cpp
    LIBS fiv_core_pipeline fiv_ros fiv_core_completion_hull)
  if(TARGET test_param_agreement AND TARGET ${PROJECT_NAME}_gencfg)
    add_dependencies(test_param_agreement ${PROJECT_NAME}_gencfg)
  endif()
endif()
