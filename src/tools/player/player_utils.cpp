#include "player_utils.h"

#include <sensor_msgs/image_encodings.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <arpa/inet.h>
#include <fcntl.h>
#include <netdb.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>
#include <vector>

namespace fiv {

bool stampFromShapeShifter(const topic_tools::ShapeShifter& msg, ros::Time* stamp, std::string* error) {
  const std::string& type = msg.getDataType();
  if (type != "std_msgs/Header") {
    std::istringstream def(msg.getMessageDefinition());
    std::string line;
    bool header_first = false;
    while (std::getline(def, line)) {
      const size_t b = line.find_first_not_of(" \t");
      if (b == std::string::npos || line[b] == '#') continue;
      std::istringstream fields(line.substr(b));
      std::string ftype, fname;
      fields >> ftype >> fname;
      header_first = (ftype == "Header" || ftype == "std_msgs/Header");
      break;
    }
    if (!header_first) {
      *error = "type " + type + " does not start with a std_msgs/Header";
      return false;
    }
  }
  if (msg.size() < 12) {
    *error = "message too short for a header";
    return false;
  }
  std::vector<uint8_t> buf(msg.size());
  ros::serialization::OStream os(buf.data(), static_cast<uint32_t>(buf.size()));
  msg.write(os);
  uint32_t sec, nsec;
  std::memcpy(&sec, buf.data() + 4, 4);
  std::memcpy(&nsec, buf.data() + 8, 4);
  *stamp = ros::Time(sec, nsec);
  return true;
}

bool decompress(const sensor_msgs::CompressedImage& in, sensor_msgs::Image* out, std::string* error) {
  namespace enc = sensor_msgs::image_encodings;
  std::string encoding = "bgr8";
  const size_t semi = in.format.find(';');
  if (semi != std::string::npos) encoding = in.format.substr(0, semi);
  if (in.format.find("compressedDepth") != std::string::npos) {
    *error = "compressedDepth images are not supported";
    return false;
  }
  cv::Mat decoded;
  try {
    decoded = cv::imdecode(in.data, cv::IMREAD_UNCHANGED);
  } catch (const cv::Exception& e) {
    *error = std::string("imdecode failed: ") + e.what();
    return false;
  }
  if (decoded.empty() || decoded.depth() != CV_8U) {
    *error = "cannot decode the compressed image (format '" + in.format + "')";
    return false;
  }
  cv::Mat img;
  const int ch = decoded.channels();
  if (encoding == enc::RGB8 || encoding == enc::BGR8) {
    if (ch == 1) cv::cvtColor(decoded, img, encoding == enc::RGB8 ? cv::COLOR_GRAY2RGB : cv::COLOR_GRAY2BGR);
    else if (ch == 3) img = encoding == enc::RGB8 ? (cv::cvtColor(decoded, img, cv::COLOR_BGR2RGB), img) : decoded;
    else cv::cvtColor(decoded, img, encoding == enc::RGB8 ? cv::COLOR_BGRA2RGB : cv::COLOR_BGRA2BGR);
  } else if (encoding == enc::MONO8) {
    if (ch == 1) img = decoded;
    else cv::cvtColor(decoded, img, ch == 3 ? cv::COLOR_BGR2GRAY : cv::COLOR_BGRA2GRAY);
  } else if (encoding == enc::RGBA8 || encoding == enc::BGRA8) {
    if (ch == 4) img = encoding == enc::RGBA8 ? (cv::cvtColor(decoded, img, cv::COLOR_BGRA2RGBA), img) : decoded;
    else if (ch == 3) cv::cvtColor(decoded, img, encoding == enc::RGBA8 ? cv::COLOR_BGR2RGBA : cv::COLOR_BGR2BGRA);
    else cv::cvtColor(decoded, img, encoding == enc::RGBA8 ? cv::COLOR_GRAY2RGBA : cv::COLOR_GRAY2BGRA);
  } else {
    *error = "unsupported original encoding '" + encoding + "' in compressed format '" + in.format + "'";
    return false;
  }
  out->header = in.header;
  out->height = static_cast<uint32_t>(img.rows);
  out->width = static_cast<uint32_t>(img.cols);
  out->encoding = encoding;
  out->is_bigendian = 0;
  out->step = static_cast<uint32_t>(img.cols * img.elemSize());
  out->data.resize(static_cast<size_t>(out->step) * out->height);
  for (int r = 0; r < img.rows; ++r) std::memcpy(out->data.data() + r * out->step, img.ptr(r), out->step);
  return true;
}

std::string incompleteFrameReason(const std::set<std::string>& present, const std::set<std::string>& images,
                                  const std::set<std::string>& infos) {
  std::string why;
  auto add = [&why](const std::string& s) { why += (why.empty() ? "" : "; ") + s; };
  for (const auto& image : images) {
    if (!present.count(image)) {
      add("no " + image);
      continue;
    }
    const std::string info = image.substr(0, image.rfind('/') + 1) + "camera_info";
    if (infos.count(info) && !present.count(info)) add(image + " without " + info);
  }
  return why;
}

NodeLiveness probeNodeUri(const std::string& uri, double timeout_s) {
  // "http://host:port/" (roscpp and rospy both register this form)
  const std::string scheme = "http://";
  if (uri.compare(0, scheme.size(), scheme) != 0) return NodeLiveness::Unknown;
  const std::string rest = uri.substr(scheme.size());
  const size_t colon = rest.rfind(':');
  if (colon == std::string::npos) return NodeLiveness::Unknown;
  const std::string host = rest.substr(0, colon);
  const std::string port = rest.substr(colon + 1, rest.find('/', colon) - colon - 1);
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  if (getaddrinfo(host.c_str(), port.c_str(), &hints, &res) != 0 || !res) return NodeLiveness::Unknown;
  NodeLiveness out = NodeLiveness::Unknown;
  for (addrinfo* a = res; a && out == NodeLiveness::Unknown; a = a->ai_next) {
    const int fd = socket(a->ai_family, a->ai_socktype | SOCK_NONBLOCK | SOCK_CLOEXEC, a->ai_protocol);
    if (fd < 0) continue;
    int rc = connect(fd, a->ai_addr, a->ai_addrlen);
    if (rc == 0) {
      out = NodeLiveness::Alive;
    } else if (errno == ECONNREFUSED) {
      out = NodeLiveness::Dead;
    } else if (errno == EINPROGRESS) {
      pollfd p{fd, POLLOUT, 0};
      if (poll(&p, 1, static_cast<int>(std::max(1.0, timeout_s * 1e3))) == 1) {
        int err = 0;
        socklen_t len = sizeof(err);
        getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
        out = err == 0 ? NodeLiveness::Alive : err == ECONNREFUSED ? NodeLiveness::Dead : NodeLiveness::Unknown;
      }
    }
    close(fd);
  }
  freeaddrinfo(res);
  return out;
}

bool nodeBack(const WatchedNode& before, const WatchedNode& now) {
  if (now.uri.empty() || now.uri == before.uri) return false;
  return std::includes(now.subscribed.begin(), now.subscribed.end(), before.subscribed.begin(), before.subscribed.end());
}

std::string progressLine(size_t done, size_t total, double elapsed_s) {
  char buf[128];
  if (done == 0 || !(elapsed_s > 0)) {
    std::snprintf(buf, sizeof(buf), "frame %zu/%zu, ETA ?", done, total);
    return buf;
  }
  const double fps = done / elapsed_s;
  const long eta = std::lround((total > done ? total - done : 0) / fps);
  char eta_s[48];
  if (eta >= 60) std::snprintf(eta_s, sizeof(eta_s), "%ld min %02ld s", eta / 60, eta % 60);
  else std::snprintf(eta_s, sizeof(eta_s), "%ld s", eta);
  std::snprintf(buf, sizeof(buf), "frame %zu/%zu, %.2f frames/s, ETA %s", done, total, fps, eta_s);
  return buf;
}

}  // namespace fiv
