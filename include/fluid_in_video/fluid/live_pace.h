// Live pace of the fluid (issue 17): in a live run the fluid must simulate a second of footage in
// at most a second of wall time, or the liquid in the video moves slower than the footage
// (docs/robustness.md "Session 13"). The grid's step costs about (cells x CFL sub-steps): cells
// `scale` times wider cost about scale^-cost_exponent.
//
//   int s = chooseCellScale(step_wall_per_sim_s, current_scale, params);  // >= current_scale
//
// The fluid stage (fluid_stage.h) measures its solver's steps' wall time per simulated second
// over each window, and restarts the simulation on the coarser grid when the choice goes up.
#pragma once

#include <string>

namespace fiv {
namespace fluid {

struct LivePaceParams {
  double target = 0.0;          // wall s of stepping per simulated s aimed at (0 = off: the grid as placed);
                                // below 1 leaves the rest of the wall time to each state's fixed work
                                // (the object's solid, the surface, publishing)
  int max_cell_scale = 3;       // the coarsest grid: cells this many times the placed voxel
  double window = 1.0;          // s simulated per measurement
  double cost_exponent = 3.0;   // the step's cost ~ scale^-cost_exponent (cells; sub-steps add up to one more)
  bool enabled() const { return target > 0; }
  std::string validate() const;  // empty when usable, else the reason
};

// The integer cell scale (>= current, <= max_cell_scale) whose predicted pace,
// pace x (current / scale)^cost_exponent, is at most target; `current` when the pace is already
// within it or not a finite positive number, max_cell_scale when no scale reaches it.
int chooseCellScale(double pace, int current, const LivePaceParams& params);

}  // namespace fluid
}  // namespace fiv
