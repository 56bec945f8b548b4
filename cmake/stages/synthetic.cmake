# Stage `synthetic`: analytic ray-cast binocular scenes with exact ground truth (ROS-free core),
# the fiv_synth bag writer, and the self-check tests.
fiv_add_core_library(synthetic SOURCES
  src/core/synthetic/scene.cpp
  src/core/synthetic/self_check.cpp)

fiv_add_tool(fiv_synth SOURCES src/tools/synthetic/fiv_synth.cpp LIBS fiv_core_synthetic)

fiv_add_unit_test(test_synthetic SOURCES test/core/synthetic/test_synthetic.cpp LIBS fiv_core_synthetic)

# Ground-truth bags of the committed samples (too big to commit): same commands as bags/README.md.
set(FIV_SYNTH_GT_DIR ${CMAKE_BINARY_DIR}/bags)
add_custom_command(
  OUTPUT ${FIV_SYNTH_GT_DIR}/walker_gt.bag ${FIV_SYNTH_GT_DIR}/two_objects_gt.bag
  COMMAND ${CMAKE_COMMAND} -E make_directory ${FIV_SYNTH_GT_DIR}
  COMMAND $<TARGET_FILE:fiv_synth> --scene walker --seed 1 --frames 24 --noise 1.0 --gt ${FIV_SYNTH_GT_DIR}/walker_gt.bag
  COMMAND $<TARGET_FILE:fiv_synth> --scene two_objects --seed 2 --frames 24 --noise 1.0 --gt ${FIV_SYNTH_GT_DIR}/two_objects_gt.bag
  DEPENDS fiv_synth
  COMMENT "fiv_synth: ground-truth bags of the sample scenes into ${FIV_SYNTH_GT_DIR}")
add_custom_target(fiv_synthetic_gt DEPENDS ${FIV_SYNTH_GT_DIR}/walker_gt.bag ${FIV_SYNTH_GT_DIR}/two_objects_gt.bag)

# The committed sample bags match the renderer bit for bit and carry the input contract.
fiv_add_unit_test(test_synthetic_bag SOURCES test/core/synthetic/test_synthetic_bag.cpp LIBS fiv_core_synthetic fiv_ros)
