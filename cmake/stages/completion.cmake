# Stage completion (paper §3.4 surface completion, §4.2 velocity completion, §4.3 shape
# prediction, §7 visual hull). Core: Eigen + OpenCV only.
fiv_add_core_library(completion SOURCES
  src/core/completion/velocity_completion.cpp
  src/core/completion/surface_completion.cpp
  src/core/completion/poisson_multigrid.cpp
  src/core/completion/mesh_distance.cpp
  src/core/completion/shape_prediction.cpp
  src/core/completion/visual_hull.cpp
  src/core/completion/implicit_input.cpp)
# The stage layer (completion_stage.h): the core functions with their policies over time.
target_sources(fiv_core_completion PRIVATE src/core/completion/completion_stage.cpp)

fiv_add_unit_test(test_completion SOURCES
  test/core/completion/test_velocity_completion.cpp
  test/core/completion/test_surface_completion.cpp
  test/core/completion/test_shape_prediction.cpp
  test/core/completion/test_visual_hull.cpp
  test/core/completion/test_completion_symmetry.cpp
  LIBS fiv_core_completion)

# Implicit (grid) input, issue 5c.
fiv_add_unit_test(test_implicit_input SOURCES test/core/completion/test_implicit_input.cpp LIBS fiv_core_completion)

fiv_add_tool(fiv_completion_eval SOURCES src/tools/completion/fiv_completion_eval.cpp LIBS fiv_core_completion)
# The synthetic scene (stage synthetic) gives the sequence mode of the evaluator.
if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  target_link_libraries(fiv_completion_eval fiv_core_synthetic)
  target_compile_definitions(fiv_completion_eval PRIVATE FIV_HAVE_SYNTHETIC)
  # Per-part hidden-vertex velocity errors on the synthetic ground-truth meshes.
  if(TARGET test_completion)
    target_link_libraries(test_completion fiv_core_synthetic)
    target_compile_definitions(test_completion PRIVATE FIV_HAVE_SYNTHETIC)
  endif()
endif()

fiv_add_nodelet(fiv_completion_nodelet CLASS fluid_in_video/Completion
  SOURCES src/nodes/completion_nodelet.cpp LIBS fiv_core_completion NODE completion_node)

# Benchmarks: velocity completion and surface completion timings; CGAL's Poisson, measured
# side by side, lives in the benchmark only (cgal_poisson.cpp, the one file with CGAL headers).
fiv_add_tool(fiv_completion_bench SOURCES src/tools/completion/fiv_completion_bench.cpp LIBS fiv_core_completion)
if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  # fiv_completion_bench sequence: ShapePredictor::process timed alone on a synthetic sequence.
  target_link_libraries(fiv_completion_bench fiv_core_synthetic)
  target_compile_definitions(fiv_completion_bench PRIVATE FIV_HAVE_SYNTHETIC)
endif()
find_package(CGAL QUIET)
if(CGAL_FOUND)
  include(CGAL_Eigen3_support)
  target_sources(fiv_completion_bench PRIVATE src/tools/completion/cgal_poisson.cpp)
  target_link_libraries(fiv_completion_bench CGAL::CGAL CGAL::Eigen3_support)
  target_compile_definitions(fiv_completion_bench PRIVATE FIV_HAVE_CGAL)
  # CGAL's mesh checks (manifold, closed, self-intersection, orientation; mesh_checks.h): one
  # translation unit, its own library, so the core and the nodelet stay CGAL-free.
  fiv_add_core_library(completion_cgal SOURCES src/core/completion/mesh_checks_cgal.cpp LIBS fiv_core_completion)
  target_link_libraries(fiv_core_completion_cgal PUBLIC CGAL::CGAL)
  target_link_libraries(fiv_completion_eval fiv_core_completion_cgal)
  target_compile_definitions(fiv_completion_eval PRIVATE FIV_HAVE_CGAL_CHECKS)
endif()

# Accuracy against the synthetic ground truth (needs stage synthetic).
if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  fiv_add_unit_test(test_completion_accuracy SOURCES test/core/accuracy/test_completion_accuracy.cpp
    LIBS fiv_core_completion fiv_core_synthetic)
  if(TARGET fiv_core_completion_cgal AND TARGET test_completion_accuracy)
    target_link_libraries(test_completion_accuracy fiv_core_completion_cgal)
    target_compile_definitions(test_completion_accuracy PRIVATE FIV_HAVE_CGAL_CHECKS)
  endif()
endif()


# Visual-hull velocities (issue 5a: per-camera optic flow + the other frame's hull) use the flow
# stage's core, and the visual-hull stage (visual_hull_stage.h) the segmentation stage's
# segmenters: a library of their own, so fiv_core_completion keeps no flow / segmentation dependency.
if(FIV_ONLY_STAGES STREQUAL "" OR "flow" IN_LIST FIV_ONLY_STAGES)
  fiv_add_core_library(completion_hull SOURCES src/core/completion/hull_velocity.cpp
    LIBS fiv_core_completion fiv_core_flow)
  fiv_add_unit_test(test_hull_velocity SOURCES test/core/completion/test_hull_velocity.cpp
    LIBS fiv_core_completion_hull)
  if(FIV_ONLY_STAGES STREQUAL "" OR "segmentation" IN_LIST FIV_ONLY_STAGES)
    target_sources(fiv_core_completion_hull PRIVATE src/core/completion/visual_hull_stage.cpp)
    target_link_libraries(fiv_core_completion_hull PUBLIC fiv_core_segmentation)
    fiv_add_unit_test(test_visual_hull_stage SOURCES test/core/completion/test_visual_hull_stage.cpp
      LIBS fiv_core_completion_hull)
    # Visual hull of the real multi-camera room footage (shared/data/multicam_room).
    fiv_add_tool(fiv_visual_hull_room SOURCES src/tools/completion/fiv_visual_hull_room.cpp
      LIBS fiv_core_completion fiv_core_segmentation)
    fiv_add_nodelet(fiv_visual_hull_nodelet CLASS fluid_in_video/VisualHull
      SOURCES src/nodes/visual_hull_nodelet.cpp LIBS fiv_core_completion_hull NODE visual_hull_node)
  endif()
endif()

# rostest of the completion nodelet on a small bag (made at build time): one closed
# /fiv/object_mesh with velocities per input stamp.
if(CATKIN_ENABLE_TESTING)
  set(FIV_COMPLETION_TEST_BAG ${CMAKE_BINARY_DIR}/test_data/completion_sphere.bag)
  add_custom_command(
    OUTPUT ${FIV_COMPLETION_TEST_BAG}
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/test_data
    COMMAND ${CATKIN_DEVEL_PREFIX}/env.sh /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/nodes/make_completion_test_bag.py
            ${FIV_COMPLETION_TEST_BAG} 5
    DEPENDS ${PROJECT_SOURCE_DIR}/test/nodes/make_completion_test_bag.py ${PROJECT_NAME}_generate_messages_py
    COMMENT "completion: rostest bag")
  add_custom_target(completion_test_bag DEPENDS ${FIV_COMPLETION_TEST_BAG})
  if(TARGET tests)
    add_dependencies(tests completion_test_bag fiv_completion_nodelet)
  endif()
  fiv_add_integration_test(test/nodes/completion_nodelet.test
    ARGS bag:=${FIV_COMPLETION_TEST_BAG} DEPENDENCIES completion_test_bag fiv_completion_nodelet)
endif()

# rostest of the visual-hull nodelet on a synthetic four-camera bag (made at build time by
# make_visual_hull_test_bag.py, truth in <bag>.json): one closed /fiv/object_mesh with velocities
# per processed stamp, sphere size / position / velocity bounds, the empty scene -> an empty mesh,
# an empty silhouette -> an error and the previous shape. Needs the hull velocities (flow stage).
if(CATKIN_ENABLE_TESTING AND TARGET fiv_visual_hull_nodelet)
  set(FIV_VISUAL_HULL_TEST_BAG ${CMAKE_BINARY_DIR}/test_data/visual_hull_sphere.bag)
  add_custom_command(
    OUTPUT ${FIV_VISUAL_HULL_TEST_BAG} ${FIV_VISUAL_HULL_TEST_BAG}.json
    COMMAND ${CMAKE_COMMAND} -E make_directory ${CMAKE_BINARY_DIR}/test_data
    COMMAND /usr/bin/python3 ${PROJECT_SOURCE_DIR}/test/nodes/make_visual_hull_test_bag.py
            ${FIV_VISUAL_HULL_TEST_BAG} 3 7
    DEPENDS ${PROJECT_SOURCE_DIR}/test/nodes/make_visual_hull_test_bag.py
    COMMENT "completion: visual-hull rostest bag")
  add_custom_target(visual_hull_test_bag DEPENDS ${FIV_VISUAL_HULL_TEST_BAG})
  if(TARGET tests)
    add_dependencies(tests visual_hull_test_bag fiv_visual_hull_nodelet ${PROJECT_NAME}_generate_messages_py)
  endif()
  fiv_add_integration_test(test/nodes/visual_hull_nodelet.test
    ARGS bag:=${FIV_VISUAL_HULL_TEST_BAG}
    DEPENDENCIES visual_hull_test_bag fiv_visual_hull_nodelet ${PROJECT_NAME}_generate_messages_py)
endif()
