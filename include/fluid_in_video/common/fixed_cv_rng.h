#pragma once
// OpenCV's k-means (the colour GMMs' initialisation) draws from its per-thread RNG. A FixedCvRng
// for the length of a stage call makes the result depend on the input only, not on the thread a
// front end runs the stage on (the nodelet manager's workers, the pipeline's threads) or on what
// ran there before; the thread's state is restored afterwards.
#include <opencv2/core.hpp>

#include <cstdint>

namespace fiv {

class FixedCvRng {
 public:
  FixedCvRng() : saved_(cv::theRNG().state) { cv::theRNG().state = cv::RNG().state; }
  ~FixedCvRng() { cv::theRNG().state = saved_; }
  FixedCvRng(const FixedCvRng&) = delete;
  FixedCvRng& operator=(const FixedCvRng&) = delete;

 private:
  std::uint64_t saved_;
};

}  // namespace fiv
