// CPU time of the whole process (all threads, llvmpipe's and the pools' included): a benchmark's
// timing that is less sensitive than wall time to the other jobs of a shared machine.
#pragma once

#include <ctime>

namespace fiv {
namespace cli {

inline double processCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_PROCESS_CPUTIME_ID, &ts);
  return ts.tv_sec + 1e-9 * ts.tv_nsec;
}

}  // namespace cli
}  // namespace fiv
