// Graph-cut stereo on the synthetic scenes against exact ground truth: the background once on
// the whole (mean) empty pair, then the foreground only (ground-truth masks, so that the
// stereo is measured alone) with the background disparity as lower bound. Bounds: foreground
// bad-1.0 <= 3 % (issue 3); the visible mesh never links correctly estimated pixels across a
// ground-truth discontinuity; normals face the camera; the filter lowers the mean error.
#include "fluid_in_video/stereo/graph_cut_stereo.h"
#include "fluid_in_video/stereo/triangulate.h"
#include "fluid_in_video/synthetic/scene.h"

#include <gtest/gtest.h>
#include <opencv2/imgproc.hpp>

#include <cmath>
#include <cstdio>

namespace {

using namespace fiv::stereo;

cv::Mat meanImage(const std::vector<cv::Mat>& imgs) {
  cv::Mat acc(imgs[0].size(), CV_32FC3, cv::Scalar::all(0));
  for (const cv::Mat& m : imgs) cv::accumulate(m, acc);
  cv::Mat out;
  acc.convertTo(out, CV_8UC3, 1.0 / imgs.size());
  return out;
}

class StereoSynthetic : public ::testing::TestWithParam<std::string> {};

TEST_P(StereoSynthetic, ForegroundBad1AndMeshWithoutBridges) {
  fiv::synthetic::SceneParams sp;
  sp.scene = GetParam();
  sp.frames = 3;
  fiv::synthetic::SceneRenderer scene(sp);
  const fiv::StereoCamera cam = scene.camera();
  std::vector<cv::Mat> bl, br;
  for (int i = 0; i < sp.background_frames; ++i) {
    const auto f = scene.render(i);
    bl.push_back(f.left_rgb);
    br.push_back(f.right_rgb);
  }
  GraphCutStereoParams p;
  p.min_disparity = 0;
  p.max_disparity = 40;
  const auto bg = computeDisparity(meanImage(bl), meanImage(br), cv::Mat(), p);
  ASSERT_TRUE(bg.ok) << bg.error;
  // Background accuracy on the pixels with a match in view (x >= max disparity).
  const auto f0 = scene.render(0);
  long bg_n = 0, bg_bad = 0;
  for (int y = 0; y < f0.left_disparity.rows; ++y)
    for (int x = p.max_disparity; x < f0.left_disparity.cols; ++x) {
      ++bg_n;
      bg_bad += !(std::abs(bg.disparity(y, x) - f0.left_disparity.at<float>(y, x)) <= 1.0f);
    }
  cv::Mat1f lower = bg.disparity - 1.5f;

  long n = 0, bad = 0, bad_raw = 0, tris = 0, bridges = 0, bridges_accurate = 0, normals = 0, facing = 0;
  double abs_final = 0, abs_raw = 0;
  for (int i = sp.background_frames; i < scene.numFrames(); ++i) {
    const auto f = scene.render(i);
    const auto r = computeDisparity(f.left_rgb, f.right_rgb, f.left_mask, p, lower);
    ASSERT_TRUE(r.ok) << r.error;
    for (int y = 0; y < f.left_mask.rows; ++y)
      for (int x = 0; x < f.left_mask.cols; ++x) {
        if (!f.left_mask.at<uchar>(y, x)) continue;
        const float g = f.left_disparity.at<float>(y, x);
        ++n;
        const float e = std::abs(r.disparity(y, x) - g), er = std::abs(r.raw_disparity(y, x) - g);
        bad += !(e <= 1.0f);
        bad_raw += !(er <= 1.0f);
        abs_final += std::min(e, 5.f);
        abs_raw += std::min(er, 5.f);
      }
    std::vector<cv::Point> pix;
    const fiv::Mesh mesh = disparityToMesh(r.disparity, cam, TriangulationParams(), &pix);
    ASSERT_TRUE(mesh.validate().empty());
    for (const auto& t : mesh.triangles) {
      ++tris;
      float lo = 1e9f, hi = -1e9f;
      bool accurate = true;
      for (int k = 0; k < 3; ++k) {
        const float g = f.left_disparity.at<float>(pix[t[k]]);
        lo = std::min(lo, g);
        hi = std::max(hi, g);
        accurate &= std::abs(r.disparity(pix[t[k]]) - g) <= 1.0f;
      }
      // Adjacent pixels on one smooth surface differ by far less than 2 px here.
      bridges += hi - lo >= 2.0f;
      bridges_accurate += hi - lo >= 2.0f && accurate;
    }
    for (std::size_t v = 0; v < mesh.positions.size(); ++v) {
      ++normals;
      facing += mesh.normals[v].dot(-mesh.positions[v]) > 0.f;
    }
  }
  std::printf("[stereo] synthetic %-11s background bad-1.0 %.2f %%  foreground bad-1.0 final %.2f %% labels %.2f %%  "
              "mean |err| final %.3f labels %.3f px  triangles %ld bridging %ld (with all vertices within 1 px: %ld)  normals facing %.4f\n",
              sp.scene.c_str(), 100.0 * bg_bad / bg_n, 100.0 * bad / n, 100.0 * bad_raw / n, abs_final / n,
              abs_raw / n, tris, bridges, bridges_accurate, static_cast<double>(facing) / normals);
  EXPECT_LE(100.0 * bad / n, 3.0);
  EXPECT_LT(abs_final, abs_raw);  // the sub-pixel fit and filter remove the staircase
  // No triangle spans a ground-truth discontinuity: the silhouette's mixed pixels, whose
  // disparity is that of the interior (the 60 bridges of two_objects before), are not meshed
  // (TriangulationParams::boundary_erosion).
  EXPECT_EQ(bridges_accurate, 0);
  EXPECT_EQ(bridges, 0);
  EXPECT_GT(tris, n);  // about two triangles per pixel: the surface is actually meshed
  EXPECT_GE(static_cast<double>(facing) / normals, 0.98);
}

INSTANTIATE_TEST_SUITE_P(Scenes, StereoSynthetic, ::testing::Values("walker", "two_objects"));

}  // namespace
