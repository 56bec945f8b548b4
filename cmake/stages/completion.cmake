# Stage completion (paper §3.4 surface completion, §4.2 velocity completion, §4.3 shape
# prediction, §7 visual hull). Core: Eigen + OpenCV only.
fiv_add_core_library(completion SOURCES
  src/core/completion/velocity_completion.cpp)

fiv_add_unit_test(test_completion SOURCES
  test/unit/completion/test_velocity_completion.cpp
  LIBS fiv_core_completion)
