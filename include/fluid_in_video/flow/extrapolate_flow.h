// Constant-velocity prediction of a pair's flow from the previous pair's (the objects of a video
// move smoothly): the initial flow of DIS on large motions (docs/flow.md, "temporal prior").
#pragma once

#include <opencv2/core.hpp>

namespace fiv {
namespace flow {

// `flow` (CV_32FC2, px) is the flow of frame t to t + direction (direction +1: forward, t -> t+1;
// -1: backward, t -> t-1). Returns the predicted flow of the same direction one frame later,
// t+1 -> t+1+direction, at the pixels of t+1: each pixel x of t reaches t+1 at
// x + direction * f(x) (forward: x + f(x); backward: the reverse of its flow) and carries f(x)
// there (bilinear splat, weights normalised; where several land, their mean). Pixels no splat
// reaches keep f at the same pixel (zero where it is not finite). Non-finite values are skipped.
// In the stage's fill mode the background is one grey, and DIS carries the object's flow over it:
// no mask is needed to keep a still background's zero flow off the object.
cv::Mat extrapolateFlow(const cv::Mat& flow, int direction);

}  // namespace flow
}  // namespace fiv
