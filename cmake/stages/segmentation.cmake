# Stage segmentation (paper §3.1-3.2): background appearance model, Background Cut, MOG2 baseline.
find_package(PkgConfig REQUIRED)
pkg_check_modules(FIV_MAXFLOW REQUIRED IMPORTED_TARGET maxflow)
find_package(OpenCV REQUIRED COMPONENTS video)

fiv_add_core_library(segmentation
  SOURCES src/core/segmentation/background_model.cpp
          src/core/segmentation/background_geometry.cpp
          src/core/segmentation/segmenter.cpp
          src/core/segmentation/background_check.cpp
          src/core/segmentation/stereo_segmenter.cpp
          src/core/segmentation/view_correlation.cpp
  LIBS PkgConfig::FIV_MAXFLOW opencv_video)
# The stage layer (segmentation_stage.h): the core functions with their policies over time. It
# computes the background geometry with the stereo stage's graph cut (no cycle: fiv_core_stereo
# does not link segmentation).
if(NOT FIV_ONLY_STAGES STREQUAL "" AND NOT "stereo" IN_LIST FIV_ONLY_STAGES)
  message(FATAL_ERROR "the segmentation stage needs the stereo stage: -DFIV_ONLY_STAGES=\"stereo;segmentation;...\"")
endif()
target_sources(fiv_core_segmentation PRIVATE src/core/segmentation/segmentation_stage.cpp)
target_link_libraries(fiv_core_segmentation PRIVATE fiv_core_stereo)

# Accuracy against the synthetic ground truth (needs the synthetic stage configured).
if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  fiv_add_unit_test(test_segmentation_synthetic
    SOURCES test/core/accuracy/test_segmentation_synthetic.cpp
    LIBS fiv_core_segmentation fiv_core_synthetic)
  fiv_add_unit_test(test_segmentation_background_check
    SOURCES test/core/segmentation/test_background_check.cpp
    LIBS fiv_core_segmentation fiv_core_synthetic)
  fiv_add_unit_test(test_segmentation_view_correlation
    SOURCES test/core/segmentation/test_view_correlation.cpp
    LIBS fiv_core_segmentation fiv_core_synthetic)
  fiv_add_unit_test(test_input_signature
    SOURCES test/core/segmentation/test_input_signature.cpp
    LIBS fiv_core_synthetic)
  # Cast shadows and flicker, with the background geometry of the stereo stage.
  if(FIV_ONLY_STAGES STREQUAL "" OR "stereo" IN_LIST FIV_ONLY_STAGES)
    fiv_add_unit_test(test_segmentation_shadows
      SOURCES test/core/accuracy/test_segmentation_shadows.cpp
      LIBS fiv_core_segmentation fiv_core_synthetic fiv_core_stereo)
  endif()
  # The stage (fiv_batch's, the nodelet's) computes that geometry itself: held-out creature_box.
  fiv_add_unit_test(test_segmentation_stage_shadows
    SOURCES test/core/accuracy/test_segmentation_stage_shadows.cpp
    LIBS fiv_core_segmentation fiv_core_synthetic)
endif()

fiv_add_nodelet(fiv_segmentation_nodelet CLASS fluid_in_video/Segmentation
  SOURCES src/nodes/segmentation_nodelet.cpp
  LIBS fiv_core_segmentation
  NODE segmentation_node)

fiv_add_unit_test(test_segmentation_core
  SOURCES test/core/segmentation/test_segmentation.cpp
  LIBS fiv_core_segmentation)
fiv_add_unit_test(test_segmentation_geometry
  SOURCES test/core/segmentation/test_background_geometry.cpp
  LIBS fiv_core_segmentation)

if(FIV_ONLY_STAGES STREQUAL "" OR "synthetic" IN_LIST FIV_ONLY_STAGES)
  fiv_add_tool(fiv_eval_segmentation SOURCES src/tools/eval_stereo/eval_segmentation.cpp
    LIBS fiv_core_segmentation fiv_core_synthetic opencv_videoio)
  # The background geometry from the pipeline's own stereo (geometry=stereo), when configured.
  if(FIV_ONLY_STAGES STREQUAL "" OR "stereo" IN_LIST FIV_ONLY_STAGES)
    target_link_libraries(fiv_eval_segmentation fiv_core_stereo)
    target_compile_definitions(fiv_eval_segmentation PRIVATE FIV_HAVE_STEREO=1)
  endif()
endif()

# Background period by stamp (include/fluid_in_video/common/background_period.h, shared with stereo).
fiv_add_unit_test(test_background_period
  SOURCES test/core/segmentation/test_background_period.cpp LIBS fiv_core_common)

fiv_add_integration_test(test/nodes/segmentation_bad_input.test DEPENDENCIES fiv_segmentation_nodelet)
# Live conditions: dropped background pairs, dynamic_reconfigure, respawn with a restored model.
fiv_add_integration_test(test/nodes/segmentation_live.test DEPENDENCIES fiv_segmentation_nodelet segmentation_node)
