// Accuracy of the optical-flow back ends on the five Middlebury flow pairs with ground truth
// (../shared/data/middlebury_flow; a missing folder fails). Bounds: the issue's, or measured
// here (docs/flow.md) plus a margin of about 20 %; they fail if a back end or its settings regress.
#include "fluid_in_video/flow/flow_io.h"
#include "fluid_in_video/flow/optical_flow.h"

#include <opencv2/imgcodecs.hpp>

#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>

using namespace fiv::flow;

namespace {

const std::string kDir = std::string(FIV_SHARED_DATA_DIR) + "/middlebury_flow";

FlowError scorePair(const std::string& seq, const FlowParams& p) {
  const cv::Mat a = cv::imread(kDir + "/" + seq + "/frame10.png", cv::IMREAD_GRAYSCALE);
  const cv::Mat b = cv::imread(kDir + "/" + seq + "/frame11.png", cv::IMREAD_GRAYSCALE);
  std::string err;
  const cv::Mat gt = readFlo(kDir + "/" + seq + "/flow10.flo", &err);
  EXPECT_FALSE(a.empty() || b.empty() || gt.empty()) << seq << ": " << err;
  if (a.empty() || b.empty() || gt.empty()) return FlowError();
  return evaluateFlow(computeRawFlow(a, b, p), gt);
}

}  // namespace

class MiddleburyFlow : public ::testing::Test {
 protected:
  void SetUp() override {
    ASSERT_TRUE(std::filesystem::is_directory(kDir)) << "no Middlebury flow data at " << kDir;
  }
};

// Issue 15: the default back end (chosen leave-one-out over these pairs and large-motion
// synthetic ones, docs/flow.md: held-out mean 0.196 px) stays within the 0.25 px.
TEST_F(MiddleburyFlow, DefaultBackEndMeanEpeOnFivePairs) {
  const FlowParams p;  // defaults: dis, patch 12, stride 4
  double sum = 0;
  for (const char* s : {"Dimetrodon", "Grove2", "Hydrangea", "RubberWhale", "Venus"}) {
    const FlowError e = scorePair(s, p);
    ASSERT_GT(e.pixels, 100000) << s;
    std::printf("%s %s: EPE %.3f px, AE %.2f deg\n", p.method.c_str(), s, e.epe, e.angular_deg);
    sum += e.epe;
  }
  EXPECT_LE(sum / 5, 0.25);
}

// RubberWhale, the bound of the issue: dis_fine measured 0.114 px, DIS-medium 0.220 px.
TEST_F(MiddleburyFlow, RubberWhaleBounds) {
  FlowParams p;
  p.method = "dis_fine";
  const FlowError fine = scorePair("RubberWhale", p);
  EXPECT_LT(fine.epe, 0.14);
  EXPECT_LT(fine.angular_deg, 4.5);
  p.method = "dis_medium";
  const FlowError medium = scorePair("RubberWhale", p);
  EXPECT_LT(medium.epe, 0.27);
  EXPECT_LT(fine.epe, medium.epe);  // the finer pyramid pays
  std::printf("RubberWhale: dis_fine %.3f px, dis_medium %.3f px\n", fine.epe, medium.epe);
}

// Ground-truth files parse with the expected size and mostly known pixels.
TEST_F(MiddleburyFlow, GroundTruthFilesParse) {
  std::string err;
  const cv::Mat gt = readFlo(kDir + "/RubberWhale/flow10.flo", &err);
  ASSERT_FALSE(gt.empty()) << err;
  const cv::Mat img = cv::imread(kDir + "/RubberWhale/frame10.png");
  EXPECT_EQ(gt.size(), img.size());
  const double known = cv::countNonZero(flowKnownMask(gt)) / static_cast<double>(gt.total());
  EXPECT_GT(known, 0.7);
  EXPECT_LT(known, 1.0);  // RubberWhale has unknown (occluded) pixels
}
