// fluid_in_video/VideoWriter: writes every image it receives on `image` to a video file (and
// optionally numbered PNGs) with fiv::video::VideoFileWriter, acknowledges each written frame
// on ~written (std_msgs/Header with the image's stamp: the lockstep player's wait_topic), and
// closes the file cleanly when unloaded. Parameters (private):
//   output      (string, "")          video path; empty = <output_dir>/<name>.mp4
//   output_dir  (string, ".")         folder for the default output path (created)
//   name        (string, "video")     file name without extension
//   fps         (double, 15.0)        frames per second of the file
//   codec       (string, "h264")      h264 (ffmpeg libx264 pipe) | mp4v (cv::VideoWriter)
//   crf         (int, 18)             libx264 quality (0 lossless .. 51)
//   png_dir     (string, "")          also write PNG frames there when set
//   fit_other_sizes (bool, true)      a frame of another size than the first is scaled into the
//                                     video (one WARN), false: not written
//   queue_size  (int, 100)            subscriber queue (offline runs use the lockstep player)
#include "fluid_in_video/video/video_file_writer.h"
#include "fiv_ros/stage_reporter.h"

#include <cv_bridge/cv_bridge.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <std_msgs/Header.h>

#include <memory>
#include <mutex>

namespace fiv {

struct VideoWriterNodeParams {
  video::VideoWriterParams writer;
  int queue_size = 100;
};

VideoWriterNodeParams loadVideoWriterParams(const ros::NodeHandle& pnh) {
  VideoWriterNodeParams p;
  std::string output, dir = ".", name = "video";
  pnh.param("output", output, output);
  pnh.param("output_dir", dir, dir);
  pnh.param("name", name, name);
  p.writer.path = output.empty() ? dir + "/" + name + ".mp4" : output;
  pnh.param("fps", p.writer.fps, p.writer.fps);
  pnh.param("codec", p.writer.codec, p.writer.codec);
  pnh.param("crf", p.writer.crf, p.writer.crf);
  pnh.param("png_dir", p.writer.png_dir, p.writer.png_dir);
  pnh.param("fit_other_sizes", p.writer.fit_other_sizes, p.writer.fit_other_sizes);
  pnh.param("queue_size", p.queue_size, p.queue_size);
  return p;
}

class VideoWriterNodelet : public nodelet::Nodelet {
 public:
  ~VideoWriterNodelet() override {
    sub_.shutdown();
    std::lock_guard<std::mutex> lock(mutex_);
    if (!writer_) return;
    if (writer_->frames() == 0) {
      ROS_ERROR("[video_writer] no frame received on %s: %s not written", sub_topic_.c_str(),
                params_.writer.path.c_str());
      std::fprintf(stderr, "[video_writer] no frame received on %s: %s not written\n", sub_topic_.c_str(),
                   params_.writer.path.c_str());
      return;
    }
    std::string error;
    const bool ok = writer_->close(&error);
    // The log may already be down at process exit: print to stderr as well.
    if (ok)
      ROS_INFO("[video_writer] %s: %d frames written (%s)", params_.writer.path.c_str(), writer_->frames(),
               writer_->backend().c_str());
    else
      ROS_ERROR("[video_writer] %s: %d frames, not closed cleanly: %s", params_.writer.path.c_str(), writer_->frames(),
                error.c_str());
    std::fprintf(stderr, "[video_writer] %s: %d frames%s\n", params_.writer.path.c_str(), writer_->frames(),
                 ok ? "" : (" (error: " + error + ")").c_str());
  }

 private:
  void onInit() override {
    ros::NodeHandle& nh = getNodeHandle();
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    params_ = loadVideoWriterParams(pnh);
    const std::string invalid = params_.writer.validate();
    if (!invalid.empty() || params_.queue_size < 1) {
      NODELET_FATAL("video_writer: %s", invalid.empty() ? "queue_size must be >= 1" : invalid.c_str());
      return;
    }
    writer_ = std::make_unique<video::VideoFileWriter>(params_.writer);
    reporter_.init(nh, "video_writer");
    written_pub_ = pnh.advertise<std_msgs::Header>("written", 100);
    sub_ = nh.subscribe("image", static_cast<uint32_t>(params_.queue_size), &VideoWriterNodelet::onImage, this);
    sub_topic_ = sub_.getTopic();
    NODELET_INFO("video_writer: %s <- %s (%s, %.3g fps)", params_.writer.path.c_str(), sub_.getTopic().c_str(),
                 params_.writer.codec.c_str(), params_.writer.fps);
  }

  void onImage(const sensor_msgs::ImageConstPtr& msg) {
    namespace enc = sensor_msgs::image_encodings;
    std::lock_guard<std::mutex> lock(mutex_);
    reporter_.begin();
    cv_bridge::CvImageConstPtr rgb;
    try {
      if (enc::isColor(msg->encoding) || enc::isMono(msg->encoding))
        rgb = cv_bridge::cvtColor(cv_bridge::toCvShare(msg), enc::RGB8);
    } catch (const std::exception& e) {
      rgb.reset();
    }
    if (!rgb || rgb->image.type() != CV_8UC3) {
      NODELET_ERROR_THROTTLE(5.0, "video_writer: cannot write encoding '%s' (need a colour or mono image); frame %.6f "
                                  "dropped", msg->encoding.c_str(), msg->header.stamp.toSec());
      reporter_.dropped(msg->header.stamp);
      return;
    }
    std::string error;
    if (!writer_->write(rgb->image, &error)) {
      NODELET_ERROR_THROTTLE(5.0, "video_writer: frame %.6f not written: %s", msg->header.stamp.toSec(), error.c_str());
      reporter_.dropped(msg->header.stamp);
      return;
    }
    if (writer_->lastWarning() != warned_) {  // each new warning once
      warned_ = writer_->lastWarning();
      NODELET_WARN("video_writer: frame %.6f: %s", msg->header.stamp.toSec(), warned_.c_str());
    }
    std_msgs::Header ack = msg->header;
    written_pub_.publish(ack);
    reporter_.done(msg->header.stamp);
  }

  VideoWriterNodeParams params_;
  std::unique_ptr<video::VideoFileWriter> writer_;
  ros::Subscriber sub_;
  std::string sub_topic_;
  ros::Publisher written_pub_;
  StageReporter reporter_;
  std::mutex mutex_;
  std::string warned_;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::VideoWriterNodelet, nodelet::Nodelet)
