# Whole-pipeline tools: the run summary (frames, fluid, drops by stage and cause, time table, video).
fiv_add_tool(fiv_stats_summary SOURCES src/tools/stats/stats_summary.cpp src/tools/stats/run_summary.cpp)
fiv_add_unit_test(test_run_summary SOURCES test/core/tools/test_run_summary.cpp src/tools/stats/run_summary.cpp)
if(TARGET test_run_summary)
  target_include_directories(test_run_summary PRIVATE ${PROJECT_SOURCE_DIR}/src/tools/stats)
endif()

# Returns the manager's freed heap memory to the OS in live runs (issue 8, docs/robustness.md).
fiv_add_nodelet(fiv_malloc_trim_nodelet CLASS fluid_in_video/MallocTrim SOURCES src/nodes/malloc_trim_nodelet.cpp)
fiv_add_integration_test(test/nodes/malloc_trim.test DEPENDENCIES fiv_malloc_trim_nodelet)

# The whole pipeline on the bundled sample bag (every frame out, closed meshes, visible fluid),
# copied with /fiv_test/start (test/pipeline/add_start_topic.py) so that the player waits for
# the checker: without it the checker, started last, missed the first pair once under CI load.
if(CATKIN_ENABLE_TESTING)
  set(FIV_WALKER_START_BAG ${CMAKE_BINARY_DIR}/test_data/walker_start.bag)
  add_custom_command(
    OUTPUT ${FIV_WALKER_START_BAG}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/test_data
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/pipeline/add_start_topic.py
            ${PROJECT_SOURCE_DIR}/bags/walker.bag ${FIV_WALKER_START_BAG}
    DEPENDS ${PROJECT_SOURCE_DIR}/bags/walker.bag ${PROJECT_SOURCE_DIR}/test/pipeline/add_start_topic.py
    COMMENT "pipeline: bags/walker.bag with /fiv_test/start")
  add_custom_target(pipeline_walker_bag DEPENDS ${FIV_WALKER_START_BAG})
  if(TARGET tests)
    add_dependencies(tests pipeline_walker_bag)
  endif()
  fiv_add_integration_test(test/pipeline/pipeline_walker.test
    ARGS bag:=${FIV_WALKER_START_BAG} DEPENDENCIES pipeline_walker_bag)
endif()

# Robustness (issue 8): fault test (a stage's process killed mid-bag) and the bad-input matrix on
# the whole pipeline, over small walker bags (160x120) made at build time by
# test/pipeline/make_robustness_bags.py with fiv_synth.
# Needs the synthetic and bagtools stages (configured after this file: checked by name).
if(CATKIN_ENABLE_TESTING AND (FIV_ONLY_STAGES STREQUAL "" OR ("synthetic" IN_LIST FIV_ONLY_STAGES AND
                                                             "bagtools" IN_LIST FIV_ONLY_STAGES)))
  set(FIV_ROBUST_DATA ${CMAKE_BINARY_DIR}/robustness)
  set(FIV_ROBUST_BAGS ${FIV_ROBUST_DATA}/robust_walker.bag ${FIV_ROBUST_DATA}/robust_bad_input.bag
      ${FIV_ROBUST_DATA}/robust_leaving.bag ${FIV_ROBUST_DATA}/robust_truncated.bag
      ${FIV_ROBUST_DATA}/robust_faults.txt ${FIV_ROBUST_DATA}/robust_leaving.txt
      ${FIV_ROBUST_DATA}/robust_truncated.txt ${FIV_ROBUST_DATA}/robust_nan_points.bag
      ${FIV_ROBUST_DATA}/robust_nan_points.txt)
  add_custom_command(
    OUTPUT ${FIV_ROBUST_BAGS}
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/pipeline/make_robustness_bags.py
            $<TARGET_FILE:fiv_synth> ${FIV_ROBUST_DATA}
    DEPENDS fiv_synth ${PROJECT_SOURCE_DIR}/test/pipeline/make_robustness_bags.py
            ${PROJECT_SOURCE_DIR}/test/pipeline/make_pointcloud_bag.py
    COMMENT "pipeline: robustness test bags")
  add_custom_target(pipeline_robustness_bags DEPENDS ${FIV_ROBUST_BAGS})
  if(TARGET tests)
    add_dependencies(tests pipeline_robustness_bags)
  endif()
  foreach(t pipeline_fault pipeline_fault_completion pipeline_fault_gone)
    fiv_add_integration_test(test/pipeline/${t}.test
      ARGS bag:=${FIV_ROBUST_DATA}/robust_walker.bag DEPENDENCIES pipeline_robustness_bags)
  endforeach()
  foreach(t pipeline_bad_input pipeline_bad_input_leaving pipeline_bad_input_truncated
            pipeline_bad_input_nan_points)
    fiv_add_integration_test(test/pipeline/${t}.test
      ARGS data:=${FIV_ROBUST_DATA} DEPENDENCIES pipeline_robustness_bags)
  endforeach()
  # Input conventions and bad input (issue 15): bags of test/pipeline/make_input_bags.py, one
  # pipeline.launch run each (pipeline_input.test, check_pipeline_input.py).
  set(FIV_INPUT_DATA ${CMAKE_BINARY_DIR}/input_bags)
  set(FIV_INPUT_CASES driver driver_sgbm unrectified bgr8 mono8 zero_baseline no_world no_floor size_change
      no_background)
  add_custom_command(
    OUTPUT ${FIV_INPUT_DATA}/input_bags.txt
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/pipeline/make_input_bags.py
            $<TARGET_FILE:fiv_synth> ${FIV_INPUT_DATA}
    DEPENDS fiv_synth ${PROJECT_SOURCE_DIR}/test/pipeline/make_input_bags.py
            ${PROJECT_SOURCE_DIR}/test/pipeline/make_robustness_bags.py
    COMMENT "pipeline: input-convention test bags")
  add_custom_target(pipeline_input_bags DEPENDS ${FIV_INPUT_DATA}/input_bags.txt)
  if(TARGET tests)
    add_dependencies(tests pipeline_input_bags)
  endif()
  foreach(c ${FIV_INPUT_CASES})
    fiv_add_integration_test(test/pipeline/pipeline_input_${c}.test
      ARGS data:=${FIV_INPUT_DATA} DEPENDENCIES pipeline_input_bags fiv_camera_info_relay_nodelet
        fiv_floor_plane_nodelet fiv_fluid_nodelet fiv_compositor_nodelet fiv_segmentation_nodelet)
  endforeach()
endif()

# Swap tests (issue 8): the whole pipeline once per swap argument on small bags made here into
# the build dir: 12 walker pairs at 160x120 (fiv_synth), the same as oriented points + masks
# (test/pipeline/make_pointcloud_bag.py), and 43 frames of 4 cameras of shared/data/multicam_room
# (test/pipeline/make_multicam_test_bag.sh; skipped when the data is absent). They need every
# stage, so only in a full configure.
if(CATKIN_ENABLE_TESTING AND FIV_ONLY_STAGES STREQUAL "")
  set(FIV_SWAP_DATA ${CMAKE_BINARY_DIR}/test_data/swaps)
  set(FIV_IT ${PROJECT_SOURCE_DIR}/test/pipeline)
  add_custom_command(
    OUTPUT ${FIV_SWAP_DATA}/walker_small.bag ${FIV_SWAP_DATA}/walker_small_gt.bag ${FIV_SWAP_DATA}/walker_small_points.bag
    COMMAND ${CMAKE_COMMAND} -E make_directory ${FIV_SWAP_DATA}
    COMMAND $<TARGET_FILE:fiv_synth> --scene walker --seed 1 --width 160 --height 120 --frames 7 --background-frames 5
            --compression none --out ${FIV_SWAP_DATA}/walker_small_raw.bag --gt ${FIV_SWAP_DATA}/walker_small_gt.bag
    COMMAND /usr/bin/python3 ${FIV_IT}/add_start_topic.py ${FIV_SWAP_DATA}/walker_small_raw.bag ${FIV_SWAP_DATA}/walker_small.bag
    COMMAND /usr/bin/python3 ${FIV_IT}/make_pointcloud_bag.py ${FIV_SWAP_DATA}/walker_small_raw.bag
            ${FIV_SWAP_DATA}/walker_small_gt.bag ${FIV_SWAP_DATA}/walker_small_points_raw.bag /camera/points
    COMMAND /usr/bin/python3 ${FIV_IT}/add_start_topic.py ${FIV_SWAP_DATA}/walker_small_points_raw.bag
            ${FIV_SWAP_DATA}/walker_small_points.bag
    DEPENDS fiv_synth ${FIV_IT}/make_pointcloud_bag.py ${FIV_IT}/add_start_topic.py
    COMMENT "pipeline: small swap-test bags")
  set(FIV_SWAP_BAGS ${FIV_SWAP_DATA}/walker_small.bag ${FIV_SWAP_DATA}/walker_small_points.bag)
  set(FIV_MULTICAM_ROOT ${FIV_SHARED_DATA_DIR}/multicam_room)
  if(EXISTS ${FIV_MULTICAM_ROOT}/cam1/video.avi)
    add_custom_command(
      OUTPUT ${FIV_SWAP_DATA}/multicam_small.bag
      COMMAND ${CMAKE_COMMAND} -E make_directory ${FIV_SWAP_DATA}
      COMMAND ${FIV_IT}/make_multicam_test_bag.sh $<TARGET_FILE:fiv_make_multicam_bag>
              ${FIV_MULTICAM_ROOT} ${FIV_SWAP_DATA}/multicam_small_raw.bag 40 3
      COMMAND /usr/bin/python3 ${FIV_IT}/add_start_topic.py ${FIV_SWAP_DATA}/multicam_small_raw.bag
              ${FIV_SWAP_DATA}/multicam_small.bag /cam1/image_raw
      DEPENDS fiv_make_multicam_bag ${FIV_IT}/make_multicam_test_bag.sh ${FIV_IT}/add_start_topic.py
      COMMENT "pipeline: small multicam bag from ${FIV_MULTICAM_ROOT}")
    list(APPEND FIV_SWAP_BAGS ${FIV_SWAP_DATA}/multicam_small.bag)
  else()
    message(STATUS "fluid_in_video: ${FIV_MULTICAM_ROOT} absent: pipeline_swap_multicam.test skipped")
  endif()
  add_custom_target(pipeline_swap_bags DEPENDS ${FIV_SWAP_BAGS})
  if(TARGET tests)
    add_dependencies(tests pipeline_swap_bags)
  endif()
  set(FIV_SWAP_SMALL ${FIV_SWAP_DATA}/walker_small.bag)
  foreach(swap mog2 sgbm flow honey smoke scene)
    fiv_add_integration_test(test/pipeline/pipeline_swap_${swap}.test ARGS bag:=${FIV_SWAP_SMALL}
      DEPENDENCIES pipeline_swap_bags)
  endforeach()
  fiv_add_integration_test(test/pipeline/pipeline_swap_pointcloud.test
    ARGS bag:=${FIV_SWAP_DATA}/walker_small_points.bag DEPENDENCIES pipeline_swap_bags)
  if(EXISTS ${FIV_MULTICAM_ROOT}/cam1/video.avi)
    fiv_add_integration_test(test/pipeline/pipeline_swap_multicam.test
      ARGS bag:=${FIV_SWAP_DATA}/multicam_small.bag DEPENDENCIES pipeline_swap_bags)
  endif()
  fiv_add_integration_test(test/pipeline/pipeline_distributed.test ARGS bag:=${FIV_SWAP_SMALL}
    DEPENDENCIES pipeline_swap_bags)
  # Two pipelines side by side on one master (ns:=a, ns:=b), the small bag played into each.
  fiv_add_integration_test(test/pipeline/pipeline_two_namespaces.test ARGS bag:=${FIV_SWAP_SMALL}
    DEPENDENCIES pipeline_swap_bags)
endif()
