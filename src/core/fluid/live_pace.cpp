#include "fluid_in_video/fluid/live_pace.h"

#include <algorithm>
#include <cmath>

namespace fiv {
namespace fluid {

std::string LivePaceParams::validate() const {
  if (!(target >= 0) || !std::isfinite(target)) return "live_pace_target must be >= 0 (0 = off)";
  if (max_cell_scale < 1 || max_cell_scale > 8) return "live_max_cell_scale must be 1..8";
  if (!(window > 0) || !std::isfinite(window)) return "live_pace_window must be > 0";
  if (!(cost_exponent > 0) || !std::isfinite(cost_exponent)) return "the live pace's cost exponent must be > 0";
  return std::string();
}

int chooseCellScale(double pace, int current, const LivePaceParams& p) {
  current = std::max(current, 1);
  if (!p.enabled() || !std::isfinite(pace) || !(pace > 0) || pace <= p.target || current >= p.max_cell_scale)
    return current;  // never finer: each change restarts the simulation
  for (int s = current + 1; s < p.max_cell_scale; ++s)
    if (pace * std::pow(double(current) / s, p.cost_exponent) <= p.target) return s;
  return p.max_cell_scale;
}

}  // namespace fluid
}  // namespace fiv
