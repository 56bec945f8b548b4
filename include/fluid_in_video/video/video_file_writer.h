// Writes RGB frames to a video file (and optionally numbered PNGs), ROS-free.
// Back ends: "h264" pipes raw frames to ffmpeg's libx264 (yuv420p, plays everywhere); "mp4v"
// uses cv::VideoWriter with the MPEG-4 part 2 fourcc. "h264" falls back to "mp4v" with a
// warning in lastWarning() when no ffmpeg executable is found.
#pragma once

#include <opencv2/core.hpp>
#include <opencv2/videoio.hpp>

#include <sys/types.h>

#include <string>

namespace fiv {
namespace video {

struct VideoWriterParams {
  std::string path;            // output video file (.mp4); empty = no video, PNGs only
  double fps = 15.0;           // frames per second of the output file
  std::string codec = "h264";  // "h264" (ffmpeg libx264 pipe) or "mp4v" (cv::VideoWriter)
  int crf = 18;                // libx264 constant rate factor (0 = lossless .. 51), h264 only
  std::string png_dir;         // when not empty, every frame also as png_dir/frame_000000.png
  std::string ffmpeg = "ffmpeg";  // executable (searched in PATH)
  // A frame of another size than the first (the input's image size changed mid-sequence): true =
  // scaled into the video's size, aspect kept, black bars (said once in lastWarning()); false =
  // refused. Every frame reaches the video either way or the caller is told.
  bool fit_other_sizes = true;
  std::string validate() const;   // empty when usable
};

class VideoFileWriter {
 public:
  explicit VideoFileWriter(const VideoWriterParams& params);
  ~VideoFileWriter();  // close()
  VideoFileWriter(const VideoFileWriter&) = delete;
  VideoFileWriter& operator=(const VideoFileWriter&) = delete;

  // Appends one CV_8UC3 RGB frame. The first frame fixes the size; a frame of another size is
  // fitted into it (fit_other_sizes) or refused; a frame of another type is refused (false,
  // reason in *error), nothing is written for it. The file is opened on the first frame (false
  // when it cannot be).
  bool write(const cv::Mat& rgb, std::string* error);

  // Finishes the file (ffmpeg writes the mp4 index when its input closes). True when it was
  // written cleanly (or nothing was open). Idempotent.
  bool close(std::string* error = nullptr);

  int frames() const { return frames_; }
  const std::string& backend() const { return backend_; }  // "h264", "mp4v", "png" or "" before the first frame
  const std::string& lastWarning() const { return warning_; }

 private:
  bool openVideo(const cv::Size& size, std::string* error);
  bool writeAll(const void* data, size_t bytes, std::string* error);

  VideoWriterParams params_;
  std::string backend_;
  std::string warning_;
  cv::Size size_;
  int frames_ = 0;
  bool failed_ = false;
  bool told_size_change_ = false;
  int pipe_fd_ = -1;
  pid_t ffmpeg_pid_ = -1;
  cv::VideoWriter cv_writer_;
};

// Absolute path of an executable found in PATH (or the argument if it contains a '/' and is
// executable); empty when not found.
std::string findExecutable(const std::string& name);

}  // namespace video
}  // namespace fiv
