# Whole-pipeline tools: the run's per-stage statistics summary.
fiv_add_tool(fiv_stats_summary SOURCES src/tools/stats/stats_summary.cpp)
