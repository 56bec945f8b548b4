# Stage eval_pipeline (issue 15 item 4): scores pipeline.launch's own recorded outputs against
# fiv_synth's ground truth, end to end (docs/evaluation.md). Core: the segmentation stage's mask
# scores, the render stage's level sets, the common mesh topology, CGAL's AABB tree for
# closest points (one translation unit).
if(FIV_ONLY_STAGES STREQUAL "" OR ("render" IN_LIST FIV_ONLY_STAGES AND "segmentation" IN_LIST FIV_ONLY_STAGES))
  find_package(CGAL REQUIRED)
  fiv_add_core_library(eval_pipeline SOURCES
    src/core/eval_pipeline/disparity_scores.cpp
    src/core/eval_pipeline/surface_samples.cpp
    src/core/eval_pipeline/solid_union.cpp
    src/core/eval_pipeline/closest_surface_point_cgal.cpp
    src/core/eval_pipeline/shape_scores.cpp
    src/core/eval_pipeline/depth_raster.cpp
    src/core/eval_pipeline/liquid_inside.cpp
    src/core/eval_pipeline/occlusion_check.cpp
    LIBS fiv_core_render fiv_core_segmentation CGAL::CGAL)

  fiv_add_unit_test(test_eval_pipeline SOURCES test/core/eval_pipeline/test_eval_pipeline.cpp
    LIBS fiv_core_eval_pipeline)

  # Scores a bag recorded by launch/record_pipeline.launch against fiv_synth's ground-truth bag.
  fiv_add_tool(fiv_score_pipeline SOURCES src/tools/eval_pipeline/fiv_score_pipeline.cpp LIBS fiv_core_eval_pipeline)
  # pipeline.launch's recorded outputs against fiv_batch's on the same bag (the parity test).
  fiv_add_tool(fiv_parity_compare SOURCES src/tools/eval_pipeline/fiv_parity_compare.cpp LIBS fiv_core_eval_pipeline)
endif()

# The lamp scenes (cast shadows, flicker, turned cameras: docs/synthetic.md) as input and
# ground-truth bags for the end-to-end table (scripts/fiv_eval_all.sh): make fiv_eval_bags.
if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  set(FIV_EVAL_BAGS_DIR ${CMAKE_BINARY_DIR}/eval_bags)
  set(FIV_EVAL_BAG_FILES)
  foreach(scene lamp_walker hall_objects creature_box)
    add_custom_command(
      OUTPUT ${FIV_EVAL_BAGS_DIR}/${scene}.bag ${FIV_EVAL_BAGS_DIR}/${scene}_gt.bag
      COMMAND ${CMAKE_COMMAND} -E make_directory ${FIV_EVAL_BAGS_DIR}
      COMMAND $<TARGET_FILE:fiv_synth> --scene ${scene} --seed 1 --frames 24 --noise 1.0
              --out ${FIV_EVAL_BAGS_DIR}/${scene}.bag --gt ${FIV_EVAL_BAGS_DIR}/${scene}_gt.bag
      DEPENDS fiv_synth
      COMMENT "fiv_synth: ${scene} input and ground-truth bags into ${FIV_EVAL_BAGS_DIR}")
    list(APPEND FIV_EVAL_BAG_FILES ${FIV_EVAL_BAGS_DIR}/${scene}.bag)
  endforeach()
  add_custom_target(fiv_eval_bags DEPENDS ${FIV_EVAL_BAG_FILES})
endif()

# End to end on a short scene (test/pipeline/eval_pipeline.test): the first 5 + 6 pairs of
# bags/walker.bag (same renderer settings, so the same images), with /fiv_test/start so that the
# player waits for the recorder, and their ground truth. Needs every stage.
if(CATKIN_ENABLE_TESTING AND FIV_ONLY_STAGES STREQUAL "")
  set(FIV_EVAL_DATA ${CMAKE_BINARY_DIR}/test_data/eval_pipeline)
  add_custom_command(
    OUTPUT ${FIV_EVAL_DATA}/walker_short.bag ${FIV_EVAL_DATA}/walker_short_gt.bag
    COMMAND ${CMAKE_COMMAND} -E make_directory ${FIV_EVAL_DATA}
    COMMAND $<TARGET_FILE:fiv_synth> --scene walker --seed 1 --frames 6 --noise 1.0 --compression none
            --out ${FIV_EVAL_DATA}/walker_short_raw.bag --gt ${FIV_EVAL_DATA}/walker_short_gt.bag
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/pipeline/add_start_topic.py
            ${FIV_EVAL_DATA}/walker_short_raw.bag ${FIV_EVAL_DATA}/walker_short.bag
    DEPENDS fiv_synth ${PROJECT_SOURCE_DIR}/test/pipeline/add_start_topic.py
    COMMENT "eval_pipeline: short walker bag and its ground truth")
  add_custom_target(eval_pipeline_bags DEPENDS ${FIV_EVAL_DATA}/walker_short.bag ${FIV_EVAL_DATA}/walker_short_gt.bag)
  if(TARGET tests)
    add_dependencies(tests eval_pipeline_bags fiv_score_pipeline)
  endif()
  fiv_add_integration_test(test/pipeline/eval_pipeline.test
    ARGS data:=${FIV_EVAL_DATA} DEPENDENCIES eval_pipeline_bags fiv_score_pipeline)
endif()

# The parity test (issue 16 step 4, test/pipeline/pipeline_parity.test): the first 12 pairs of
# bags/walker.bag (5 background, 7 with the walker), with /fiv_test/start, through
# record_pipeline.launch and fiv_batch at once, compared by fiv_parity_compare. Needs every stage.
if(CATKIN_ENABLE_TESTING AND FIV_ONLY_STAGES STREQUAL "" AND TARGET fiv_batch)
  set(FIV_PARITY_BAG ${CMAKE_BINARY_DIR}/test_data/walker_parity.bag)
  add_custom_command(
    OUTPUT ${FIV_PARITY_BAG}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/test_data
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/pipeline/add_start_topic.py
            ${PROJECT_SOURCE_DIR}/bags/walker.bag ${FIV_PARITY_BAG} /stereo/left/image_raw --pairs 12
    DEPENDS ${PROJECT_SOURCE_DIR}/bags/walker.bag ${PROJECT_SOURCE_DIR}/test/pipeline/add_start_topic.py
    COMMENT "parity: the first 12 pairs of bags/walker.bag with /fiv_test/start")
  add_custom_target(pipeline_parity_bag DEPENDS ${FIV_PARITY_BAG})
  if(TARGET tests)
    add_dependencies(tests pipeline_parity_bag fiv_parity_compare fiv_batch)
  endif()
  fiv_add_integration_test(test/pipeline/pipeline_parity.test
    ARGS bag:=${FIV_PARITY_BAG} DEPENDENCIES pipeline_parity_bag fiv_parity_compare fiv_batch)
endif()
