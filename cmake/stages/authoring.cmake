# Stage authoring (issue 8, interactive authoring; the paper's future work): rviz interactive
# markers that place, turn and toggle the fluid emitters of a running simulation. The session's
# policy (fluid/emitter_authoring.h) and the solver's live-emitter API are in the fluid stage.
find_package(interactive_markers REQUIRED)

if(FIV_ONLY_STAGES STREQUAL "" OR "fluid" IN_LIST FIV_ONLY_STAGES)
  fiv_add_nodelet(fiv_emitter_markers_nodelet CLASS fluid_in_video/EmitterMarkers NODE emitter_markers_node
    SOURCES src/nodes/emitter_markers_nodelet.cpp
    LIBS fiv_core_fluid ${interactive_markers_LIBRARIES})
  target_include_directories(fiv_emitter_markers_nodelet PRIVATE ${interactive_markers_INCLUDE_DIRS})
  fiv_add_unit_test(test_fluid_authoring_live SOURCES test/core/fluid/test_authoring_live.cpp
    test/core/fluid/test_emitter_authoring.cpp LIBS fiv_core_fluid)
  fiv_add_integration_test(test/pipeline/authoring_live.test
    DEPENDENCIES fiv_emitter_markers_nodelet fiv_fluid_nodelet)
endif()
