// Segmentation nodelet (paper §3.1-3.2): one foreground segmenter per camera (the cameras are
// not photometrically calibrated), back end "background_cut" (default) or "mog2".
//
// Subscribes (exact-time pair): /stereo/left/image_rect_color, /stereo/right/image_rect_color
//   (rgb8 / bgr8 / rgba8 / bgra8; any other encoding is refused with a throttled error).
// The first `background_frames` pairs are the empty scene: they train the models and get
// all-zero masks. Publishes, stamped as the input pair, for every pair:
//   /fiv/left/mask, /fiv/right/mask   mono8, 255 = foreground
//   /fiv/stats                        StageStats ("segmentation")
#include "fluid_in_video/segmentation/segmenter.h"
#include "ros/stage_reporter.h"

#include <cv_bridge/cv_bridge.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <opencv2/imgproc.hpp>

#include <memory>
#include <string>

namespace fluid_in_video {

namespace enc = sensor_msgs::image_encodings;

struct SegmentationNodeParams {
  std::string backend = "background_cut";  // background_cut | mog2
  int background_frames = 5;               // leading pairs of the empty scene
  int queue_size = 10;                     // synchroniser queue (pairs)
  bool approximate_sync = false;           // exact stamps by default (a pair has identical stamps)
  fiv::segmentation::BackgroundCutParams bc;
  fiv::segmentation::Mog2Params mog2;
  std::string validate() const {
    if (backend != "background_cut" && backend != "mog2") return "backend must be background_cut or mog2";
    if (background_frames < 1) return "background_frames must be >= 1";
    if (queue_size < 1) return "queue_size must be >= 1";
    std::string e = bc.validate();
    if (!e.empty()) return e;
    return mog2.validate();
  }
};

// The only place that reads this stage's parameters (defaults = the structs' defaults).
SegmentationNodeParams loadSegmentationParams(const ros::NodeHandle& pnh) {
  SegmentationNodeParams p;
  pnh.param("backend", p.backend, p.backend);
  pnh.param("background_frames", p.background_frames, p.background_frames);
  pnh.param("queue_size", p.queue_size, p.queue_size);
  pnh.param("approximate_sync", p.approximate_sync, p.approximate_sync);
  auto& b = p.bc;
  pnh.param("bc_gmm_components", b.background.gmm_components, b.background.gmm_components);
  pnh.param("bc_gmm_samples", b.background.gmm_samples, b.background.gmm_samples);
  pnh.param("bc_min_sigma", b.background.min_sigma, b.background.min_sigma);
  pnh.param("bc_mix_alpha", b.mix_alpha, b.mix_alpha);
  pnh.param("bc_fg_components", b.fg_components, b.fg_components);
  pnh.param("bc_fg_min_pixels", b.fg_min_pixels, b.fg_min_pixels);
  pnh.param("bc_fg_uniform_weight", b.fg_uniform_weight, b.fg_uniform_weight);
  pnh.param("bc_lambda", b.lambda, b.lambda);
  pnh.param("bc_attenuation_k", b.attenuation_k, b.attenuation_k);
  pnh.param("bc_attenuation_sigma_z", b.attenuation_sigma_z, b.attenuation_sigma_z);
  pnh.param("bc_min_blob_area", b.min_blob_area, b.min_blob_area);
  auto& m = p.mog2;
  pnh.param("mog2_history", m.history, m.history);
  pnh.param("mog2_var_threshold", m.var_threshold, m.var_threshold);
  pnh.param("mog2_learning_rate", m.learning_rate, m.learning_rate);
  pnh.param("mog2_open_size", m.open_size, m.open_size);
  pnh.param("mog2_min_blob_area", m.min_blob_area, m.min_blob_area);
  return p;
}

// rgb8 image of a colour message, or empty with the reason.
cv::Mat toRgb(const sensor_msgs::ImageConstPtr& msg, std::string* error) {
  const std::string& e = msg->encoding;
  if (e != enc::RGB8 && e != enc::BGR8 && e != enc::RGBA8 && e != enc::BGRA8) {
    *error = "encoding '" + e + "' (need rgb8, bgr8, rgba8 or bgra8)";
    return cv::Mat();
  }
  try {
    return cv_bridge::toCvShare(msg, enc::RGB8)->image;
  } catch (const cv_bridge::Exception& ex) {
    *error = std::string("cv_bridge: ") + ex.what();
    return cv::Mat();
  }
}

class SegmentationNodelet : public nodelet::Nodelet {
 private:
  using Image = sensor_msgs::Image;
  using ExactPolicy = message_filters::sync_policies::ExactTime<Image, Image>;
  using ApproxPolicy = message_filters::sync_policies::ApproximateTime<Image, Image>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    params_ = loadSegmentationParams(pnh);
    const std::string err = params_.validate();
    if (!err.empty()) {
      NODELET_FATAL("segmentation: invalid parameter: %s; not starting", err.c_str());
      return;
    }
    left_ = fiv::segmentation::makeSegmenter(params_.backend, params_.bc, params_.mog2);
    right_ = fiv::segmentation::makeSegmenter(params_.backend, params_.bc, params_.mog2);
    reporter_.init(nh, "segmentation");
    pub_left_ = nh.advertise<Image>("/fiv/left/mask", 5);
    pub_right_ = nh.advertise<Image>("/fiv/right/mask", 5);
    sub_left_.subscribe(nh, "/stereo/left/image_rect_color", params_.queue_size);
    sub_right_.subscribe(nh, "/stereo/right/image_rect_color", params_.queue_size);
    if (params_.approximate_sync) {
      approx_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(ApproxPolicy(params_.queue_size), sub_left_, sub_right_);
      approx_->registerCallback(&SegmentationNodelet::callback, this);
    } else {
      exact_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(params_.queue_size), sub_left_, sub_right_);
      exact_->registerCallback(&SegmentationNodelet::callback, this);
    }
    NODELET_INFO("segmentation: backend %s, %d background frames", params_.backend.c_str(), params_.background_frames);
  }

  void publish(const cv::Mat1b& left, const cv::Mat1b& right, const std_msgs::Header& hl, const std_msgs::Header& hr) {
    pub_left_.publish(cv_bridge::CvImage(hl, enc::MONO8, left).toImageMsg());
    pub_right_.publish(cv_bridge::CvImage(hr, enc::MONO8, right).toImageMsg());
  }

  void callback(const sensor_msgs::ImageConstPtr& lmsg, const sensor_msgs::ImageConstPtr& rmsg) {
    reporter_.begin();
    const ros::Time stamp = lmsg->header.stamp;
    std::string err;
    const cv::Mat l = toRgb(lmsg, &err);
    if (l.empty()) {
      NODELET_ERROR_THROTTLE(10, "segmentation: left image at %.3f: %s; pair dropped", stamp.toSec(), err.c_str());
      reporter_.dropped(stamp);
      return;
    }
    const cv::Mat r = toRgb(rmsg, &err);
    if (r.empty()) {
      NODELET_ERROR_THROTTLE(10, "segmentation: right image at %.3f: %s; pair dropped", stamp.toSec(), err.c_str());
      reporter_.dropped(stamp);
      return;
    }
    if (l.size() != r.size()) {
      NODELET_ERROR_THROTTLE(10, "segmentation: left %dx%d and right %dx%d images differ in size at %.3f; pair dropped",
                             l.cols, l.rows, r.cols, r.rows, stamp.toSec());
      reporter_.dropped(stamp);
      return;
    }
    if (background_seen_ < params_.background_frames) {
      if (!left_->addBackgroundFrame(l, &err) || !right_->addBackgroundFrame(r, &err)) {
        NODELET_ERROR_THROTTLE(10, "segmentation: background frame at %.3f refused: %s", stamp.toSec(), err.c_str());
        reporter_.dropped(stamp);
        return;
      }
      ++background_seen_;
      if (background_seen_ == params_.background_frames) {
        if (!left_->finishBackground(&err) || !right_->finishBackground(&err)) {
          NODELET_ERROR("segmentation: background model failed: %s; collecting background frames again", err.c_str());
          background_seen_ = 0;
          left_ = fiv::segmentation::makeSegmenter(params_.backend, params_.bc, params_.mog2);
          right_ = fiv::segmentation::makeSegmenter(params_.backend, params_.bc, params_.mog2);
        } else {
          NODELET_INFO("segmentation: background model ready after %d pairs", background_seen_);
        }
      }
      const cv::Mat1b empty(l.size(), static_cast<uchar>(0));
      publish(empty, empty, lmsg->header, rmsg->header);
      reporter_.done(stamp);
      return;
    }
    const auto rl = left_->segment(l);
    const auto rr = right_->segment(r);
    if (!rl.ok || !rr.ok) {
      NODELET_ERROR_THROTTLE(10, "segmentation: frame at %.3f: %s; pair dropped", stamp.toSec(),
                             (!rl.ok ? rl.error : rr.error).c_str());
      reporter_.dropped(stamp);
      return;
    }
    if (cv::countNonZero(rl.mask) == 0) {
      NODELET_DEBUG_THROTTLE(10, "segmentation: no foreground in the left image at %.3f", stamp.toSec());
    }
    publish(rl.mask, rr.mask, lmsg->header, rmsg->header);
    reporter_.done(stamp);
  }

  SegmentationNodeParams params_;
  std::unique_ptr<fiv::segmentation::Segmenter> left_, right_;
  int background_seen_ = 0;
  fiv::StageReporter reporter_;
  ros::Publisher pub_left_, pub_right_;
  message_filters::Subscriber<Image> sub_left_, sub_right_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_;
};

}  // namespace fluid_in_video

PLUGINLIB_EXPORT_CLASS(fluid_in_video::SegmentationNodelet, nodelet::Nodelet)
