#include "bag_maker.h"

#include "fluid_in_video/video/frame_source.h"

#include <geometry_msgs/TransformStamped.h>
#include <rosbag/bag.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <tf2_msgs/TFMessage.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>

namespace fiv {
namespace bagtools {

namespace {

constexpr double kDefaultFps = 15.0;

sensor_msgs::CameraInfo toCameraInfo(const video::CameraCalibration& c, const std::string& frame_id) {
  sensor_msgs::CameraInfo info;
  info.header.frame_id = frame_id;
  info.width = static_cast<uint32_t>(c.image_size.width);
  info.height = static_cast<uint32_t>(c.image_size.height);
  info.distortion_model = c.distortion_model;
  info.D = c.D;
  if (info.D.empty()) info.D.assign(5, 0.0);
  for (int i = 0; i < 9; ++i) {
    info.K[i] = c.K.val[i];
    info.R[i] = c.R.val[i];
  }
  for (int i = 0; i < 12; ++i) info.P[i] = c.P.val[i];
  return info;
}

geometry_msgs::TransformStamped makeTransform(const std::string& parent, const std::string& child,
                                              const Eigen::Matrix3d& R, const Eigen::Vector3d& t,
                                              const ros::Time& stamp) {
  geometry_msgs::TransformStamped tf;
  tf.header.stamp = stamp;
  tf.header.frame_id = parent;
  tf.child_frame_id = child;
  const Eigen::Quaterniond q(R);
  tf.transform.rotation.x = q.x();
  tf.transform.rotation.y = q.y();
  tf.transform.rotation.z = q.z();
  tf.transform.rotation.w = q.w();
  tf.transform.translation.x = t.x();
  tf.transform.translation.y = t.y();
  tf.transform.translation.z = t.z();
  return tf;
}

// Writes images in the contract encoding (rgb8) or as image_transport-compatible compressed.
class FrameWriter {
 public:
  FrameWriter(rosbag::Bag* bag, const BagOutputOptions& out) : bag_(bag), out_(out) {}

  bool writeImage(const std::string& topic, const cv::Mat& rgb, const std_msgs::Header& header, std::string* error) {
    if (out_.image_compression == "none") {
      sensor_msgs::Image img;
      img.header = header;
      img.height = static_cast<uint32_t>(rgb.rows);
      img.width = static_cast<uint32_t>(rgb.cols);
      img.encoding = "rgb8";
      img.is_bigendian = 0;
      img.step = static_cast<uint32_t>(rgb.cols * 3);
      img.data.resize(img.step * img.height);
      for (int r = 0; r < rgb.rows; ++r) std::copy_n(rgb.ptr<uint8_t>(r), img.step, img.data.data() + r * img.step);
      bag_->write(topic, header.stamp, img);
      return true;
    }
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    sensor_msgs::CompressedImage msg;
    msg.header = header;
    std::vector<int> params;
    const std::string ext = out_.image_compression == "png" ? ".png" : ".jpg";
    if (out_.image_compression == "jpeg") params = {cv::IMWRITE_JPEG_QUALITY, out_.jpeg_quality};
    if (!cv::imencode(ext, bgr, msg.data, params)) {
      *error = "cannot encode a frame as " + out_.image_compression;
      return false;
    }
    msg.format = "rgb8; " + out_.image_compression + " compressed bgr8";
    bag_->write(topic + "/compressed", header.stamp, msg);
    return true;
  }

  void writeTfStatic(const std::vector<geometry_msgs::TransformStamped>& transforms, const ros::Time& stamp) {
    tf2_msgs::TFMessage msg;
    msg.transforms = transforms;
    auto header = boost::make_shared<ros::M_string>();
    (*header)["type"] = ros::message_traits::datatype(msg);
    (*header)["md5sum"] = ros::message_traits::md5sum(msg);
    (*header)["message_definition"] = ros::message_traits::definition(msg);
    (*header)["callerid"] = "/fiv_make_bag";
    (*header)["latching"] = "1";
    bag_->write("/tf_static", stamp, msg, header);
  }

 private:
  rosbag::Bag* bag_;
  const BagOutputOptions& out_;
};

bool openSource(const std::string& path, const std::string& what, video::FrameSource* src, std::string* error) {
  if (!src->open(path, error)) {
    *error = what + ": " + *error;
    return false;
  }
  return true;
}

std::string sizeText(const cv::Size& s) { return std::to_string(s.width) + "x" + std::to_string(s.height); }

bool openBag(const BagOutputOptions& out, rosbag::Bag* bag, std::string* error) {
  try {
    std::error_code ec;
    const auto parent = std::filesystem::path(out.output).parent_path();
    if (!parent.empty()) std::filesystem::create_directories(parent, ec);
    bag->open(out.output, rosbag::bagmode::Write);
    if (out.bag_compression == "lz4") bag->setCompression(rosbag::compression::LZ4);
    if (out.bag_compression == "bz2") bag->setCompression(rosbag::compression::BZ2);
  } catch (const rosbag::BagException& e) {
    *error = "cannot write bag " + out.output + ": " + e.what();
    return false;
  }
  return true;
}

void discardBag(rosbag::Bag* bag, const std::string& path) {
  bag->close();
  std::error_code ec;
  std::filesystem::remove(path, ec);
}

double chooseFps(const BagOutputOptions& out, const video::FrameSource& src) {
  if (out.fps > 0.0) return out.fps;
  if (src.fps() > 0.0) return src.fps();
  return kDefaultFps;
}

}  // namespace

std::string BagOutputOptions::validate() const {
  if (output.empty()) return "no output bag given (--output)";
  if (fps < 0.0 || fps > 1000.0) return "fps must be in [0, 1000] (0 = from the video)";
  if (!(start_time > 0.0)) return "start_time must be > 0 s (ROS time 0 means unset)";
  if (max_frames < 0) return "max_frames must be >= 0";
  if (image_compression != "none" && image_compression != "png" && image_compression != "jpeg")
    return "image compression must be none, png or jpeg";
  if (jpeg_quality < 1 || jpeg_quality > 100) return "jpeg_quality must be in [1, 100]";
  if (bag_compression != "none" && bag_compression != "lz4" && bag_compression != "bz2")
    return "bag compression must be none, lz4 or bz2";
  return "";
}

std::string StereoBagOptions::validate() const {
  const std::string o = out.validate();
  if (!o.empty()) return o;
  if (left.empty() || right.empty()) return "both --left and --right are needed";
  if (left_background.empty() != right_background.empty())
    return "give both --left_background and --right_background, or neither";
  const bool ros_yaml = !left_info.empty() || !right_info.empty();
  if (uncalibrated) {
    if (ros_yaml || !stereo_calibration.empty()) return "--uncalibrated takes no calibration file";
    if (uncalibrated_frames < 1) return "uncalibrated_frames must be >= 1";
    const std::string u = uncal.validate();
    return u.empty() ? "" : "--uncalibrated: " + u;
  }
  if (ros_yaml && !stereo_calibration.empty())
    return "give either --left_info/--right_info or --stereo_calibration, not both";
  if (ros_yaml && (left_info.empty() || right_info.empty())) return "both --left_info and --right_info are needed";
  if (!ros_yaml && stereo_calibration.empty())
    return "a calibration is needed: --left_info + --right_info, or --stereo_calibration";
  if (!(std::abs(camera_pitch_deg) < 90.0)) return "camera_pitch_deg must be in (-90, 90)";
  return rectify.validate();
}

std::string MulticamBagOptions::validate() const {
  const std::string o = out.validate();
  if (!o.empty()) return o;
  if (cameras.empty()) return "no camera given (--camera video,config.xml[,background] or --root)";
  if (!(translation_scale > 0.0)) return "translation_scale must be > 0";
  if (world_up != "auto" && world_up != "+z" && world_up != "-z") return "world_up must be auto, +z or -z";
  const bool bg = !cameras.front().background.empty();
  for (const auto& c : cameras) {
    if (c.video.empty() || c.config.empty()) return "every camera needs a video and a config";
    if (!c.background.empty() == bg) continue;
    return "give a background clip for every camera or for none";
  }
  return "";
}

bool makeStereoBag(const StereoBagOptions& o, BagSummary* summary, std::string* error) {
  *summary = BagSummary();
  const std::string v = o.validate();
  if (!v.empty()) {
    *error = v;
    return false;
  }
  video::FrameSource left, right, left_bg, right_bg;
  if (!openSource(o.left, "left", &left, error) || !openSource(o.right, "right", &right, error)) return false;
  const bool has_bg = !o.left_background.empty();
  if (has_bg && (!openSource(o.left_background, "left background", &left_bg, error) ||
                 !openSource(o.right_background, "right background", &right_bg, error)))
    return false;
  if (left.count() != right.count()) {
    *error = "mismatched frame counts: left " + std::to_string(left.count()) + ", right " +
             std::to_string(right.count());
    return false;
  }
  if (has_bg && left_bg.count() != right_bg.count()) {
    *error = "mismatched background frame counts: left " + std::to_string(left_bg.count()) + ", right " +
             std::to_string(right_bg.count());
    return false;
  }
  const cv::Size size = left.size();
  for (const video::FrameSource* s : {&right, &left_bg, &right_bg}) {
    if (s->count() == 0) continue;  // background not given
    if (s->size() != size) {
      *error = "mismatched image sizes: " + o.left + " is " + sizeText(size) + ", " + s->path() + " is " +
               sizeText(s->size());
      return false;
    }
  }

  // Calibration -> rectified camera_info pair.
  video::CameraCalibration lc, rc;
  double baseline = 0.0;
  const bool uncal = o.uncalibrated;
  video::UncalibratedRectification ur;
  if (uncal) {
    // The empty scene: the background clips, else the first pairs of the main clips.
    video::FrameSource bl, br;
    const std::string lp = has_bg ? o.left_background : o.left, rp = has_bg ? o.right_background : o.right;
    if (!openSource(lp, "left", &bl, error) || !openSource(rp, "right", &br, error)) return false;
    const int n = has_bg ? bl.count() : std::min(o.uncalibrated_frames, bl.count());
    std::vector<cv::Mat> lf, rf;
    for (int i = 0; i < n; ++i) {
      cv::Mat a, b;
      if (!bl.next(&a, error) || !br.next(&b, error)) return false;
      lf.push_back(a);
      rf.push_back(b);
    }
    if (!video::estimateUncalibratedRectification(lf, rf, o.uncal, &ur, error)) {
      *error = "--uncalibrated: " + *error;
      return false;
    }
    for (video::CameraCalibration* c : {&lc, &rc}) {
      c->image_size = size;
      c->K = cv::Matx33d(ur.focal, 0, 0.5 * (size.width - 1), 0, ur.focal, 0.5 * (size.height - 1), 0, 0, 1);
      c->D.assign(5, 0.0);
      c->R = cv::Matx33d::eye();
      for (int r = 0; r < 3; ++r)
        for (int k = 0; k < 3; ++k) c->P(r, k) = c->K(r, k);
    }
    rc.P(0, 3) = -ur.focal * ur.baseline;
    baseline = ur.baseline;
    summary->uncalibrated = ur;
    char note[320];
    std::snprintf(note, sizeof(note),
                  "uncalibrated: depth is approximate (focal %.1f px from --hfov_deg %.1f, principal point at the "
                  "centre, no lens distortion, scale from --baseline %.3f m); F from %d inliers of %d matches on %d "
                  "background pairs, rectified rows differ by %.2f px rms",
                  ur.focal, o.uncal.hfov_deg, ur.baseline, ur.inliers, ur.matches, n, ur.vertical_rms);
    summary->warnings.push_back(note);
  } else if (!o.stereo_calibration.empty()) {
    video::StereoCalibration stereo;
    if (!video::readOpenCvStereoCalibration(o.stereo_calibration, o.rectify, &stereo, error)) return false;
    lc = stereo.left;
    rc = stereo.right;
    baseline = stereo.baseline;
  } else {
    if (!video::readRosCameraYaml(o.left_info, &lc, error) || !video::readRosCameraYaml(o.right_info, &rc, error))
      return false;
    if (!(rc.P(0, 3) < 0.0)) {
      *error = "right camera_info P[3] must be -fx*baseline (negative) in " + o.right_info;
      return false;
    }
    baseline = -rc.P(0, 3) / rc.P(0, 0);
  }
  if (lc.image_size != size || rc.image_size != size) {
    *error = "calibration image size (" + sizeText(lc.image_size) + ", " + sizeText(rc.image_size) +
             ") does not match the images (" + sizeText(size) + ")";
    return false;
  }

  rosbag::Bag bag;
  if (!openBag(o.out, &bag, error)) return false;
  FrameWriter writer(&bag, o.out);
  const double fps = chooseFps(o.out, left);
  const int main_frames = o.out.max_frames > 0 ? std::min(o.out.max_frames, left.count()) : left.count();
  const int bg_frames = has_bg ? left_bg.count() : 0;
  const ros::Time t0(o.out.start_time);

  // fiv_world: z up, origin on the floor below the left camera; the camera looks along +y,
  // pitched down by camera_pitch_deg.
  const double th = o.camera_pitch_deg * M_PI / 180.0;
  Eigen::Matrix3d R_wc;
  R_wc.col(0) = Eigen::Vector3d(1, 0, 0);
  R_wc.col(1) = Eigen::Vector3d(0, -std::sin(th), -std::cos(th));
  R_wc.col(2) = Eigen::Vector3d(0, std::cos(th), -std::sin(th));
  writer.writeTfStatic({makeTransform("fiv_world", "stereo_left_optical", R_wc, Eigen::Vector3d(0, 0, o.camera_height), t0),
                        makeTransform("stereo_left_optical", "stereo_right_optical", Eigen::Matrix3d::Identity(),
                                      Eigen::Vector3d(baseline, 0, 0), t0)},
                       t0);

  sensor_msgs::CameraInfo li = toCameraInfo(lc, "stereo_left_optical");
  sensor_msgs::CameraInfo ri = toCameraInfo(rc, "stereo_right_optical");
  cv::Mat l, r;
  int index = 0;
  for (int i = 0; i < bg_frames + main_frames; ++i) {
    video::FrameSource& ls = i < bg_frames ? left_bg : left;
    video::FrameSource& rs = i < bg_frames ? right_bg : right;
    if (!ls.next(&l, error) || !rs.next(&r, error)) {
      if (error->empty()) *error = "a source ended early";
      discardBag(&bag, o.out.output);
      return false;
    }
    std_msgs::Header h;
    h.seq = static_cast<uint32_t>(index);
    h.stamp = t0 + ros::Duration(index / fps);
    h.frame_id = "stereo_left_optical";
    if (uncal) {  // the bag holds the rectified pair (camera_info: R = I, no distortion)
      l = video::rectifyUncalibrated(l, ur.H_left);
      r = video::rectifyUncalibrated(r, ur.H_right);
    }
    li.header.stamp = ri.header.stamp = h.stamp;
    li.header.seq = ri.header.seq = h.seq;
    if (!writer.writeImage("/stereo/left/image_raw", l, h, error)) {
      discardBag(&bag, o.out.output);
      return false;
    }
    bag.write("/stereo/left/camera_info", h.stamp, li);
    h.frame_id = "stereo_right_optical";
    if (!writer.writeImage("/stereo/right/image_raw", r, h, error)) {
      discardBag(&bag, o.out.output);
      return false;
    }
    bag.write("/stereo/right/camera_info", h.stamp, ri);
    ++index;
  }
  bag.close();
  summary->frames = index;
  summary->background_frames = bg_frames;
  summary->size = size;
  summary->fps = fps;
  summary->baseline = baseline;
  return true;
}

bool makeMulticamBag(const MulticamBagOptions& o, BagSummary* summary, std::string* error) {
  *summary = BagSummary();
  const std::string v = o.validate();
  if (!v.empty()) {
    *error = v;
    return false;
  }
  const size_t n = o.cameras.size();
  std::vector<video::FrameSource> videos(n), backgrounds(n);
  std::vector<video::MulticamCamera> cams(n);
  std::vector<std::string> names(n);
  const bool has_bg = !o.cameras.front().background.empty();
  for (size_t i = 0; i < n; ++i) {
    const auto& c = o.cameras[i];
    names[i] = c.name.empty() ? "cam" + std::to_string(i + 1) : c.name;
    if (!openSource(c.video, names[i] + " video", &videos[i], error)) return false;
    if (has_bg && !openSource(c.background, names[i] + " background", &backgrounds[i], error)) return false;
    if (has_bg && backgrounds[i].size() != videos[i].size()) {
      *error = names[i] + ": background is " + sizeText(backgrounds[i].size()) + ", video is " +
               sizeText(videos[i].size());
      return false;
    }
    if (!video::readMulticamConfig(c.config, o.translation_scale, &cams[i], error)) return false;
    cams[i].intrinsics.image_size = videos[i].size();
    cams[i].intrinsics.camera_name = names[i];
  }
  int video_frames = videos[0].count(), bg_frames = has_bg ? backgrounds[0].count() : 0;
  std::string counts;
  bool mismatch = false;
  for (size_t i = 0; i < n; ++i) {
    counts += (i ? ", " : "") + names[i] + " " + std::to_string(videos[i].count()) +
              (has_bg ? "+" + std::to_string(backgrounds[i].count()) + " background" : "");
    mismatch |= videos[i].count() != videos[0].count() || (has_bg && backgrounds[i].count() != backgrounds[0].count());
    video_frames = std::min(video_frames, videos[i].count());
    if (has_bg) bg_frames = std::min(bg_frames, backgrounds[i].count());
  }
  if (mismatch && !o.truncate) {
    *error = "mismatched frame counts (" + counts + "); pass --truncate to cut to the shortest";
    return false;
  }
  if (mismatch)
    summary->warnings.push_back("frame counts differ (" + counts + "): cut to " + std::to_string(video_frames) +
                                (has_bg ? "+" + std::to_string(bg_frames) + " background" : ""));
  if (o.out.max_frames > 0) video_frames = std::min(video_frames, o.out.max_frames);

  // World orientation: fiv_world must have z up.
  cv::Vec3d mean(0, 0, 0);
  for (const auto& c : cams) mean += c.centre() * (1.0 / n);
  double up = 1.0;
  if (o.world_up == "-z" || (o.world_up == "auto" && mean[2] < 0.0)) up = -1.0;
  // x_fiv = F x_calib with F = diag(1, up, up) (a rotation: 180 degrees about x when up = -1).
  const Eigen::Matrix3d F = Eigen::Vector3d(1, up, up).asDiagonal();

  rosbag::Bag bag;
  if (!openBag(o.out, &bag, error)) return false;
  FrameWriter writer(&bag, o.out);
  const double fps = chooseFps(o.out, videos[0]);
  const ros::Time t0(o.out.start_time);
  std::vector<geometry_msgs::TransformStamped> tfs;
  std::vector<sensor_msgs::CameraInfo> infos(n);
  for (size_t i = 0; i < n; ++i) {
    Eigen::Matrix3d R_cw;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c < 3; ++c) R_cw(r, c) = cams[i].R_cw(r, c);
    const cv::Vec3d ctr = cams[i].centre();
    const Eigen::Vector3d centre = F * Eigen::Vector3d(ctr[0], ctr[1], ctr[2]);
    tfs.push_back(makeTransform("fiv_world", names[i] + "_optical", F * R_cw.transpose(), centre, t0));
    summary->camera_centres.emplace_back(centre.x(), centre.y(), centre.z());
    infos[i] = toCameraInfo(cams[i].intrinsics, names[i] + "_optical");
  }
  writer.writeTfStatic(tfs, t0);
  cv::Mat img;
  int index = 0;
  for (int f = 0; f < bg_frames + video_frames; ++f) {
    const ros::Time stamp = t0 + ros::Duration(index / fps);
    for (size_t i = 0; i < n; ++i) {
      video::FrameSource& src = f < bg_frames ? backgrounds[i] : videos[i];
      if (!src.next(&img, error)) {
        if (error->empty()) *error = names[i] + ": source ended early";
        discardBag(&bag, o.out.output);
        return false;
      }
      std_msgs::Header h;
      h.seq = static_cast<uint32_t>(index);
      h.stamp = stamp;
      h.frame_id = names[i] + "_optical";
      if (!writer.writeImage("/" + names[i] + "/image_raw", img, h, error)) {
        discardBag(&bag, o.out.output);
        return false;
      }
      infos[i].header = h;
      bag.write("/" + names[i] + "/camera_info", stamp, infos[i]);
    }
    ++index;
  }
  bag.close();
  summary->frames = index;
  summary->background_frames = bg_frames;
  summary->size = videos[0].size();
  summary->fps = fps;
  return true;
}

}  // namespace bagtools
}  // namespace fiv
