// fluid_in_video/segmentation: carries messages to and from the segmentation stage
// (fluid_in_video/segmentation/segmentation_stage.h: the background period, the failure policy
// and the save / restore of the background live there).
//
// Subscribes (exact-time pair, or approximate with ~approximate_sync):
//   stereo/left/image_rect_color, stereo/right/image_rect_color (rgb8 / bgr8 / rgba8 / bgra8),
//   stereo/left/camera_info (its stamps only: they sharpen the frame period when pairs drop).
// Publishes, stamped as the input pair, for every pair the stage does not drop:
//   left/mask, right/mask   mono8, 255 = foreground (all zero on background pairs)
//   stats                       StageStats ("segmentation")
// Parameters: config/segmentation.yaml (the stage's keys and SegmentationNodeOptions); live:
// dynamic_reconfigure (config/Segmentation.cfg), applied from the next pair. The saved
// background's record is on the parameter server (~background_record/*, background_record.h).
#include "fiv_ros/image_conversions.h"
#include "fiv_ros/node_options.h"
#include "fiv_ros/reconfigure.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_front_end.h"
#include "fluid_in_video/segmentation/segmentation_stage.h"
#include "nodes/background_record.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/SegmentationConfig.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>

#include <memory>
#include <mutex>

namespace fiv {

class SegmentationNodelet : public nodelet::Nodelet {
  using Image = sensor_msgs::Image;
  using Params = segmentation::SegmentationStageParams;
  using ExactPolicy = message_filters::sync_policies::ExactTime<Image, Image>;
  using ApproxPolicy = message_filters::sync_policies::ApproximateTime<Image, Image>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    Params params;
    SegmentationNodeOptions options;
    if (!(stage_ = makeStage<segmentation::SegmentationStage>(pnh, getName(), "segmentation", &params, &options))) return;
    const BackgroundRecord record = readBackgroundRecord(pnh);
    std::string why;
    const std::string prefix = backgroundCachePrefix(options.background_cache_dir, getName(), &why);
    if (prefix.empty()) NODELET_WARN("segmentation: the background will not be saved (%s)", why.c_str());
    stage_->setBackgroundStore(prefix, record);
    front_.init(nh, pnh, getName(), "segmentation");
    live_.start(pnh, params, &mutex_, stage_.get(), &front_);
    pub_left_ = nh.advertise<Image>("left/mask", 5);
    pub_right_ = nh.advertise<Image>("right/mask", 5);
    sub_info_ = nh.subscribe<sensor_msgs::CameraInfo>(
        "stereo/left/camera_info", 100,
        [this](const sensor_msgs::CameraInfoConstPtr& m) { stage_->observeStamp(m->header.stamp.toSec()); });
    const uint32_t q = static_cast<uint32_t>(options.queue_size);
    sub_left_.subscribe(nh, "stereo/left/image_rect_color", q);
    sub_right_.subscribe(nh, "stereo/right/image_rect_color", q);
    if (options.approximate_sync) {
      approx_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(ApproxPolicy(q), sub_left_, sub_right_);
      approx_->registerCallback(&SegmentationNodelet::callback, this);
    } else {
      exact_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(q), sub_left_, sub_right_);
      exact_->registerCallback(&SegmentationNodelet::callback, this);
    }
    NODELET_INFO("segmentation: backend %s, %d background frames%s", params.backend.c_str(), params.background.frames,
                 record.valid ? " (a background record of an earlier run exists)" : "");
  }

  void callback(const sensor_msgs::ImageConstPtr& lmsg, const sensor_msgs::ImageConstPtr& rmsg) {
    std::lock_guard<std::mutex> lock(mutex_);
    front_.begin();
    const ros::Time stamp = lmsg->header.stamp;
    std::string why;
    segmentation::SegmentationInput in;
    in.stamp = stamp.toSec();
    in.left = imageToRgb(lmsg, &why);
    if (!in.left.empty()) in.right = imageToRgb(rmsg, &why);
    if (in.right.empty()) {
      stage_->observeStamp(in.stamp);  // a stamp of the sequence, even when the pair is refused
      return front_.drop(stamp, (in.left.empty() ? "left image: " : "right image: ") + why);
    }
    const segmentation::SegmentationOutput out = stage_->process(in);
    if (out.record_written) writeBackgroundRecord(getPrivateNodeHandle(), out.record);
    if (!front_.report(out, stamp)) return;
    namespace enc = sensor_msgs::image_encodings;
    pub_left_.publish(cv_bridge::CvImage(lmsg->header, enc::MONO8, out.left_mask).toImageMsg());
    pub_right_.publish(cv_bridge::CvImage(rmsg->header, enc::MONO8, out.right_mask).toImageMsg());
  }

  std::mutex mutex_;  // pairs and live parameters (a multi-threaded manager)
  std::unique_ptr<segmentation::SegmentationStage> stage_;
  StageFrontEnd front_;
  LiveParams<fluid_in_video::SegmentationConfig, Params> live_;
  ros::Publisher pub_left_, pub_right_;
  ros::Subscriber sub_info_;
  message_filters::Subscriber<Image> sub_left_, sub_right_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::SegmentationNodelet, nodelet::Nodelet)
