#include "fluid_in_video/common/stage.h"

#include <cstdio>

namespace fiv {

const char* toString(StageStatus status) {
  switch (status) {
    case StageStatus::kOk: return "ok";
    case StageStatus::kBackground: return "background";
    case StageStatus::kDropped: return "dropped";
  }
  return "?";
}

std::string formatNote(const char* format, double a, double b, double c, double d) {
  char buf[512];
  std::snprintf(buf, sizeof(buf), format, a, b, c, d);
  return buf;
}

}  // namespace fiv
