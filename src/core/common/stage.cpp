#include "fluid_in_video/common/stage.h"

namespace fiv {

const char* toString(StageStatus status) {
  switch (status) {
    case StageStatus::kOk: return "ok";
    case StageStatus::kBackground: return "background";
    case StageStatus::kDropped: return "dropped";
  }
  return "?";
}

}  // namespace fiv
