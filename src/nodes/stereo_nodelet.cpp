// fluid_in_video/stereo and fluid_in_video/sgbm_adapter: carry messages to and from the stereo
// stage (fluid_in_video/stereo/stereo_stage.h: graph cut or an external disparity, the background
// period, the background geometry, its save / restore live there).
//
// stereo (method graphcut): subscribes (exact-time) stereo/left/image_rect_color,
//   stereo/right/image_rect_color (rgb8 / bgr8 / rgba8 / bgra8), left/mask (mono8).
// sgbm_adapter (method external): sgbm/disparity (stereo_msgs/DisparityImage of
//   stereo_image_proc/disparity), stereo/left/image_rect_color, left/mask.
// Both: stereo/{left,right}/camera_info (the latest pair; frames before one are dropped).
// Publishes, stamped as the input pair, frame of the left image, for every pair not dropped:
//   visible_mesh  fluid_in_video/Mesh (2.5-D, normals, visible = 1)
//   disparity     stereo_msgs/DisparityImage (left reference), 32FC1, NaN = invalid  } built only
//   depth         32FC1 metres, NaN = invalid                                         } while
//   points        PointCloud2 x y z rgb normal_*                                      } someone
//   markers/stereo  Marker TRIANGLE_LIST (with ~publish_markers)                      } subscribes
//   background/disparity, background/mesh   latched, once the background is known
//   stats         StageStats ("stereo" / "stereo_sgbm")
// Parameters: config/stereo.yaml (+ config/sgbm.yaml under ~sgbm/); live: config/Stereo.cfg.
#include "fiv_ros/camera_info_cache.h"
#include "fiv_ros/conversions.h"
#include "fiv_ros/image_conversions.h"
#include "fiv_ros/node_options.h"
#include "fiv_ros/reconfigure.h"
#include "fiv_ros/ros_params.h"
#include "fiv_ros/stage_front_end.h"
#include "fiv_ros/stereo_messages.h"
#include "fluid_in_video/stereo/stereo_stage.h"
#include "nodes/background_record.h"

#include <cv_bridge/cv_bridge.h>
#include <fluid_in_video/Mesh.h>
#include <fluid_in_video/StereoConfig.h>
#include <message_filters/subscriber.h>
#include <message_filters/sync_policies/approximate_time.h>
#include <message_filters/sync_policies/exact_time.h>
#include <message_filters/synchronizer.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <sensor_msgs/image_encodings.h>
#include <visualization_msgs/Marker.h>

#include <memory>
#include <mutex>

namespace fiv {

class StereoNodelet : public nodelet::Nodelet {
 protected:
  virtual bool external() const { return false; }

 private:
  using Image = sensor_msgs::Image;
  using Disparity = stereo_msgs::DisparityImage;
  using Params = stereo::StereoStageParams;
  using ExactPolicy = message_filters::sync_policies::ExactTime<Image, Image, Image>;
  using ApproxPolicy = message_filters::sync_policies::ApproximateTime<Image, Image, Image>;
  using ExternalPolicy = message_filters::sync_policies::ExactTime<Disparity, Image, Image>;

  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    const std::string name = external() ? "stereo_sgbm" : "stereo";
    Params params;
    StereoNodeOptions options;
    std::string err = loadStageParams(RosParamSource(pnh), &params, &options);
    if (err.empty() && external()) params.method = "external";
    if (err.empty() && params.method == "sgbm") err = "method sgbm runs stereo_image_proc/disparity + sgbm_adapter";
    if (!err.empty()) {
      NODELET_FATAL("%s: invalid parameter: %s; not starting", name.c_str(), err.c_str());
      return;
    }
    stage_ = std::make_unique<stereo::StereoStage>(params);
    std::string why;
    const std::string prefix = backgroundCachePrefix(options.background_cache_dir, getName(), &why);
    if (prefix.empty()) NODELET_WARN("%s: the background will not be saved (%s)", name.c_str(), why.c_str());
    stage_->setBackgroundStore(prefix, readBackgroundRecord(pnh));
    front_.init(nh, pnh, getName(), name);
    live_.start(pnh, params, &mutex_, stage_.get(), &front_);
    pub_mesh_ = nh.advertise<fluid_in_video::Mesh>("visible_mesh", 5);
    pub_disp_ = nh.advertise<Disparity>("disparity", 5);
    pub_depth_ = nh.advertise<Image>("depth", 5);
    pub_points_ = nh.advertise<sensor_msgs::PointCloud2>("points", 5);
    if (options.publish_markers) pub_marker_ = nh.advertise<visualization_msgs::Marker>("markers/stereo", 2);
    pub_bg_disp_ = nh.advertise<Disparity>("background/disparity", 1, true);
    pub_bg_mesh_ = nh.advertise<fluid_in_video::Mesh>("background/mesh", 1, true);
    cameras_.subscribe(nh, [this](double t) { stage_->observeStamp(t); });
    const uint32_t q = static_cast<uint32_t>(options.queue_size);
    sub_left_.subscribe(nh, "stereo/left/image_rect_color", q);
    sub_mask_.subscribe(nh, "left/mask", q);
    if (external()) {
      sub_disp_.subscribe(nh, "sgbm/disparity", q);
      external_ = std::make_shared<message_filters::Synchronizer<ExternalPolicy>>(ExternalPolicy(q), sub_disp_,
                                                                                   sub_left_, sub_mask_);
      external_->registerCallback(&StereoNodelet::externalCallback, this);
    } else {
      sub_right_.subscribe(nh, "stereo/right/image_rect_color", q);
      if (options.approximate_sync) {
        approx_ = std::make_shared<message_filters::Synchronizer<ApproxPolicy>>(ApproxPolicy(q), sub_left_, sub_right_,
                                                                                 sub_mask_);
        approx_->registerCallback(&StereoNodelet::callback, this);
      } else {
        exact_ = std::make_shared<message_filters::Synchronizer<ExactPolicy>>(ExactPolicy(q), sub_left_, sub_right_,
                                                                               sub_mask_);
        exact_->registerCallback(&StereoNodelet::callback, this);
      }
    }
    NODELET_INFO("%s: %s, disparities %d..%d, %d background frames", name.c_str(), params.method.c_str(),
                 params.gc.min_disparity, params.gc.max_disparity, params.background.frames);
  }

  void callback(const sensor_msgs::ImageConstPtr& lmsg, const sensor_msgs::ImageConstPtr& rmsg,
                const sensor_msgs::ImageConstPtr& mmsg) {
    std::lock_guard<std::mutex> lock(mutex_);
    front_.begin();
    stereo::StereoInput in;
    std::string why;
    in.right = imageToRgb(rmsg, &why);
    if (in.right.empty()) return front_.drop(lmsg->header.stamp, "right image " + why);
    run(&in, lmsg, mmsg);
  }

  void externalCallback(const stereo_msgs::DisparityImageConstPtr& dmsg, const sensor_msgs::ImageConstPtr& lmsg,
                        const sensor_msgs::ImageConstPtr& mmsg) {
    std::lock_guard<std::mutex> lock(mutex_);
    front_.begin();
    stereo::StereoInput in;
    const std::string& e = dmsg->image.encoding;
    if (e != sensor_msgs::image_encodings::TYPE_32FC1)
      return front_.drop(lmsg->header.stamp, "disparity encoding '" + e + "' (need 32FC1)");
    in.disparity = cv_bridge::toCvShare(dmsg->image, dmsg)->image;  // dmsg outlives the call
    in.min_disparity = static_cast<int>(dmsg->min_disparity);
    in.max_disparity = static_cast<int>(dmsg->max_disparity);
    run(&in, lmsg, mmsg);
  }

  // Convert, run the stage, publish.
  void run(stereo::StereoInput* in, const sensor_msgs::ImageConstPtr& lmsg, const sensor_msgs::ImageConstPtr& mmsg) {
    const ros::Time stamp = lmsg->header.stamp;
    std::string why;
    if (!cameras_.get(&in->camera, &why)) return front_.drop(stamp, why);
    in->stamp = stamp.toSec();
    in->left = imageToRgb(lmsg, &why);
    if (in->left.empty()) return front_.drop(stamp, "left image " + why);
    in->mask = imageToMask(mmsg, &why);
    if (in->mask.empty()) return front_.drop(stamp, why);
    const stereo::StereoOutput out = stage_->process(*in);
    if (out.record_written) writeBackgroundRecord(getPrivateNodeHandle(), out.record);
    if (out.background_built && out.background) publishBackground(*out.background, lmsg->header);
    if (!front_.report(out, stamp)) return;
    const std_msgs::Header& h = lmsg->header;
    auto mesh = boost::make_shared<fluid_in_video::Mesh>();
    meshToMsg(out.mesh, mesh.get());
    mesh->header = h;
    pub_mesh_.publish(mesh);
    if (pub_disp_.getNumSubscribers() > 0)
      pub_disp_.publish(disparityToMsg(out.disparity, in->camera, out.min_disparity, out.max_disparity, h));
    if (pub_depth_.getNumSubscribers() > 0)
      pub_depth_.publish(cv_bridge::CvImage(h, sensor_msgs::image_encodings::TYPE_32FC1, out.depth).toImageMsg());
    if (pub_points_.getNumSubscribers() > 0) {
      auto cloud = boost::make_shared<sensor_msgs::PointCloud2>();
      meshToPointCloud(out.mesh, in->left, out.vertex_pixels, cloud.get());
      cloud->header = h;
      pub_points_.publish(cloud);
    }
    if (pub_marker_ && pub_marker_.getNumSubscribers() > 0) {
      visualization_msgs::Marker marker;
      meshToMarker(out.mesh, MeshColoring::kUniform, 0.2f, 0.6f, 1.0f, 1.0f, 1.0f, &marker);
      marker.header = h;
      marker.ns = "stereo";
      pub_marker_.publish(marker);
    }
  }

  // Latched, stamped with the first background pair (header: the frame id of the left image).
  void publishBackground(const BackgroundGeometry& g, std_msgs::Header h) {
    h.stamp.fromSec(g.stamp);
    pub_bg_disp_.publish(disparityToMsg(g.disparity, g.camera, g.min_disparity, g.max_disparity, h));
    fluid_in_video::Mesh m;
    meshToMsg(g.mesh, &m);
    m.header = h;
    pub_bg_mesh_.publish(m);
  }

  std::mutex mutex_;  // pairs and live parameters (a multi-threaded manager)
  std::unique_ptr<stereo::StereoStage> stage_;
  StageFrontEnd front_;
  LiveParams<fluid_in_video::StereoConfig, Params> live_;
  CameraInfoCache cameras_;
  ros::Publisher pub_mesh_, pub_disp_, pub_depth_, pub_points_, pub_marker_, pub_bg_disp_, pub_bg_mesh_;
  message_filters::Subscriber<Image> sub_left_, sub_right_, sub_mask_;
  message_filters::Subscriber<Disparity> sub_disp_;
  std::shared_ptr<message_filters::Synchronizer<ExactPolicy>> exact_;
  std::shared_ptr<message_filters::Synchronizer<ApproxPolicy>> approx_;
  std::shared_ptr<message_filters::Synchronizer<ExternalPolicy>> external_;
};

// stereo_image_proc's SGBM disparity through the same stage and outputs.
class SgbmAdapterNodelet : public StereoNodelet {
 protected:
  bool external() const override { return true; }
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::StereoNodelet, nodelet::Nodelet)
PLUGINLIB_EXPORT_CLASS(fiv::SgbmAdapterNodelet, nodelet::Nodelet)
