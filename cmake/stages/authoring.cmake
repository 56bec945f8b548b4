# Stage authoring (issue 8, interactive authoring; the paper's future work): rviz interactive
# markers that place, turn and toggle the fluid emitters of a running simulation.
find_package(interactive_markers REQUIRED)

fiv_add_nodelet(fiv_emitter_markers_nodelet CLASS fluid_in_video/EmitterMarkers NODE emitter_markers_node
  SOURCES src/nodes/emitter_markers_nodelet.cpp
  LIBS ${interactive_markers_LIBRARIES})
target_include_directories(fiv_emitter_markers_nodelet PRIVATE ${interactive_markers_INCLUDE_DIRS})

# The solver's live-emitter API (moveEmitter / setEmitterEnabled) is in the fluid stage.
if(FIV_ONLY_STAGES STREQUAL "" OR "fluid" IN_LIST FIV_ONLY_STAGES)
  fiv_add_unit_test(test_fluid_authoring_live SOURCES test/core/fluid/test_authoring_live.cpp LIBS fiv_core_fluid)
endif()
if(FIV_ONLY_STAGES STREQUAL "" OR "fluid" IN_LIST FIV_ONLY_STAGES)
  fiv_add_integration_test(test/pipeline/authoring_live.test
    DEPENDENCIES fiv_emitter_markers_nodelet fiv_fluid_nodelet)
endif()
