// What ties a saved background to the input it was learned from: the cameras'
// calibration and a coarse picture of the first frame. A stage restarted mid-sequence restores
// its saved background only when the input it now sees has the same signature; a second bag
// played on the same roscore, with later stamps, learns its own.
//
//   InputSignature saved = signatureOf(calibration_numbers, first_background_left_image);
//   ... later, a new instance sees its first pair:
//   SignatureMatch m = compareSignatures(saved, signatureOf(numbers, first_left_image));
//   if (m.same) restore(); else learn(), log(m.why);
//
// Only std and OpenCV here.
#pragma once

#include <opencv2/core.hpp>

#include <string>
#include <vector>

namespace fiv {

struct InputSignature {
  std::string calibration;  // hex digest of the calibration numbers; "" = unknown
  cv::Mat1f thumbnail;      // kThumbnailRows x kThumbnailCols block means of the grey image; empty = unknown
  bool empty() const { return calibration.empty() && thumbnail.empty(); }
};

constexpr int kThumbnailCols = 33, kThumbnailRows = 24;

// FNV-1a (64 bit) over the numbers rounded to 1e-6 (what a camera_info carries: size, K, D, R, P
// of both cameras), as 16 hex digits.
std::string calibrationDigest(const std::vector<double>& numbers);
// The signature of an input: its calibration and its (RGB or grey) image; either may be empty.
InputSignature signatureOf(const std::vector<double>& calibration, const cv::Mat& image);

// The thumbnails are compared by the order of neighbouring cells (a difference hash: which of two
// adjacent cells is brighter), so exposure changes do not count; near-ties of the saved thumbnail
// are left out (noise flips them).
struct SignatureParams {
  double tie = 3.0;             // grey levels: saved neighbour differences below this are not compared
  double min_agreement = 0.7;   // of the compared neighbour pairs: the same view (a foreground object
                                // and noise flip the rest; an unrelated view agrees on about half)
  std::string validate() const;
};

struct SignatureMatch {
  bool same = false;
  double agreement = 0.0;       // of the compared neighbour pairs (1 when no thumbnail is compared)
  std::string why;              // when !same: what differs
};

// Unknown parts are not compared (both unknown: same, agreement 1).
SignatureMatch compareSignatures(const InputSignature& saved, const InputSignature& now,
                                 const SignatureParams& params = SignatureParams());

// For the parameter server: the thumbnail as a flat list (row major), and back (false when the
// list has the wrong size).
std::vector<double> thumbnailToList(const cv::Mat1f& thumbnail);
bool thumbnailFromList(const std::vector<double>& list, cv::Mat1f* thumbnail);

}  // namespace fiv
