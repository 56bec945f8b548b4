# Whole-pipeline tools: the run's per-stage statistics summary.
fiv_add_tool(fiv_stats_summary SOURCES src/tools/stats/stats_summary.cpp)

# The whole pipeline on the bundled sample bag (every frame out, closed meshes, visible fluid).
fiv_add_integration_test(test/integration/pipeline_walker.test
  ARGS bag:=${PROJECT_SOURCE_DIR}/bags/walker.bag)
