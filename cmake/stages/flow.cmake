# Stage flow: optical flow back ends, partial scene flow (paper §4.1), evaluation tools.
fiv_add_core_library(flow SOURCES
  src/core/flow/optical_flow.cpp
  src/core/flow/extrapolate_flow.cpp
  src/core/flow/fill_inconsistent_flow.cpp
  src/core/flow/flow_io.cpp
  src/core/flow/scene_flow.cpp)
# The stage layer (scene_flow_stage.h): the core functions with their policies over time.
target_sources(fiv_core_flow PRIVATE src/core/flow/scene_flow_stage.cpp)

fiv_add_tool(fiv_eval_flow SOURCES src/tools/eval_flow/eval_flow.cpp LIBS fiv_core_flow)
target_compile_definitions(fiv_eval_flow PRIVATE FIV_SHARED_DATA_DIR="${FIV_SHARED_DATA_DIR}")

fiv_add_unit_test(test_flow_io SOURCES test/core/flow/test_flow_io.cpp LIBS fiv_core_flow)
fiv_add_unit_test(test_optical_flow SOURCES test/core/flow/test_optical_flow.cpp LIBS fiv_core_flow)
fiv_add_unit_test(test_scene_flow SOURCES test/core/flow/test_scene_flow.cpp LIBS fiv_core_flow)

fiv_add_nodelet(fiv_scene_flow_nodelet CLASS fluid_in_video/SceneFlow
  SOURCES src/nodes/scene_flow_nodelet.cpp LIBS fiv_core_flow NODE scene_flow_node)

# Scorers against the synthetic ground truth (need stage synthetic).
if(EXISTS ${PROJECT_SOURCE_DIR}/cmake/stages/synthetic.cmake AND
   (FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES))
  add_library(fiv_flow_synthetic_eval STATIC src/tools/eval_flow/synthetic_flow_eval.cpp)
  target_link_libraries(fiv_flow_synthetic_eval PUBLIC fiv_core_flow fiv_core_synthetic)
  fiv_add_tool(fiv_eval_scene_flow SOURCES src/tools/eval_flow/eval_scene_flow.cpp LIBS fiv_flow_synthetic_eval)
  # Drives the nodelet over ROS on the synthetic scene and scores what it publishes.
  fiv_add_tool(fiv_scene_flow_node_check SOURCES src/tools/eval_flow/scene_flow_node_check.cpp
               LIBS fiv_core_synthetic)
  # Leave-one-out choice of the flow back end over Middlebury and large-motion synthetic pairs.
  fiv_add_tool(fiv_select_flow SOURCES src/tools/eval_flow/select_flow.cpp LIBS fiv_flow_synthetic_eval)
  target_compile_definitions(fiv_select_flow PRIVATE FIV_SHARED_DATA_DIR="${FIV_SHARED_DATA_DIR}")
endif()

# Accuracy tests on real data (Middlebury) and on the synthetic ground truth.
fiv_add_unit_test(test_flow_middlebury SOURCES test/core/accuracy/test_flow_middlebury.cpp LIBS fiv_core_flow)
if(TARGET fiv_flow_synthetic_eval)
  fiv_add_unit_test(test_scene_flow_synthetic SOURCES test/core/accuracy/test_scene_flow_synthetic.cpp
                    LIBS fiv_flow_synthetic_eval)
endif()
