# Stage flow: optical flow back ends, partial scene flow (paper §4.1), evaluation tools.
fiv_add_core_library(flow SOURCES
  src/core/flow/optical_flow.cpp
  src/core/flow/flow_io.cpp)

fiv_add_tool(fiv_eval_flow SOURCES src/tools/eval_flow/eval_flow.cpp LIBS fiv_core_flow)
target_compile_definitions(fiv_eval_flow PRIVATE FIV_SHARED_DATA_DIR="${FIV_SHARED_DATA_DIR}")
