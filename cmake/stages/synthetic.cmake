# Stage `synthetic`: analytic ray-cast binocular scenes with exact ground truth (ROS-free core),
# the fiv_synth bag writer, and the self-check tests.
fiv_add_core_library(synthetic SOURCES
  src/core/synthetic/scene.cpp
  src/core/synthetic/self_check.cpp)

fiv_add_tool(fiv_synth SOURCES src/tools/synthetic/fiv_synth.cpp LIBS fiv_core_synthetic)

fiv_add_unit_test(test_synthetic SOURCES test/unit/synthetic/test_synthetic.cpp LIBS fiv_core_synthetic)
