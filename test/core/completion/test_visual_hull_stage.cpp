// Visual-hull stage (completion/visual_hull_stage.h): four calibrated cameras around a textured
// sphere translating over a patterned floor, ray-cast exactly with sensor noise; the stage learns
// each camera's segmenter on the empty frames, then carves. Its policies: background frames give
// no mesh, the empty scene an empty mesh, a bad camera the previous shape within max_hold_gap.
#include "fluid_in_video/completion/visual_hull_stage.h"
#include "look_at_camera.h"

#include <Eigen/Geometry>
#include <gtest/gtest.h>
#include <opencv2/core.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>

#include <algorithm>
#include <cmath>

using namespace fiv;
using namespace fiv::completion;

namespace {

const double kRadius = 0.3;
const Eigen::Vector3d kCentre0(0, 0, 0.6), kVelocity(0.4, -0.2, 0.1);  // m, m/s
const double kFps = 10.0;

CalibratedCamera lookAt(const Eigen::Vector3d& centre) {
  return lookAtCamera(centre, Eigen::Vector3d(0, 0, 0.5), 320, 240, 250);
}

std::vector<CalibratedCamera> cameras() {
  std::vector<CalibratedCamera> cams;
  for (int k = 0; k < 4; ++k) {
    const double a = k * M_PI / 2 + 0.3;
    cams.push_back(lookAt(Eigen::Vector3d(3 * std::cos(a), 3 * std::sin(a), 1.5)));
  }
  return cams;
}

// RGB image of camera `cam`: a grey checker floor (z = 0) and wall, and the sphere (red / green
// texture fixed to it, blue 230) when `sphere`; Gaussian noise of 2 grey levels (seeded).
cv::Mat render(const CalibratedCamera& cam, bool sphere, const Eigen::Vector3d& centre, int seed) {
  cv::Mat img(cam.height, cam.width, CV_8UC3);
  const cv::Matx33d Kinv = cam.K.inv();
  const Eigen::Vector3d o = cam.centre();
  for (int v = 0; v < cam.height; ++v)
    for (int u = 0; u < cam.width; ++u) {
      const cv::Vec3d dw = cam.R.t() * (Kinv * cv::Vec3d(u, v, 1.0));
      const Eigen::Vector3d d = Eigen::Vector3d(dw[0], dw[1], dw[2]).normalized();
      double g = 60;  // far wall / sky
      if (d.z() < 0) {
        const Eigen::Vector3d p = o - (o.z() / d.z()) * d;
        g = ((int(std::floor(p.x() / 0.25)) + int(std::floor(p.y() / 0.25))) & 1) ? 90 : 50;
      }
      cv::Vec3d c(g, g, 0.8 * g);
      if (sphere) {
        const Eigen::Vector3d oc = o - centre;
        const double b = oc.dot(d), disc = b * b - (oc.squaredNorm() - kRadius * kRadius);
        if (disc >= 0 && -b - std::sqrt(disc) > 0) {
          const Eigen::Vector3d q = o + (-b - std::sqrt(disc)) * d - centre;
          const double s = std::sin(95 * q.x() + 31 * q.y()) + std::sin(120 * q.y() - 47 * q.z());
          c = cv::Vec3d(150 + 50 * s, 150 - 50 * s, 230);
        }
      }
      img.at<cv::Vec3b>(v, u) = cv::Vec3b(cv::saturate_cast<uchar>(c[0]), cv::saturate_cast<uchar>(c[1]),
                                          cv::saturate_cast<uchar>(c[2]));
    }
  cv::Mat noise(img.size(), CV_16SC3);
  cv::RNG rng(seed);
  rng.fill(noise, cv::RNG::NORMAL, 0, 2);
  cv::Mat out;
  cv::add(img, noise, out, cv::noArray(), CV_8UC3);
  return out;
}

VisualHullInput frame(double stamp, bool sphere, const Eigen::Vector3d& centre, int seed) {
  VisualHullInput in;
  in.stamp = stamp;
  in.cameras = cameras();
  for (std::size_t c = 0; c < in.cameras.size(); ++c)
    in.images.push_back(render(in.cameras[c], sphere, centre, seed * 10 + static_cast<int>(c)));
  in.errors.assign(in.cameras.size(), "");
  return in;
}

Eigen::Vector3d centreAt(int object_frame) { return kCentre0 + (object_frame / kFps) * kVelocity; }

const VisualHullStageParams kParams = [] {
  VisualHullStageParams p;
  p.background.frames = 3;  // the empty frames each test starts with
  return p;
}();

}  // namespace

TEST(VisualHullStage, BackgroundThenEmptySceneThenSphereWithVelocities) {
  VisualHullStage stage(kParams);
  int k = 0;
  for (; k < 3; ++k) {
    const VisualHullOutput out = stage.process(frame(100 + k / kFps, false, {}, k));
    EXPECT_EQ(out.status, StageStatus::kBackground) << k;
    EXPECT_TRUE(out.background_period);
    EXPECT_TRUE(out.mesh.empty());
  }
  const VisualHullOutput empty = stage.process(frame(100 + k / kFps, false, {}, k));
  ++k;
  EXPECT_EQ(empty.status, StageStatus::kOk) << empty.reason;
  EXPECT_TRUE(empty.mesh.empty()) << "the empty scene gave " << empty.mesh.numVertices() << " vertices";
  for (int j = 0; j < 3; ++j, ++k) {
    const Eigen::Vector3d c = centreAt(j);
    const VisualHullOutput out = stage.process(frame(100 + k / kFps, true, c, k));
    ASSERT_EQ(out.status, StageStatus::kOk) << out.reason;
    const Mesh& m = out.mesh;
    ASSERT_GT(m.numVertices(), 500u);
    EXPECT_TRUE(analyzeTopology(m).watertight());
    ASSERT_EQ(out.silhouettes.size(), 4u);
    const double volume = signedVolume(m) / (4.0 / 3.0 * M_PI * std::pow(kRadius, 3));
    Eigen::Vector3f lo, hi;
    boundingBox(m, &lo, &hi);
    const double centre_error = ((lo + hi).cast<double>() / 2 - c).norm();
    std::vector<double> err;
    for (const auto& v : m.velocities) err.push_back((v.cast<double>() - kVelocity).norm() / kVelocity.norm());
    std::nth_element(err.begin(), err.begin() + err.size() / 2, err.end());
    std::printf("object frame %d: %zu vertices, volume %.3f x sphere, box centre error %.1f mm, median velocity error "
                "%.1f %%\n", j, m.numVertices(), volume, 1000 * centre_error, 100 * err[err.size() / 2]);
    // A 4-view hull is larger than the sphere; a silhouette that lost the object's parts would
    // carve it below 1, one with floor or wall in it far above.
    EXPECT_GT(volume, 0.95);
    EXPECT_LT(volume, 1.3);
    EXPECT_LT(centre_error, 0.02);
    if (j == 0)
      EXPECT_EQ(err[err.size() / 2], 1.0) << "the first object frame has no previous one: zero velocities";
    else
      EXPECT_LT(err[err.size() / 2], 0.2);  // zero velocities would be 100 %
  }
}

TEST(VisualHullStage, BadCameraKeepsThePreviousShapeWithinMaxHoldGap) {
  VisualHullStage stage(kParams);
  int k = 0;
  for (; k < 3; ++k) stage.process(frame(100 + k / kFps, false, {}, k));
  const VisualHullOutput good = stage.process(frame(100 + k / kFps, true, centreAt(0), k));
  ++k;
  ASSERT_EQ(good.status, StageStatus::kOk) << good.reason;
  // cam2 sees the empty scene while the others see the sphere.
  VisualHullInput in = frame(100 + k / kFps, true, centreAt(1), k);
  ++k;
  in.images[1] = render(in.cameras[1], false, {}, 7);
  const VisualHullOutput held = stage.process(in);
  EXPECT_TRUE(held.dropped());
  EXPECT_TRUE(held.held);
  EXPECT_NE(held.reason.find("empty silhouette in cam2"), std::string::npos) << held.reason;
  EXPECT_NE(held.reason.find("previous shape kept"), std::string::npos) << held.reason;
  ASSERT_EQ(held.mesh.numVertices(), good.mesh.numVertices());
  EXPECT_EQ(held.mesh.positions, good.mesh.positions);
  EXPECT_EQ(std::count(held.mesh.visible.begin(), held.mesh.visible.end(), 0),
            static_cast<long>(held.mesh.numVertices()));
  // A camera the front end could not convert: named in the reason.
  in = frame(100 + k / kFps, true, centreAt(2), k);
  ++k;
  in.errors[2] = "image: encoding '32FC1'";
  const VisualHullOutput bad = stage.process(in);
  EXPECT_TRUE(bad.held);
  EXPECT_NE(bad.reason.find("cam3 image: encoding '32FC1'"), std::string::npos) << bad.reason;
  // Past max_hold_gap (1 s) after the last hull: an empty mesh.
  in = frame(100 + k / kFps + 1.5, true, centreAt(3), k);
  in.cameras[0].width = 100;
  const VisualHullOutput late = stage.process(in);
  EXPECT_TRUE(late.dropped());
  EXPECT_FALSE(late.held);
  EXPECT_TRUE(late.mesh.empty());
  EXPECT_NE(late.reason.find("cam1 camera_info of another size"), std::string::npos) << late.reason;
}

TEST(VisualHullStage, KeysAndLiveParameters) {
  VisualHullStageParams p;
  ParamList l;
  describe(&p, &l);
  EXPECT_EQ(l.get("cameras").items().size(), 4u);
  EXPECT_TRUE(l.contains("bc_lambda"));  // the segmentation stage's segmenter keys
  ParamValue m = ParamValue::map();
  m.set("cameras", ParamValue::list({ParamValue::string("a"), ParamValue::string("b")}));
  ASSERT_EQ(l.load(LayeredParamSource(m)), "");
  EXPECT_EQ(p.cameras, (std::vector<std::string>{"a", "b"}));
  EXPECT_NE(l.set("cameras", ParamValue::list({ParamValue::integer(1)})).find("cameras: expected strings"),
            std::string::npos);
  EXPECT_NE(l.set("cameras", ParamValue::string("a")).find("cameras: expected a list"), std::string::npos);
  VisualHullStage stage(kParams);
  VisualHullStageParams q = kParams;
  q.voxel_size = 0.02;
  EXPECT_EQ(stage.updateParams(q), "");
  EXPECT_DOUBLE_EQ(stage.params().voxel_size, 0.02);
  q.cameras.pop_back();
  EXPECT_NE(stage.updateParams(q).find("cameras is fixed"), std::string::npos);
  q = kParams;
  q.bc.lambda = 4;
  EXPECT_NE(stage.updateParams(q).find("bc_lambda is fixed"), std::string::npos);
}

// The real four-camera room (shared/data/multicam_room, approximate student calibration; the
// calibration's z points down: turned to z up as fiv_make_multicam_bag does), through the
// stage as the nodelet feeds it: 10 empty frames, then video frame 100. One closed mesh of the
// seated person (with the chair) of plausible size.
TEST(VisualHullStage, RealRoomFootage) {
  const std::string dir = std::string(FIV_SHARED_DATA_DIR) + "/multicam_room";
  VisualHullStageParams p;
  p.background.frames = 10;
  VisualHullStage stage(p);
  std::vector<CalibratedCamera> cams;
  std::vector<cv::VideoCapture> backgrounds, videos;
  for (int c = 1; c <= 4; ++c) {
    const std::string cd = dir + "/cam" + std::to_string(c);
    backgrounds.emplace_back(cd + "/background.avi");
    videos.emplace_back(cd + "/video.avi");
    ASSERT_TRUE(backgrounds.back().isOpened() && videos.back().isOpened()) << "cannot read " << cd;
    CalibratedCamera cam;
    std::string err;
    ASSERT_TRUE(readCameraConfig(cd + "/config.xml", 1000.0, 644, 486, &cam, &err)) << err;
    cam.R = cam.R * cv::Matx33d(1, 0, 0, 0, -1, 0, 0, 0, -1);  // x_up = diag(1, -1, -1) x_calib
    cams.push_back(cam);
  }
  auto next = [&](std::vector<cv::VideoCapture>& src, double stamp) {
    VisualHullInput in;
    in.stamp = stamp;
    in.cameras = cams;
    in.errors.assign(4, "");
    for (auto& v : src) {
      cv::Mat bgr, rgb;
      EXPECT_TRUE(v.read(bgr));
      if (!bgr.empty()) cv::cvtColor(bgr, rgb, cv::COLOR_BGR2RGB);
      in.images.push_back(rgb);
    }
    return in;
  };
  int k = 0;
  for (; k < 10; ++k) ASSERT_EQ(stage.process(next(backgrounds, k / 25.0)).status, StageStatus::kBackground);
  VisualHullInput in;
  for (int i = 0; i <= 100; ++i) in = next(videos, (k + i) / 25.0);
  in.stamp = k / 25.0;
  const VisualHullOutput out = stage.process(in);
  ASSERT_EQ(out.status, StageStatus::kOk) << out.reason;
  for (int c = 0; c < 4; ++c) EXPECT_GT(cv::countNonZero(out.silhouettes[c]), 2000) << "camera " << c + 1;
  const MeshTopology topo = analyzeTopology(out.mesh);
  EXPECT_TRUE(topo.watertight());
  Eigen::Vector3f lo, hi;
  boundingBox(out.mesh, &lo, &hi);
  const Eigen::Vector3f ext = hi - lo;
  std::printf("room hull: %zu components, %.3f m^3, %.2f x %.2f x %.2f m, z %.2f..%.2f\n", topo.components,
              signedVolume(out.mesh), ext.x(), ext.y(), ext.z(), lo.z(), hi.z());
  EXPECT_GT(signedVolume(out.mesh), 0.05);  // a seated adult with chair: 0.05 .. 1 m^3
  EXPECT_LT(signedVolume(out.mesh), 1.0);
  EXPECT_GT(ext.z(), 0.8);                  // taller than 0.8 m, shorter than 2.2 m
  EXPECT_LT(ext.z(), 2.2);
}
