// Helpers of fiv_lockstep_player, unit-tested in test/core/bagtools/test_player_utils.cpp.
#pragma once

#include <ros/time.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <topic_tools/shape_shifter.h>

#include <set>
#include <string>

namespace fiv {

// Stamp of a serialized message whose first field is a std_msgs/Header (or which is one), read
// from its bytes (uint32 seq, then time sec, nsec). False with the reason for other types.
bool stampFromShapeShifter(const topic_tools::ShapeShifter& msg, ros::Time* stamp, std::string* error);

// Decompresses an image_transport "compressed" message ("<encoding>; <png|jpeg> compressed
// <bgr8|mono8>", or a bare "png"/"jpeg" meaning bgr8) to a raw image in its original encoding
// (rgb8, bgr8, mono8, rgba8, bgra8). False with the reason (compressedDepth, undecodable data,
// other encodings).
bool decompress(const sensor_msgs::CompressedImage& in, sensor_msgs::Image* out, std::string* error);

// Why one frame (the messages of one stamp) cannot pass image_proc/rectify and the exact-time
// stereo sync downstream: `present` = the frame's topics (images by their raw topic, and
// camera_info topics), `images` / `infos` = the image / camera_info topics of the whole bag.
// An image whose sibling camera_info exists in the bag but not in this frame, or an image topic
// of the bag absent from this frame (e.g. left and right stamped differently), makes it
// incomplete. Empty when the frame is complete.
std::string incompleteFrameReason(const std::set<std::string>& present, const std::set<std::string>& images,
                                  const std::set<std::string>& infos);

// Whether a node's XML-RPC server (its URI from the master, "http://host:port/") still accepts
// connections: Dead when the connection is refused (its process is gone: a SIGKILLed node stays
// registered with the master until it is restarted), Alive when it connects, Unknown on a timeout
// (a busy or remote host) or an unparsable URI. `timeout_s` bounds the connect.
enum class NodeLiveness { Alive, Dead, Unknown };
NodeLiveness probeNodeUri(const std::string& uri, double timeout_s);

// The master's view of one node, as the lockstep player's crash watch keeps it.
struct WatchedNode {
  std::string uri;                 // XML-RPC URI (a restarted node registers a new one)
  std::set<std::string> subscribed;  // topics it subscribes
};

// Whether a node that crashed (`before` = its last state seen alive) is back: registered under a
// new URI and subscribing at least every topic it subscribed before (a nodelet manager respawned
// without its nodelets subscribes nothing of theirs until the loaders load them again).
bool nodeBack(const WatchedNode& before, const WatchedNode& now);

// The player's progress line: "frame <done>/<total>, <fps> frames/s, ETA <time>" where fps is
// done / elapsed_s and the ETA the remaining frames at that rate ("ETA ?" before the first frame
// is done). Times above a minute read "4 min 05 s".
std::string progressLine(size_t done, size_t total, double elapsed_s);

}  // namespace fiv
