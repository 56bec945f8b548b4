// fiv_lockstep_player: plays a contract bag frame by frame so that offline runs see every
// frame on any machine speed. For each stamp it publishes /clock, the frame's camera_info and
// images (compressed ones decompressed to raw), then waits until a message stamped with at
// least that stamp arrives on ~wait_topic (any type whose first field is a std_msgs/Header,
// read through topic_tools::ShapeShifter) or ~timeout wall seconds pass (warned, counted);
// with an empty ~wait_topic it plays at ~rate instead. /tf_static is published once, latched.
// ~max_in_flight > 1 lets that many frames into the pipeline before the oldest is acked (frame
// k+1 in segmentation and stereo while frame k is in the fluid): every frame still waits for its
// own ack, in order, before the one max_in_flight later is published, so none is skipped and the
// stages see them in bag order; while a watched node is down the window is one frame.
// Exits when the bag is done, so a launch with required="true" ends by itself. Every
// ~progress_period wall seconds it logs "frame i/N, fps, ETA".
// Bad bags: a frame that cannot pass rectification and the stereo sync (an image without its
// camera_info, one side missing or stamped differently) is logged with the reason and, with
// ~incomplete = skip (default), not played; a v2.0 bag whose index cannot be read (truncated
// mid-chunk, never closed) is reindexed into a temporary copy (`rosbag reindex`, ~reindex) and its
// complete chunks are played after one WARN naming how many messages were recovered; a file that
// is not a bag (or that reindexing cannot recover) exits 1 with the reason; a bag unreadable part
// way plays the frames read before the damage.
// Stage crashes (~watch_nodes): while it waits for an ack the player looks at the master every
// ~watch_period s. A node whose XML-RPC port refuses connections (its process died) or that
// registered again under a new URI (restarted) makes the frames in flight lost: once every such
// node is back (re-registered, subscribing again to all it subscribed before) and ~recovery_settle
// s have passed without the ack, the player goes on, instead of waiting the whole ~timeout.
// A crashed node not back within ~dead_after s (no respawn) is gone: one ERROR names it, and
// while it is gone a frame not acked within ~recovery_settle s is given up, so the bag still
// plays to its end in seconds a frame instead of a whole ~timeout each.
#include "player_utils.h"
#include "fiv_ros/stage_reporter.h"
#include "tools/common/cli.h"

#include <ros/ros.h>
#include <rosbag/bag.h>
#include <rosbag/view.h>
#include <rosgraph_msgs/Clock.h>
#include <sensor_msgs/CameraInfo.h>
#include <sensor_msgs/CompressedImage.h>
#include <sensor_msgs/Image.h>
#include <sensor_msgs/image_encodings.h>
#include <tf2_msgs/TFMessage.h>
#include <topic_tools/shape_shifter.h>

#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>

#include <ros/master.h>
#include <ros/topic_manager.h>
#include <xmlrpcpp/XmlRpcException.h>
#include <xmlrpcpp/XmlRpcValue.h>

#include <spawn.h>
#include <sys/wait.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <deque>
#include <fstream>
#include <iterator>
#include <map>
#include <set>
#include <sstream>
#include <string>
#include <vector>

namespace fiv {

struct PlayerParams {
  std::string bag;                 // bag file (required)
  std::string wait_topic;          // ack topic; empty = play at `rate`
  double timeout = 10.0;           // s (wall) to wait for the ack of one frame
  double rate = 1.0;               // playback speed factor when wait_topic is empty
  double start_delay = 1.0;        // s (wall) after the start topics have subscribers
  double subscriber_timeout = 10;  // s (wall) to wait for subscribers of the start topics
  std::string start_topics;        // space separated; empty = every image topic of the bag
  double end_delay = 0.5;          // s (wall) after the last frame before exiting
  int max_consecutive_timeouts = 10;  // give up (exit 1) after this many frames in a row without ack; 0 = never
  std::string incomplete = "skip";    // frames rectify/stereo cannot pair: skip (logged, not played) | play
  bool reindex = true;                // a truncated / unclosed bag: play what `rosbag reindex` of a copy recovers
  std::string reindex_dir;            // where that copy goes; empty = $TMPDIR or /tmp (removed at exit)
  bool watch_nodes = true;            // notice a node crash / restart while waiting for an ack
  double watch_period = 0.5;          // s (wall) between looks at the master while waiting
  double recovery_settle = 1.0;       // s (wall) after every crashed node is back before the frame counts as lost
  double dead_after = 30.0;           // s (wall) a crashed node may stay away before it counts as gone (not respawned)
  double progress_period = 5.0;       // s (wall) between progress lines (frame i/N, fps, ETA); 0 = none
  int max_in_flight = 1;              // frames published before the oldest is acked (1: one at a time)
  std::string validate() const {
    if (bag.empty()) return "~bag is not set";
    if (!(timeout > 0)) return "~timeout must be > 0 s";
    if (!(rate > 0)) return "~rate must be > 0";
    if (start_delay < 0 || subscriber_timeout < 0 || end_delay < 0) return "delays must be >= 0 s";
    if (incomplete != "skip" && incomplete != "play") return "~incomplete must be skip or play";
    if (!(watch_period > 0) || recovery_settle < 0) return "~watch_period must be > 0 s, ~recovery_settle >= 0 s";
    if (!(dead_after > 0)) return "~dead_after must be > 0 s";
    if (progress_period < 0) return "~progress_period must be >= 0 s";
    if (max_in_flight < 1) return "~max_in_flight must be >= 1";
    return "";
  }
};

PlayerParams loadPlayerParams(const ros::NodeHandle& pnh) {
  PlayerParams p;
  pnh.param("bag", p.bag, p.bag);
  pnh.param("wait_topic", p.wait_topic, p.wait_topic);
  pnh.param("timeout", p.timeout, p.timeout);
  pnh.param("rate", p.rate, p.rate);
  pnh.param("start_delay", p.start_delay, p.start_delay);
  pnh.param("subscriber_timeout", p.subscriber_timeout, p.subscriber_timeout);
  pnh.param("start_topics", p.start_topics, p.start_topics);
  pnh.param("end_delay", p.end_delay, p.end_delay);
  pnh.param("max_consecutive_timeouts", p.max_consecutive_timeouts, p.max_consecutive_timeouts);
  pnh.param("incomplete", p.incomplete, p.incomplete);
  pnh.param("reindex", p.reindex, p.reindex);
  pnh.param("reindex_dir", p.reindex_dir, p.reindex_dir);
  pnh.param("watch_nodes", p.watch_nodes, p.watch_nodes);
  pnh.param("watch_period", p.watch_period, p.watch_period);
  pnh.param("recovery_settle", p.recovery_settle, p.recovery_settle);
  pnh.param("dead_after", p.dead_after, p.dead_after);
  pnh.param("progress_period", p.progress_period, p.progress_period);
  pnh.param("max_in_flight", p.max_in_flight, p.max_in_flight);
  return p;
}

bool isBagV2(const std::string& path) {
  std::ifstream f(path, std::ios::binary);
  char magic[13] = {0};
  return f.read(magic, 12) && std::string(magic, 12) == "#ROSBAG V2.0";
}

// `rosbag reindex --output-dir=<fresh temporary folder> <bag>`: the complete chunks of a bag cut
// mid-chunk or never closed, in a copy (the original is not touched). rosbag's C++ API cannot
// reindex; the Python CLI (python3-rosbag, the `rosbag` dependency) can. True with the copy's
// path; false with the reason.
bool reindexCopy(const std::string& bag, const std::string& dir_param, std::string* copy, std::string* dir,
                 std::string* error) {
  std::string base = dir_param;
  if (base.empty()) base = std::getenv("TMPDIR") ? std::getenv("TMPDIR") : "/tmp";
  std::string templ = base + "/fiv_player_reindex_XXXXXX";
  std::vector<char> buf(templ.begin(), templ.end());
  buf.push_back('\0');
  if (!mkdtemp(buf.data())) {
    *error = "cannot create a folder under " + base + ": " + std::strerror(errno);
    return false;
  }
  *dir = buf.data();
  const std::string out_arg = "--output-dir=" + *dir;
  std::vector<std::string> args = {"rosbag", "reindex", "-q", out_arg, bag};
  std::vector<char*> argv;
  for (auto& a : args) argv.push_back(&a[0]);
  argv.push_back(nullptr);
  pid_t pid = 0;
  if (posix_spawnp(&pid, "rosbag", nullptr, nullptr, argv.data(), environ) != 0) {
    *error = std::string("cannot run rosbag reindex: ") + std::strerror(errno);
    return false;
  }
  int status = 0;
  while (waitpid(pid, &status, 0) < 0 && errno == EINTR) {
  }
  const std::string name = bag.substr(bag.rfind('/') + 1);
  *copy = *dir + "/" + name;
  if (!WIFEXITED(status) || WEXITSTATUS(status) != 0 || !std::ifstream(*copy)) {
    *error = "rosbag reindex failed (exit status " + std::to_string(WIFEXITED(status) ? WEXITSTATUS(status) : -1) + ")";
    return false;
  }
  return true;
}

void removeReindexCopy(const std::string& copy, const std::string& dir) {
  if (!copy.empty()) std::remove(copy.c_str());
  if (!dir.empty()) rmdir(dir.c_str());
}

// What a file that rosbag cannot open looks like, for the log line.
std::string describeBagFile(const std::string& path) {
  std::ifstream f(path, std::ios::binary | std::ios::ate);
  if (!f) return "no such file or not readable";
  const long long size = static_cast<long long>(f.tellg());
  char magic[13] = {0};
  f.seekg(0);
  f.read(magic, 12);
  if (std::string(magic, 12) != "#ROSBAG V2.0")
    return "not a ROS bag (v2.0): " + std::to_string(size) + " bytes without the #ROSBAG V2.0 magic";
  return "a ROS bag of " + std::to_string(size) +
         " bytes whose index cannot be read: truncated (cut mid-chunk) or never closed; `rosbag reindex` "
         "recovers its complete chunks";
}

// Fatal errors at start-up exit right after logging, before anything may have connected to
// /rosout (the rosout node, or a rostest checker, which has no rosout node): wait up to 15 s for a
// /rosout subscriber before logging, so that the reason reaches /rosout and not only the screen
// (a plain roslaunch connects its rosout node at once), and give it 0.5 s to go out after.
void waitForRosout() {
  const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(15.0);
  while (ros::ok() && ros::WallTime::now() < deadline && ros::TopicManager::instance()->getNumSubscribers("/rosout") == 0)
    ros::WallDuration(0.05).sleep();
  ros::WallDuration(0.2).sleep();
}
void afterFatal() { ros::WallDuration(0.5).sleep(); }

// The crash watch: the nodes of the graph as the master lists them (getSystemState), each
// probed through its XML-RPC port. A SIGKILLed process stays registered with the master until it
// is restarted, so "registered but refusing connections" means dead; a respawned one registers
// again under a new URI. Polled only while the player waits for an ack (about 20 nodes: one
// master call plus one local connect each per look, ~1 ms here).
class NodeWatch {
 public:
  // One look at the master. Logs each crash (once) and each recovery; `frame` names the frame in
  // flight in those lines.
  void poll(const ros::Time& frame, double timeout) {
    XmlRpc::XmlRpcValue req, res, payload;
    req[0] = ros::this_node::getName();
    if (!ros::master::execute("getSystemState", req, res, payload, false) || payload.getType() != XmlRpc::XmlRpcValue::TypeArray ||
        payload.size() < 3)
      return;
    std::map<std::string, WatchedNode> now;
    try {
      for (int k = 0; k < 3; ++k)  // publishers, subscribers, services: [[name, [node, ...]], ...]
        for (int i = 0; i < payload[k].size(); ++i) {
          const std::string topic = payload[k][i][0];
          for (int j = 0; j < payload[k][i][1].size(); ++j) {
            const std::string node = payload[k][i][1][j];
            WatchedNode& n = now[node];
            if (k == 1) n.subscribed.insert(topic);
          }
        }
    } catch (const XmlRpc::XmlRpcException&) {
      return;
    }
    now.erase(ros::this_node::getName());
    const ros::WallTime t = ros::WallTime::now();
    // Crashed nodes: back once registered anew and subscribing again to all they subscribed.
    for (auto it = crashed_.begin(); it != crashed_.end();) {
      auto n = now.find(it->first);
      if (n != now.end() && (n->second.uri = lookup(it->first), nodeBack(it->second.before, n->second))) {
        ROS_INFO("fiv_lockstep_player: node %s is back %.1f s after it %s (new URI, its %zu subscriptions again)",
                 it->first.c_str(), (t - it->second.since).toSec(), it->second.how.c_str(),
                 it->second.before.subscribed.size());
        alive_[it->first] = n->second;
        it = crashed_.erase(it);
      } else {
        ++it;
      }
    }
    for (auto it = alive_.begin(); it != alive_.end();) {
      auto n = now.find(it->first);
      if (n == now.end()) {  // unregistered itself (a clean exit): not a crash
        it = alive_.erase(it);
        continue;
      }
      if (probeNodeUri(it->second.uri, 0.2) == NodeLiveness::Dead) {
        const std::string uri = lookup(it->first);
        const std::string how = uri != it->second.uri && !uri.empty() ? "restarted" : "died";
        ROS_WARN("fiv_lockstep_player: node %s %s (its XML-RPC port %s refuses connections) with frame %.6f in "
                 "flight: if that frame is not acked by the time the node is back (respawn), it is given up there "
                 "instead of after the %.1f s ack timeout", it->first.c_str(), how.c_str(), it->second.uri.c_str(),
                 frame.toSec(), timeout);
        crashed_[it->first] = Crash{it->second, t, how};
        it = alive_.erase(it);
        continue;
      }
      it->second.subscribed = n->second.subscribed;
      ++it;
    }
    for (auto& n : now)
      if (!alive_.count(n.first) && !crashed_.count(n.first)) {
        n.second.uri = lookup(n.first);
        if (!n.second.uri.empty()) alive_[n.first] = n.second;
      }
  }
  bool anyCrashed() const { return !crashed_.empty(); }
  std::string crashedNames() const {
    std::string s;
    for (const auto& c : crashed_) s += (s.empty() ? "" : ", ") + c.first;
    return s;
  }
  // True while a node crashed at least dead_after s ago and is not back; logs one ERROR per such
  // crash when it is first seen gone.
  bool anyGone(double dead_after, double recovery_settle) {
    const ros::WallTime t = ros::WallTime::now();
    bool any = false;
    for (auto& c : crashed_) {
      if ((t - c.second.since).toSec() < dead_after) continue;
      any = true;
      if (c.second.gone) continue;
      c.second.gone = true;
      ROS_ERROR("fiv_lockstep_player: node %s %s %.1f s ago and is not back (~dead_after %.1f s: is it respawned?): "
                "while it is gone, a frame not acked within ~recovery_settle %.1f s is given up",
                c.first.c_str(), c.second.how.c_str(), (t - c.second.since).toSec(), dead_after, recovery_settle);
    }
    return any;
  }
  // Wall time of the first crash still waited for.
  ros::WallTime firstCrash() const {
    ros::WallTime t;
    for (const auto& c : crashed_)
      if (t.isZero() || c.second.since < t) t = c.second.since;
    return t;
  }

 private:
  static std::string lookup(const std::string& node) {
    XmlRpc::XmlRpcValue req, res, payload;
    req[0] = ros::this_node::getName();
    req[1] = node;
    if (!ros::master::execute("lookupNode", req, res, payload, false) ||
        payload.getType() != XmlRpc::XmlRpcValue::TypeString)
      return "";
    return static_cast<std::string>(payload);
  }
  struct Crash {
    WatchedNode before;   // its last state seen alive
    ros::WallTime since;  // when the crash was seen
    std::string how;      // died | restarted
    bool gone = false;    // not back within dead_after (logged)
  };
  std::map<std::string, WatchedNode> alive_;
  std::map<std::string, Crash> crashed_;
};

class LockstepPlayer {
 public:
  LockstepPlayer(ros::NodeHandle& nh, const PlayerParams& params) : nh_(nh), p_(params) {}

  ~LockstepPlayer() { removeReindexCopy(reindexed_, reindex_dir_); }

  int run() {
    std::string recovered_from;  // why the bag was reindexed (empty: opened as it is)
    try {
      bag_.open(p_.bag, rosbag::bagmode::Read);
    } catch (const rosbag::BagException& e) {
      std::string why = describeBagFile(p_.bag) + ": " + e.what(), error;
      if (!p_.reindex || !isBagV2(p_.bag)) {
        waitForRosout();
        ROS_FATAL("fiv_lockstep_player: cannot open bag '%s' (%s); exiting", p_.bag.c_str(), why.c_str());
        afterFatal();
        return 1;
      }
      ROS_INFO("fiv_lockstep_player: cannot open bag '%s' (%s): reindexing a copy", p_.bag.c_str(), why.c_str());
      const ros::WallTime t0 = ros::WallTime::now();
      bool ok = reindexCopy(p_.bag, p_.reindex_dir, &reindexed_, &reindex_dir_, &error);
      if (ok) {
        try {
          bag_.close();  // the failed open keeps the file
          bag_.open(reindexed_, rosbag::bagmode::Read);
        } catch (const rosbag::BagException& e2) {
          ok = false;
          error = std::string("the reindexed copy does not open either: ") + e2.what();
        }
      }
      if (!ok) {
        waitForRosout();
        ROS_FATAL("fiv_lockstep_player: cannot open bag '%s' (%s), and reindexing a copy recovered nothing (%s); "
                  "exiting", p_.bag.c_str(), why.c_str(), error.c_str());
        afterFatal();
        return 1;
      }
      recovered_from = e.what();
      reindex_s_ = (ros::WallTime::now() - t0).toSec();
    }
    if (!index()) {
      afterFatal();
      return 1;
    }
    if (!recovered_from.empty()) {
      // One WARN for the user: what was wrong, how much came back, and that the rest is lost.
      waitForRosout();
      ROS_WARN("fiv_lockstep_player: bag '%s' is truncated (cut mid-chunk) or was never closed: its index cannot "
               "be read (%s); `rosbag reindex` of a copy "
               "(%.1f s) recovered %zu messages from its complete chunks: playing those %zu frames (%.6f to %.6f), "
               "the rest of the bag is lost", p_.bag.c_str(), recovered_from.c_str(), reindex_s_, messages_read_,
               frames_.size(), frames_.begin()->first.toSec(), frames_.rbegin()->first.toSec());
    }
    reporter_.init(nh_, "player");
    clock_pub_ = nh_.advertise<rosgraph_msgs::Clock>("/clock", 10);
    if (!tf_static_.transforms.empty()) {
      tf_pub_ = nh_.advertise<tf2_msgs::TFMessage>("/tf_static", 1, true);
      tf_pub_.publish(tf_static_);
    }
    if (!p_.wait_topic.empty()) ack_sub_ = nh_.subscribe(p_.wait_topic, 100, &LockstepPlayer::onAck, this);
    publishClock(frames_.begin()->first);
    waitForSubscribers();
    ROS_INFO("fiv_lockstep_player: %zu frames from %s, %s", frames_.size(), p_.bag.c_str(),
             p_.wait_topic.empty() ? ("at rate " + std::to_string(p_.rate)).c_str()
                                   : ("lockstep on " + p_.wait_topic).c_str());
    ros::Time previous;
    size_t played = 0, timeouts = 0, skipped = 0, lost_to_crash = 0, lost_while_gone = 0;
    int consecutive = 0;
    started_ = ros::WallTime::now();
    next_progress_ = started_ + ros::WallDuration(p_.progress_period);
    size_t position = 0;
    // Frames published and not yet acked, oldest first (at most ~max_in_flight).
    struct InFlight {
      ros::Time stamp;
      size_t index;
      ros::WallTime published;
    };
    std::deque<InFlight> in_flight;
    // Waits for the oldest frame in flight; false when the pipeline stalled (exit 1).
    auto settleOldest = [&]() {
      const InFlight f = in_flight.front();
      in_flight.pop_front();
      double crash_s = -1.0;
      bool gone = false;
      if (waitForAck(f.stamp, f.published, &crash_s, &gone)) {
        reporter_.done(f.stamp, (ros::WallTime::now() - f.published).toSec() * 1e3);
        consecutive = 0;
      } else if (gone) {
        ++lost_while_gone;
        reporter_.dropped(f.stamp, "not acked while a crashed stage was gone");
        ROS_WARN_THROTTLE(10.0, "fiv_lockstep_player: frame %zu (%.6f) not acked within %.1f s while %s is gone; "
                          "going on (%zu frames so far)", f.index, f.stamp.toSec(), p_.recovery_settle,
                          watch_.crashedNames().c_str(), lost_while_gone);
      } else if (crash_s >= 0) {
        ++lost_to_crash;
        reporter_.dropped(f.stamp, "in flight during a stage crash");
        if (lost_crash_ != went_on_crash_)  // one WARN per crash that the player goes on
          ROS_WARN("fiv_lockstep_player: frame %zu (%.6f) was in flight during a node crash and is not acked %.1f s "
                   "after the crashed nodes came back; going on %.1f s after the crash (ack timeout %.1f s)",
                   f.index, f.stamp.toSec(), p_.recovery_settle, crash_s, p_.timeout);
        else
          ROS_WARN("fiv_lockstep_player: frame %zu (%.6f) was in flight during that crash as well and is not acked "
                   "%.1f s after the crashed nodes came back; given up", f.index, f.stamp.toSec(), p_.recovery_settle);
        went_on_crash_ = lost_crash_;
      } else {
        ++timeouts;
        ++consecutive;
        reporter_.dropped(f.stamp, "ack timeout");
        ROS_WARN("fiv_lockstep_player: no message stamped %.6f on %s within %.1f s (frame %zu); going on",
                 f.stamp.toSec(), p_.wait_topic.c_str(), p_.timeout, f.index);
        if (p_.max_consecutive_timeouts > 0 && consecutive >= p_.max_consecutive_timeouts) {
          ROS_FATAL("fiv_lockstep_player: giving up: nothing on %s for %d frames in a row (is the pipeline "
                    "running, does every image have a camera_info?)", p_.wait_topic.c_str(), consecutive);
          return false;
        }
      }
      return true;
    };
    for (const auto& frame : frames_) {
      if (!ros::ok()) break;
      done_ = position++;
      logProgress();
      if (incomplete_.count(frame.first)) logIncomplete(frame.first);
      if (p_.incomplete == "skip" && incomplete_.count(frame.first)) {
        reporter_.dropped(frame.first, "incomplete frame in the bag");
        ++skipped;
        continue;
      }
      if (p_.wait_topic.empty() && !previous.isZero()) {
        const double dt = (frame.first - previous).toSec() / p_.rate;
        if (dt > 0) ros::WallDuration(dt).sleep();
      }
      previous = frame.first;
      if (p_.wait_topic.empty()) {
        reporter_.begin();
        publishClock(frame.first);
        for (const auto& m : frame.second) publishMessage(m);
        ++played;
        ros::spinOnce();
        reporter_.done(frame.first);
        continue;
      }
      while (windowFull(in_flight.size(), in_flight.empty() ? frame.first : in_flight.back().stamp))
        if (!settleOldest()) {
          bag_.close();
          afterFatal();
          return 1;
        }
      const ros::WallTime published = ros::WallTime::now();
      publishClock(frame.first);
      for (const auto& m : frame.second) publishMessage(m);
      in_flight.push_back({frame.first, played++, published});
    }
    while (!in_flight.empty() && ros::ok())
      if (!settleOldest()) {
        bag_.close();
        afterFatal();
        return 1;
      }
    ros::WallTime end = ros::WallTime::now() + ros::WallDuration(p_.end_delay);
    while (ros::ok() && ros::WallTime::now() < end) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
    const double wall_s = (ros::WallTime::now() - started_).toSec();
    ROS_INFO("fiv_lockstep_player: done, %zu of %zu frames played in %.1f s (%.2f frames/s), %zu incomplete "
             "skipped, %zu ack timeouts, %zu frames given up after a node crash, %zu while a crashed node was gone%s",
             played, frames_.size(), wall_s, wall_s > 0 ? played / wall_s : 0.0, skipped, timeouts, lost_to_crash,
             lost_while_gone,
             decode_errors_ ? (", " + std::to_string(decode_errors_) + " undecodable images").c_str() : "");
    bag_.close();
    return 0;
  }

 private:
  bool index() {
    std::set<std::string> ignored;
    size_t read = 0;
    try {
      rosbag::View view(bag_);
      for (const rosbag::MessageInstance& m : view) {
        indexMessage(m, &ignored);
        ++read;
      }
      messages_read_ = read;
    } catch (const std::exception& e) {  // rosbag::BagException, or a message that does not deserialize
      if (frames_.empty()) {
        waitForRosout();
        ROS_FATAL("fiv_lockstep_player: bag '%s' unreadable after %zu messages: %s; exiting", p_.bag.c_str(), read,
                  e.what());
        return false;
      }
      // The frame being read when the damage was hit may be partial: drop the last stamp.
      frames_.erase(std::prev(frames_.end()));
      messages_read_ = read;
      ROS_ERROR("fiv_lockstep_player: bag '%s' unreadable after %zu messages (%s); playing the %zu frames before "
                "the damage", p_.bag.c_str(), read, e.what(), frames_.size());
    }
    for (const auto& t : ignored) ROS_INFO("fiv_lockstep_player: not playing %s", t.c_str());
    for (const auto& t : image_topics_) {
      const std::string info = t.substr(0, t.rfind('/') + 1) + "camera_info";
      if (!info_topics_.count(info))
        ROS_WARN("fiv_lockstep_player: %s has no %s in the bag: image_proc/rectify will publish nothing for it",
                 t.c_str(), info.c_str());
    }
    if (frames_.empty()) {
      waitForRosout();
      ROS_FATAL("fiv_lockstep_player: bag '%s' holds no sensor_msgs/Image, CompressedImage or CameraInfo",
                p_.bag.c_str());
      return false;
    }
    findIncompleteFrames();
    return true;
  }

  // Frames rectify + the exact-time stereo sync cannot pair: one log line each, with the reason
  // (and the stamp difference when the missing side sits in a neighbouring frame).
  void findIncompleteFrames() {
    auto topicsOf = [this](const std::vector<rosbag::MessageInstance>& msgs) {
      std::set<std::string> s;
      for (const auto& m : msgs) s.insert(m.getDataType() == "sensor_msgs/CameraInfo" ? m.getTopic() : outputTopic(m));
      return s;
    };
    size_t logged = 0;
    for (auto it = frames_.begin(); it != frames_.end(); ++it) {
      const std::set<std::string> present = topicsOf(it->second);
      std::string why = incompleteFrameReason(present, image_topics_, info_topics_);
      if (why.empty()) continue;
      for (auto nb : {std::next(it), it == frames_.begin() ? frames_.end() : std::prev(it)}) {
        if (nb == frames_.end()) continue;
        const std::set<std::string> other = topicsOf(nb->second);
        bool complements = false;  // the neighbour lacks an image this frame has: one pair, two stamps
        for (const auto& t : image_topics_) complements |= present.count(t) && !other.count(t);
        if (!complements) continue;
        for (const auto& t : image_topics_)
          if (!present.count(t) && other.count(t)) {
            char buf[160];
            std::snprintf(buf, sizeof(buf), " (%s is at %.6f, %.1f ms %s: unsynchronized stereo stamps)", t.c_str(),
                          nb->first.toSec(), std::abs((nb->first - it->first).toSec()) * 1e3,
                          nb->first > it->first ? "later" : "earlier");
            why += buf;
          }
      }
      incomplete_[it->first] = why;
      ++logged;
    }
    if (logged)
      ROS_WARN("fiv_lockstep_player: %zu of %zu frames are incomplete (first at %.6f), each logged when reached; %s",
               logged, frames_.size(), incomplete_.begin()->first.toSec(),
               p_.incomplete == "skip" ? "skipped (~incomplete: skip)" : "played anyway (~incomplete: play)");
  }

  // One line per incomplete frame when it is reached (so that listeners of /rosout that start
  // with the launch see it); throttled to 20 lines, then one line every 50.
  void logIncomplete(const ros::Time& stamp) {
    ++incomplete_logged_;
    if (incomplete_logged_ > 20 && incomplete_logged_ % 50) return;
    ROS_ERROR("fiv_lockstep_player: frame %.6f is incomplete: %s; rectify/stereo cannot pair it: %s%s", stamp.toSec(),
              incomplete_.at(stamp).c_str(), p_.incomplete == "skip" ? "skipped" : "played anyway",
              incomplete_logged_ > 20 ? (" (" + std::to_string(incomplete_logged_) + " so far)").c_str() : "");
  }

  void indexMessage(const rosbag::MessageInstance& m, std::set<std::string>* ignored) {
    const std::string& type = m.getDataType();
    ros::Time stamp;
    if (m.getTopic() == "/tf_static" && type == "tf2_msgs/TFMessage") {
      auto tf = m.instantiate<tf2_msgs::TFMessage>();
      for (const auto& t : tf->transforms) {
        bool replaced = false;
        for (auto& have : tf_static_.transforms)
          if (have.child_frame_id == t.child_frame_id) have = t, replaced = true;
        if (!replaced) tf_static_.transforms.push_back(t);
      }
      return;
    } else if (type == "sensor_msgs/Image") {
      stamp = m.instantiate<sensor_msgs::Image>()->header.stamp;
    } else if (type == "sensor_msgs/CompressedImage") {
      stamp = m.instantiate<sensor_msgs::CompressedImage>()->header.stamp;
    } else if (type == "sensor_msgs/CameraInfo") {
      stamp = m.instantiate<sensor_msgs::CameraInfo>()->header.stamp;
    } else {
      ignored->insert(m.getTopic() + " (" + type + ")");
      return;
    }
    if (stamp.isZero()) stamp = m.getTime();
    frames_[stamp].push_back(m);
    if (type != "sensor_msgs/CameraInfo") image_topics_.insert(outputTopic(m));
    else info_topics_.insert(m.getTopic());
  }


  static std::string outputTopic(const rosbag::MessageInstance& m) {
    const std::string& t = m.getTopic();
    const std::string suffix = "/compressed";
    if (m.getDataType() == "sensor_msgs/CompressedImage" && t.size() > suffix.size() &&
        t.compare(t.size() - suffix.size(), suffix.size(), suffix) == 0)
      return t.substr(0, t.size() - suffix.size());
    return t;
  }

  void publishClock(const ros::Time& t) {
    rosgraph_msgs::Clock c;
    c.clock = t;
    clock_pub_.publish(c);
  }

  ros::Publisher& publisherFor(const std::string& topic, bool info) {
    auto it = pubs_.find(topic);
    if (it != pubs_.end()) return it->second;
    ros::Publisher pub = info ? nh_.advertise<sensor_msgs::CameraInfo>(topic, 10)
                              : nh_.advertise<sensor_msgs::Image>(topic, 10);
    return pubs_.emplace(topic, pub).first->second;
  }

  void publishMessage(const rosbag::MessageInstance& m) {
    const std::string& type = m.getDataType();
    if (type == "sensor_msgs/CameraInfo") {
      publisherFor(m.getTopic(), true).publish(m.instantiate<sensor_msgs::CameraInfo>());
    } else if (type == "sensor_msgs/Image") {
      publisherFor(m.getTopic(), false).publish(m.instantiate<sensor_msgs::Image>());
    } else {
      auto in = m.instantiate<sensor_msgs::CompressedImage>();
      auto out = boost::make_shared<sensor_msgs::Image>();
      std::string error;
      if (!decompress(*in, out.get(), &error)) {
        ++decode_errors_;
        ROS_ERROR_THROTTLE(5.0, "fiv_lockstep_player: %s at %.6f: %s; frame published without it", m.getTopic().c_str(),
                           in->header.stamp.toSec(), error.c_str());
        return;
      }
      publisherFor(outputTopic(m), false).publish(out);
    }
  }

  void waitForSubscribers() {
    std::vector<std::string> topics;
    std::istringstream ss(p_.start_topics);
    for (std::string t; ss >> t;) topics.push_back(t);
    if (topics.empty()) topics.assign(image_topics_.begin(), image_topics_.end());
    // An image's camera_info (sibling topic, as image_transport::CameraSubscriber expects) must
    // be connected too, or the first pair cannot be synchronized downstream.
    std::vector<std::pair<std::string, bool>> wait_for;
    for (const auto& t : topics) {
      if (!image_topics_.count(t)) ROS_WARN("fiv_lockstep_player: start topic %s is not in the bag", t.c_str());
      wait_for.emplace_back(t, false);
      const std::string info = t.substr(0, t.rfind('/') + 1) + "camera_info";
      if (info_topics_.count(info)) wait_for.emplace_back(info, true);
    }
    const ros::WallTime deadline = ros::WallTime::now() + ros::WallDuration(p_.subscriber_timeout);
    std::string missing;
    while (ros::ok()) {
      missing.clear();
      for (const auto& t : wait_for)
        if (publisherFor(t.first, t.second).getNumSubscribers() == 0) missing += " " + t.first;
      if (!p_.wait_topic.empty() && ack_sub_.getNumPublishers() == 0) missing += " (no publisher on " + p_.wait_topic + ")";
      if (missing.empty() || ros::WallTime::now() > deadline) break;
      ros::spinOnce();
      ros::WallDuration(0.02).sleep();
    }
    if (!missing.empty())
      ROS_WARN("fiv_lockstep_player: starting after %.1f s without subscribers on:%s", p_.subscriber_timeout,
               missing.c_str());
    const ros::WallTime settle = ros::WallTime::now() + ros::WallDuration(p_.start_delay);
    while (ros::ok() && ros::WallTime::now() < settle) {
      ros::spinOnce();
      ros::WallDuration(0.01).sleep();
    }
  }

  // The progress line, once per ~progress_period (between frames and while waiting for an ack).
  void logProgress() {
    const ros::WallTime now = ros::WallTime::now();
    if (!(p_.progress_period > 0) || now < next_progress_ || started_.isZero()) return;
    next_progress_ = now + ros::WallDuration(p_.progress_period);
    ROS_INFO("fiv_lockstep_player: %s", progressLine(done_, frames_.size(), (now - started_).toSec()).c_str());
  }

  // Whether the next frame must wait for the oldest in flight: the window is full, or (~watch_nodes,
  // frames in flight) a node is down: a frame published into a crashed stage is lost, so while a
  // crash is not over the window is one frame, as with ~max_in_flight 1.
  bool windowFull(size_t in_flight, const ros::Time& newest) {
    if (static_cast<int>(in_flight) >= p_.max_in_flight) return true;
    if (in_flight == 0 || !p_.watch_nodes) return false;
    watch_.poll(newest, p_.timeout);
    return watch_.anyCrashed();
  }

  // True when acked. False on the timeout, or (~watch_nodes) ~recovery_settle s after every node
  // that crashed while this frame was in flight is back (`*crash` = the seconds since the crash),
  // or ~recovery_settle s into the wait while a crashed node is gone (`*gone`, see anyGone();
  // checked at each look at the master, not on every 1 ms turn of the wait).
  bool waitForAck(const ros::Time& stamp, const ros::WallTime& published, double* crash, bool* gone) {
    const ros::WallTime start = ros::WallTime::now();
    const ros::WallTime deadline = start + ros::WallDuration(p_.timeout);
    ros::WallTime next_poll = start, back_at, crashed_at;
    // Published before a crash that an earlier wait saw end (~max_in_flight > 1): lost as well,
    // given up recovery_settle after the recovery or after this wait began, whichever is later.
    if (!last_crash_.isZero() && published <= last_back_) crashed_at = last_crash_, back_at = std::max(last_back_, start);
    bool any_gone = false;  // as of the last look at the master
    *crash = -1.0;
    *gone = false;
    while (ros::ok()) {
      ros::spinOnce();
      if (!latest_ack_.isZero() && latest_ack_ >= stamp) return true;
      const ros::WallTime now = ros::WallTime::now();
      if (now > deadline) return false;
      if (p_.watch_nodes && now >= next_poll) {
        next_poll = now + ros::WallDuration(p_.watch_period);
        watch_.poll(stamp, p_.timeout);
        any_gone = watch_.anyGone(p_.dead_after, p_.recovery_settle);
        if (watch_.anyCrashed()) {
          if (crashed_at.isZero()) crashed_at = std::max(start, watch_.firstCrash());
          back_at = ros::WallTime();
        } else if (!crashed_at.isZero() && back_at.isZero()) {
          back_at = now;
          last_crash_ = crashed_at, last_back_ = now;
        }
      }
      logProgress();
      if (!back_at.isZero() && (now - back_at).toSec() >= p_.recovery_settle) {
        *crash = (now - crashed_at).toSec();
        lost_crash_ = crashed_at;
        return false;
      }
      if (any_gone && (now - start).toSec() >= p_.recovery_settle) {
        *gone = true;
        return false;
      }
      ros::WallDuration(0.001).sleep();
    }
    return false;
  }

  void onAck(const topic_tools::ShapeShifter::ConstPtr& msg) {
    ros::Time stamp;
    std::string error;
    if (!stampFromShapeShifter(*msg, &stamp, &error)) {
      ROS_ERROR_THROTTLE(5.0, "fiv_lockstep_player: cannot read a stamp from %s: %s", p_.wait_topic.c_str(),
                         error.c_str());
      return;
    }
    if (stamp > latest_ack_) latest_ack_ = stamp;
  }

  ros::NodeHandle& nh_;
  PlayerParams p_;
  rosbag::Bag bag_;
  std::map<ros::Time, std::vector<rosbag::MessageInstance>> frames_;
  std::set<std::string> image_topics_, info_topics_;
  tf2_msgs::TFMessage tf_static_;
  std::map<std::string, ros::Publisher> pubs_;
  ros::Publisher clock_pub_, tf_pub_;
  ros::Subscriber ack_sub_;
  ros::Time latest_ack_;
  ros::WallTime last_crash_, last_back_;  // the latest crash a wait saw end, and when all were back
  ros::WallTime lost_crash_, went_on_crash_;  // the crash of the last frame given up; the one a WARN went on after
  size_t decode_errors_ = 0;
  std::map<ros::Time, std::string> incomplete_;  // stamp -> why rectify/stereo cannot pair it
  size_t incomplete_logged_ = 0;
  StageReporter reporter_;
  NodeWatch watch_;
  size_t messages_read_ = 0;            // messages indexed (all topics, /tf_static included)
  std::string reindexed_, reindex_dir_;  // the reindexed copy of a truncated bag, removed at exit
  double reindex_s_ = 0.0;
  ros::WallTime started_, next_progress_;  // progress lines
  size_t done_ = 0;                        // frames before the one in flight (acked, given up or skipped)
};

}  // namespace fiv

namespace {

const char* kSynopsis = R"(usage: rosrun fluid_in_video fiv_lockstep_player _bag:=/abs/file.bag [_wait_topic:=/stamped/topic] [_param:=value ...]
  Plays a contract bag frame by frame (launch/play_bag.launch starts it). Its settings are private ROS
  parameters (~bag, ~wait_topic, ~timeout, ~rate, ~start_topics, ~start_delay, ~subscriber_timeout,
  ~end_delay, ~max_consecutive_timeouts, ~incomplete, ~reindex, ~reindex_dir, ~watch_nodes, ~watch_period,
  ~recovery_settle, ~dead_after, ~progress_period, ~max_in_flight; see docs/bagtools.md), not flags.
Exit status 0 when the bag is done, 1 on a bag it cannot play or a stalled pipeline, 2 on usage.
)";

}  // namespace

int main(int argc, char** argv) {
  ros::init(argc, argv, "fiv_lockstep_player");  // removes the name:=value remappings from argv
  fiv::cli::Parser cli("fiv_lockstep_player", kSynopsis);
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  ros::NodeHandle nh, pnh("~");
  const fiv::PlayerParams params = fiv::loadPlayerParams(pnh);
  const std::string invalid = params.validate();
  if (!invalid.empty()) {
    fiv::waitForRosout();
    ROS_FATAL("fiv_lockstep_player: %s", invalid.c_str());
    fiv::afterFatal();
    return 1;
  }
  fiv::LockstepPlayer player(nh, params);
  const int rc = player.run();
  ros::shutdown();
  return rc;
}
