// Segmentation nodelet (paper §3.1-3.2): one foreground segmenter per camera (the cameras are
// not photometrically calibrated), back end "background_cut" (default) or "mog2".
//
// Subscribes (exact-time pair): /stereo/left/image_rect_color, /stereo/right/image_rect_color
//   (rgb8 / bgr8 / rgba8 / bgra8; any other encoding is refused with a throttled error), and
//   /stereo/left/camera_info for its stamps only (they sharpen the frame period estimate when
//   image pairs are dropped).
// Background (§3.1): the pairs stamped within the first `background_frames` frames of the
// sequence (background_period.h: by header stamp, so pairs dropped in live mode are not
// replaced by foreground pairs) train the models and get all-zero masks. The model is built when
// `background_frames` of them arrived, or at the first later pair from those received (warned
// once when fewer). The pairs are kept (for live parameter changes) and saved under
// `background_cache_dir` with a record on the parameter server (background_record.h): a
// respawned node whose first pair is past the background restores the model from them.
// Live parameters: dynamic_reconfigure (config/Segmentation.cfg), applied from the next pair by
// rebuilding both segmenters from the kept background pairs; refused values are logged and the
// previous ones stay.
// Publishes, stamped as the input pair, for every pair:
//   /fiv/left/mask, /fiv/right/mask   mono8, 255 = foreground
//   /fiv/stats                        StageStats ("segmentation")
#include "fluid_in_video/segmentation/segmenter.h"
#include "fluid_in_video/common/background_period.h"
#include "nodes/background_record.h"
#include "fiv_ros/stage_reporter.h"

#include <cv_bridge/cv_bridge.h>
#include <dynamic_reconfigure/server.h>
#include <fluid_in_video/SegmentationConfig.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <chrono>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

namespace fluid_in_video {

namespace enc = sensor_msgs::image_encodings;

struct SegmentationNodeParams {
  std::string backend = "background_cut";  // background_cut | mog2
  int queue_size = 10;                     // synchroniser queue (pairs)
  bool approximate_sync = false;           // exact stamps by default (a pair has identical stamps)
  fiv::BackgroundPeriodParams background;  // background_frames, frame_period, background_duration
  bool restore_background = true;          // respawned mid-sequence: restore the saved background
  std::string background_cache_dir;        // "" = $ROS_HOME/fluid_in_video
  fiv::segmentation::BackgroundCutParams bc;
  fiv::segmentation::Mog2Params mog2;
  std::string validate() const {
    if (backend != "background_cut" && backend != "mog2") return "backend must be background_cut or mog2";
    if (queue_size < 1) return "queue_size must be >= 1";
    std::string e = background.validate();
    if (!e.empty()) return e;
    e = bc.validate();
    if (!e.empty()) return e;
    return mog2.validate();
  }
};

// The only place that reads this stage's parameters (defaults = the structs' defaults).
SegmentationNodeParams loadSegmentationParams(const ros::NodeHandle& pnh) {
  SegmentationNodeParams p;
  pnh.param("backend", p.backend, p.backend);
  pnh.param("background_frames", p.background.frames, p.background.frames);
  pnh.param("frame_period", p.background.frame_period, p.background.frame_period);
  pnh.param("background_duration", p.background.duration, p.background.duration);
  pnh.param("restore_background", p.restore_background, p.restore_background);
  pnh.param("background_cache_dir", p.background_cache_dir, p.background_cache_dir);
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

// Live parameters <-> node parameters (config/Segmentation.cfg).
void toConfig(const SegmentationNodeParams& p, SegmentationConfig* c) {
  c->bc_mix_alpha = p.bc.mix_alpha;
  c->bc_lambda = p.bc.lambda;
  c->bc_attenuation_k = p.bc.attenuation_k;
  c->bc_attenuation_sigma_z = p.bc.attenuation_sigma_z;
  c->bc_fg_uniform_weight = p.bc.fg_uniform_weight;
  c->bc_fg_components = p.bc.fg_components;
  c->bc_fg_min_pixels = p.bc.fg_min_pixels;
  c->bc_gmm_components = p.bc.background.gmm_components;
  c->bc_min_sigma = p.bc.background.min_sigma;
  c->bc_min_blob_area = p.bc.min_blob_area;
  c->mog2_history = p.mog2.history;
  c->mog2_var_threshold = p.mog2.var_threshold;
  c->mog2_learning_rate = p.mog2.learning_rate;
  c->mog2_open_size = p.mog2.open_size;
  c->mog2_min_blob_area = p.mog2.min_blob_area;
}

SegmentationNodeParams fromConfig(SegmentationNodeParams p, const SegmentationConfig& c) {
  p.bc.mix_alpha = c.bc_mix_alpha;
  p.bc.lambda = c.bc_lambda;
  p.bc.attenuation_k = c.bc_attenuation_k;
  p.bc.attenuation_sigma_z = c.bc_attenuation_sigma_z;
  p.bc.fg_uniform_weight = c.bc_fg_uniform_weight;
  p.bc.fg_components = c.bc_fg_components;
  p.bc.fg_min_pixels = c.bc_fg_min_pixels;
  p.bc.background.gmm_components = c.bc_gmm_components;
  p.bc.background.min_sigma = c.bc_min_sigma;
  p.bc.min_blob_area = c.bc_min_blob_area;
  p.mog2.history = c.mog2_history;
  p.mog2.var_threshold = c.mog2_var_threshold;
  p.mog2.learning_rate = c.mog2_learning_rate;
  p.mog2.open_size = c.mog2_open_size;
  p.mog2.min_blob_area = c.mog2_min_blob_area;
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
    period_ = fiv::BackgroundPeriod(params_.background);
    record_ = fiv::readBackgroundRecord(pnh);
    reporter_.init(nh, "segmentation");
    reconfigure_ = std::make_unique<dynamic_reconfigure::Server<SegmentationConfig>>(reconfigure_mutex_, pnh);
    SegmentationConfig cfg;
    toConfig(params_, &cfg);
    reconfigure_->updateConfig(cfg);
    reconfigure_->setCallback([this](SegmentationConfig& c, uint32_t) { onReconfigure(c); });
    pub_left_ = nh.advertise<Image>("/fiv/left/mask", 5);
    pub_right_ = nh.advertise<Image>("/fiv/right/mask", 5);
    sub_info_ = nh.subscribe("/stereo/left/camera_info", 100, &SegmentationNodelet::onCameraInfo, this);
    sub_left_.subscribe(nh, "/stereo/left/image_rect_color", params_.queue_size);
    sub_right_.subscribe(nh, "/stereo/right/image_rect_color", params_.queue_size);
    if (params_.approximate_sync) {
      approx_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(ApproxPolicy(params_.queue_size), sub_left_, sub_right_);
      approx_->registerCallback(&SegmentationNodelet::callback, this);
    } else {
      exact_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(params_.queue_size), sub_left_, sub_right_);
      exact_->registerCallback(&SegmentationNodelet::callback, this);
    }
    NODELET_INFO("segmentation: backend %s, %d background frames%s", params_.backend.c_str(), params_.background.frames,
                 record_.valid ? " (a background record of an earlier run exists)" : "");
  }

  void onCameraInfo(const sensor_msgs::CameraInfoConstPtr& m) {
    camera_stamps_.push(m->header.stamp.toSec());
  }

  // Live change: validated now (refused values are put back), applied at the next pair.
  void onReconfigure(SegmentationConfig& c) {
    std::lock_guard<std::mutex> lock(mutex_);
    const SegmentationNodeParams p = fromConfig(params_, c);
    const std::string e = p.validate();
    if (!e.empty()) {
      NODELET_ERROR("segmentation: reconfigure rejected: %s; keeping the previous values", e.c_str());
      toConfig(params_, &c);
      return;
    }
    params_ = p;
    if (left_) rebuild_ = true;  // the model exists: rebuild it with the new values at the next pair
  }

  void publish(const cv::Mat1b& left, const cv::Mat1b& right, const std_msgs::Header& hl, const std_msgs::Header& hr) {
    pub_left_.publish(cv_bridge::CvImage(hl, enc::MONO8, left).toImageMsg());
    pub_right_.publish(cv_bridge::CvImage(hr, enc::MONO8, right).toImageMsg());
  }

  // Both segmenters from the kept background pairs with the current parameters. False with the
  // reason (the previous segmenters, if any, stay).
  bool buildModels(std::string* err) {
    auto l = fiv::segmentation::makeSegmenter(params_.backend, params_.bc, params_.mog2);
    auto r = fiv::segmentation::makeSegmenter(params_.backend, params_.bc, params_.mog2);
    for (std::size_t i = 0; i < bg_left_.size(); ++i)
      if (!l->addBackgroundFrame(bg_left_[i], err) || !r->addBackgroundFrame(bg_right_[i], err)) return false;
    if (!l->finishBackground(err) || !r->finishBackground(err)) return false;
    left_ = std::move(l);
    right_ = std::move(r);
    return true;
  }

  // Saves the background pairs and the record (for a respawned node). Failure only warns.
  void saveBackground() {
    std::string err;
    const std::string prefix = fiv::backgroundCachePrefix(params_.background_cache_dir, getName(), &err);
    bool ok = !prefix.empty();
    for (std::size_t i = 0; ok && i < bg_left_.size(); ++i)
      ok = cv::imwrite(prefix + "_bg_left_" + std::to_string(i) + ".png", bg_left_[i]) &&
           cv::imwrite(prefix + "_bg_right_" + std::to_string(i) + ".png", bg_right_[i]);
    if (!ok) {
      NODELET_WARN("segmentation: background pairs not saved (%s): a respawned node could not restore them",
                   err.empty() ? ("writing " + prefix + "_bg_*.png failed").c_str() : err.c_str());
      return;
    }
    record_.valid = true;
    record_.start = period_.start();
    record_.end = last_background_stamp_;
    record_.count = static_cast<int>(bg_left_.size());
    record_.path = prefix;
    fiv::writeBackgroundRecord(getPrivateNodeHandle(), record_);
  }

  bool restoreBackground(std::string* err) {
    bg_left_.clear();
    bg_right_.clear();
    for (int i = 0; i < record_.count; ++i) {
      const cv::Mat l = cv::imread(record_.path + "_bg_left_" + std::to_string(i) + ".png", cv::IMREAD_COLOR);
      const cv::Mat r = cv::imread(record_.path + "_bg_right_" + std::to_string(i) + ".png", cv::IMREAD_COLOR);
      if (l.empty() || r.empty()) {
        *err = "cannot read " + record_.path + "_bg_*_" + std::to_string(i) + ".png";
        return false;
      }
      bg_left_.push_back(l);
      bg_right_.push_back(r);
    }
    return buildModels(err);
  }

  // Ends the background period: the model from the pairs received in it.
  void finishBackground(const ros::Time& stamp) {
    period_.close();
    std::string err;
    if (period_.received() == 0) {
      NODELET_ERROR("segmentation: the first pair (%.3f) is past the background period (from %.3f, camera_info "
                    "stamps): no empty-scene pair was received and none is learned from foreground; no masks (a "
                    "respawned node restores a saved background, see docs/segmentation.md)", stamp.toSec(),
                    period_.start());
      return;
    }
    if (period_.received() < params_.background.frames)
      NODELET_WARN("segmentation: only %d of %d background pairs received (the others were dropped); the model uses "
                   "those %d", period_.received(), params_.background.frames, period_.received());
    if (!buildModels(&err)) {
      NODELET_ERROR("segmentation: background model failed at %.3f: %s; no masks until the sequence restarts",
                    stamp.toSec(), err.c_str());
      return;
    }
    NODELET_INFO("segmentation: background model ready from %zu pairs (%.3f..%.3f s)", bg_left_.size(),
                 period_.start(), last_background_stamp_);
    saveBackground();
  }

  void callback(const sensor_msgs::ImageConstPtr& lmsg, const sensor_msgs::ImageConstPtr& rmsg) {
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    const ros::Time stamp = lmsg->header.stamp;
    std::string err;
    camera_stamps_.drainInto(&period_);
    period_.observe(stamp.toSec());  // a stamp of the sequence, even when the pair is refused below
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
    const double t = stamp.toSec();
    // A node (re)started mid-sequence: restore the background saved by its previous instance.
    if (!period_.started() && record_.valid && t > record_.end + 1e-6) {
      period_.classify(t);
      period_.close();
      if (!params_.restore_background) {
        NODELET_ERROR("segmentation: first pair at %.3f is after the background period (%.3f..%.3f) of the record and "
                      "restore_background is false: no model, no masks", t, record_.start, record_.end);
      } else if (!restoreBackground(&err)) {
        NODELET_ERROR("segmentation: first pair at %.3f is after the background period (%.3f..%.3f) but the saved "
                      "background cannot be restored: %s; no masks (a model learned now would be foreground)",
                      t, record_.start, record_.end, err.c_str());
      } else {
        NODELET_WARN("segmentation: started mid-sequence (first pair at %.3f, background %.3f..%.3f): background "
                     "model restored from %d saved pairs", t, record_.start, record_.end, record_.count);
      }
    }
    if (!period_.closed()) {
      if (!bg_left_.empty() && bg_left_.front().size() != l.size()) {  // before classify: not counted
        NODELET_ERROR_THROTTLE(10, "segmentation: pair at %.3f is %dx%d, the first background pair was %dx%d; pair dropped",
                               t, l.cols, l.rows, bg_left_.front().cols, bg_left_.front().rows);
        reporter_.dropped(stamp);
        return;
      }
      if (period_.classify(t) == fiv::BackgroundPeriod::Decision::kBackground) {
        bg_left_.push_back(l.clone());
        bg_right_.push_back(r.clone());
        last_background_stamp_ = t;
        if (period_.complete()) finishBackground(stamp);
        const cv::Mat1b empty(l.size(), static_cast<uchar>(0));
        publish(empty, empty, lmsg->header, rmsg->header);
        reporter_.done(stamp);
        return;
      }
      finishBackground(stamp);  // the first pair after the period: model from the received ones
    }
    if (rebuild_ && left_) {
      rebuild_ = false;
      const auto t_start = std::chrono::steady_clock::now();
      if (!buildModels(&err))
        NODELET_ERROR("segmentation: new parameters not applied, model rebuild failed: %s", err.c_str());
      else
        NODELET_INFO("segmentation: new parameters applied from the pair at %.3f (models rebuilt from %zu pairs in %.0f ms)",
                     t, bg_left_.size(),
                     std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_start).count());
    }
    if (!left_) {
      NODELET_ERROR_THROTTLE(10, "segmentation: pair at %.3f: no background model (see the error above); pair dropped", t);
      reporter_.dropped(stamp);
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
    const int foreground = cv::countNonZero(rl.mask);
    if (foreground == 0) {
      NODELET_DEBUG_THROTTLE(10, "segmentation: no foreground in the left image at %.3f", stamp.toSec());
    } else if (foreground > 0.9 * rl.mask.total()) {
      // Published as it is (a real close-up can fill the view), but it usually means the
      // background model no longer fits: lighting change, moved camera, wrong background frames.
      NODELET_WARN_THROTTLE(10, "segmentation: %.0f %% of the left image is foreground at %.3f: lighting change, moved "
                            "camera or wrong background frames?", 100.0 * foreground / rl.mask.total(), stamp.toSec());
    }
    publish(rl.mask, rr.mask, lmsg->header, rmsg->header);
    reporter_.done(stamp);
  }

  std::mutex mutex_;  // pairs and live parameters (a multi-threaded manager)
  fiv::CameraStampInbox camera_stamps_;  // camera_info stamps not yet given to the background period
  SegmentationNodeParams params_;
  fiv::BackgroundPeriod period_;
  fiv::BackgroundRecord record_;
  std::vector<cv::Mat> bg_left_, bg_right_;  // the background pairs (rgb8), kept for rebuilds
  double last_background_stamp_ = 0.0;
  std::unique_ptr<fiv::segmentation::Segmenter> left_, right_;
  bool rebuild_ = false;
  fiv::StageReporter reporter_;
  boost::recursive_mutex reconfigure_mutex_;
  std::unique_ptr<dynamic_reconfigure::Server<SegmentationConfig>> reconfigure_;
  ros::Publisher pub_left_, pub_right_;
  ros::Subscriber sub_info_;
  message_filters::Subscriber<Image> sub_left_, sub_right_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_;
};

}  // namespace fluid_in_video

PLUGINLIB_EXPORT_CLASS(fluid_in_video::SegmentationNodelet, nodelet::Nodelet)
