#include "fluid_in_video/common/stereo_camera.h"

#include <sstream>

namespace fiv {

std::string StereoCamera::validate() const {
  std::ostringstream err;
  if (fx <= 0 || fy <= 0) err << "focal length must be positive (fx=" << fx << ", fy=" << fy << ")";
  else if (baseline <= 0) err << "baseline must be positive (is " << baseline << " m; right P[3] must be -fx*B)";
  else if (width <= 0 || height <= 0) err << "image size " << width << "x" << height << " is empty";
  return err.str();
}

}  // namespace fiv
