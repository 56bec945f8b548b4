#include "fluid_in_video/video/video_file_writer.h"

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <cerrno>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <ctime>
#include <filesystem>
#include <spawn.h>
#include <sys/stat.h>
#include <sys/wait.h>
#include <unistd.h>

extern char** environ;

namespace fiv {
namespace video {

namespace fs = std::filesystem;

std::string VideoWriterParams::validate() const {
  if (path.empty() && png_dir.empty()) return "neither a video path nor a png_dir is set";
  if (!(fps > 0.0 && fps <= 1000.0)) return "fps must be in (0, 1000]";
  if (codec != "h264" && codec != "mp4v") return "codec must be h264 or mp4v, not '" + codec + "'";
  if (crf < 0 || crf > 51) return "crf must be in [0, 51]";
  return "";
}

std::string findExecutable(const std::string& name) {
  if (name.find('/') != std::string::npos) return access(name.c_str(), X_OK) == 0 ? name : "";
  const char* path = std::getenv("PATH");
  std::string dirs = path ? path : "/usr/bin:/bin";
  size_t start = 0;
  while (start <= dirs.size()) {
    size_t end = dirs.find(':', start);
    if (end == std::string::npos) end = dirs.size();
    const std::string candidate = dirs.substr(start, end - start) + "/" + name;
    if (end > start && access(candidate.c_str(), X_OK) == 0) return candidate;
    start = end + 1;
  }
  return "";
}

VideoFileWriter::VideoFileWriter(const VideoWriterParams& params) : params_(params) {}

VideoFileWriter::~VideoFileWriter() { close(); }

bool VideoFileWriter::openVideo(const cv::Size& size, std::string* error) {
  size_ = size;
  if (!params_.png_dir.empty()) {
    std::error_code ec;
    fs::create_directories(params_.png_dir, ec);
    if (ec) {
      *error = "cannot create png_dir " + params_.png_dir + ": " + ec.message();
      return false;
    }
  }
  if (params_.path.empty()) {
    backend_ = "png";
    return true;
  }
  const fs::path parent = fs::path(params_.path).parent_path();
  if (!parent.empty()) {
    std::error_code ec;
    fs::create_directories(parent, ec);
    if (ec) {
      *error = "cannot create folder " + parent.string() + ": " + ec.message();
      return false;
    }
  }
  std::string ffmpeg = params_.codec == "h264" ? findExecutable(params_.ffmpeg) : "";
  if (params_.codec == "h264" && ffmpeg.empty())
    warning_ = "no '" + params_.ffmpeg + "' executable in PATH: writing mp4v with cv::VideoWriter instead of h264";
  if (!ffmpeg.empty()) {
    // yuv420p needs even sizes: pad by one pixel when odd.
    const std::string geometry = std::to_string(size.width) + "x" + std::to_string(size.height);
    char fps[32];
    std::snprintf(fps, sizeof(fps), "%.6g", params_.fps);
    const std::string crf = std::to_string(params_.crf);
    std::vector<std::string> args = {ffmpeg, "-nostdin", "-y", "-loglevel", "error", "-f", "rawvideo",
                                     "-pix_fmt", "rgb24", "-s", geometry, "-r", fps, "-i", "-",
                                     "-vf", "pad=ceil(iw/2)*2:ceil(ih/2)*2", "-c:v", "libx264",
                                     "-preset", "veryfast", "-crf", crf, "-pix_fmt", "yuv420p",
                                     "-movflags", "+faststart", params_.path};
    std::vector<char*> argv;
    for (auto& a : args) argv.push_back(a.data());
    argv.push_back(nullptr);
    int fds[2];
    if (pipe(fds) != 0) {
      *error = std::string("pipe() failed: ") + std::strerror(errno);
      return false;
    }
    posix_spawn_file_actions_t actions;
    posix_spawn_file_actions_init(&actions);
    posix_spawn_file_actions_adddup2(&actions, fds[0], STDIN_FILENO);
    posix_spawn_file_actions_addclose(&actions, fds[1]);
    posix_spawn_file_actions_addclose(&actions, fds[0]);
    // Own process group: a Ctrl-C / roslaunch SIGINT to our group must not stop ffmpeg before
    // it has read every frame still in the pipe; it ends when close() closes its input.
    posix_spawnattr_t attr;
    posix_spawnattr_init(&attr);
    posix_spawnattr_setflags(&attr, POSIX_SPAWN_SETPGROUP);
    posix_spawnattr_setpgroup(&attr, 0);
    const int rc = posix_spawn(&ffmpeg_pid_, ffmpeg.c_str(), &actions, &attr, argv.data(), environ);
    posix_spawnattr_destroy(&attr);
    posix_spawn_file_actions_destroy(&actions);
    ::close(fds[0]);
    if (rc != 0) {
      ::close(fds[1]);
      ffmpeg_pid_ = -1;
      *error = "cannot start " + ffmpeg + ": " + std::strerror(rc);
      return false;
    }
    pipe_fd_ = fds[1];
    backend_ = "h264";
    return true;
  }
  cv_writer_.open(params_.path, cv::VideoWriter::fourcc('m', 'p', '4', 'v'), params_.fps, size, true);
  if (!cv_writer_.isOpened()) {
    *error = "cv::VideoWriter cannot open " + params_.path + " with mp4v";
    return false;
  }
  backend_ = "mp4v";
  return true;
}

bool VideoFileWriter::writeAll(const void* data, size_t bytes, std::string* error) {
  // SIGPIPE (ffmpeg gone) must not kill the process we live in (a nodelet manager): block it
  // in this thread, take the EPIPE, and swallow the pending signal.
  sigset_t block, old;
  sigemptyset(&block);
  sigaddset(&block, SIGPIPE);
  pthread_sigmask(SIG_BLOCK, &block, &old);
  const char* p = static_cast<const char*>(data);
  bool ok = true;
  while (bytes > 0) {
    const ssize_t n = ::write(pipe_fd_, p, bytes);
    if (n < 0) {
      if (errno == EINTR) continue;
      *error = std::string("writing to ffmpeg failed: ") + std::strerror(errno);
      if (errno == EPIPE) {
        const timespec zero = {0, 0};
        sigtimedwait(&block, nullptr, &zero);
      }
      ok = false;
      break;
    }
    p += n;
    bytes -= static_cast<size_t>(n);
  }
  pthread_sigmask(SIG_SETMASK, &old, nullptr);
  return ok;
}

bool VideoFileWriter::write(const cv::Mat& rgb, std::string* error) {
  if (rgb.empty() || rgb.type() != CV_8UC3) {
    *error = "frame is not CV_8UC3 RGB";
    return false;
  }
  if (failed_) {
    *error = "writer failed earlier; frame not written";
    return false;
  }
  if (backend_.empty()) {
    const std::string v = params_.validate();
    if (!v.empty()) {
      *error = v;
      failed_ = true;
      return false;
    }
    if (!openVideo(rgb.size(), error)) {
      failed_ = true;
      return false;
    }
  }
  if (rgb.size() != size_) {
    const std::string sizes = "frame is " + std::to_string(rgb.cols) + "x" + std::to_string(rgb.rows) +
                              ", the video is " + std::to_string(size_.width) + "x" + std::to_string(size_.height);
    if (!params_.fit_other_sizes) {
      *error = sizes;
      return false;
    }
    if (!told_size_change_) {
      warning_ = sizes + ": the input's image size changed; such frames are scaled into the video (aspect kept)";
      told_size_change_ = true;
    }
    const double scale = std::min(double(size_.width) / rgb.cols, double(size_.height) / rgb.rows);
    const cv::Size inner(std::max(1, int(std::lround(rgb.cols * scale))), std::max(1, int(std::lround(rgb.rows * scale))));
    cv::Mat fitted(size_, CV_8UC3, cv::Scalar::all(0)), scaled;
    cv::resize(rgb, scaled, inner, 0, 0, scale < 1 ? cv::INTER_AREA : cv::INTER_LINEAR);
    scaled.copyTo(fitted(cv::Rect((size_.width - inner.width) / 2, (size_.height - inner.height) / 2, inner.width,
                                  inner.height)));
    return write(fitted, error);
  }
  if (!params_.png_dir.empty()) {
    char name[32];
    std::snprintf(name, sizeof(name), "frame_%06d.png", frames_);
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    const std::string file = (fs::path(params_.png_dir) / name).string();
    if (!cv::imwrite(file, bgr)) {
      *error = "cannot write " + file;
      return false;
    }
  }
  if (backend_ == "h264") {
    const cv::Mat cont = rgb.isContinuous() ? rgb : rgb.clone();
    if (!writeAll(cont.data, cont.total() * cont.elemSize(), error)) {
      failed_ = true;
      return false;
    }
  } else if (backend_ == "mp4v") {
    cv::Mat bgr;
    cv::cvtColor(rgb, bgr, cv::COLOR_RGB2BGR);
    cv_writer_.write(bgr);
  }
  ++frames_;
  return true;
}

bool VideoFileWriter::close(std::string* error) {
  bool ok = true;
  if (pipe_fd_ >= 0) {
    ::close(pipe_fd_);
    pipe_fd_ = -1;
  }
  if (ffmpeg_pid_ > 0) {
    int status = 0;
    pid_t r;
    do {
      r = waitpid(ffmpeg_pid_, &status, 0);
    } while (r < 0 && errno == EINTR);
    if (r < 0 || !WIFEXITED(status) || WEXITSTATUS(status) != 0) {
      ok = false;
      if (error) *error = "ffmpeg did not finish cleanly (status " + std::to_string(status) + ")";
    }
    ffmpeg_pid_ = -1;
  }
  if (cv_writer_.isOpened()) cv_writer_.release();
  return ok;
}

}  // namespace video
}  // namespace fiv
