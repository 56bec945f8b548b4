// fluid_in_video/MallocTrim: returns the nodelet manager's freed heap memory to the OS every
// `period` seconds (glibc malloc_trim(0)) and logs the manager's resident memory once per
// `log_period`.
//
// Why (docs/robustness.md, "Live memory"): in a live run the heap in use of fiv_manager is flat,
// but glibc keeps the freed per-frame peaks of completion and the fluid in its 16 arenas, so the
// resident memory rises for minutes to the arenas' high-water mark. malloc_trim(0) gives the whole
// free pages of every arena back (madvise), so the kept memory is bounded by what is freed between
// two trims. Trimming once per period costs a page fault per reused page instead of a map / unmap
// per allocation, which a low mmap threshold would cost (figures in docs/robustness.md).
//
// Load it into the manager whose memory it should trim (it acts on its own process):
//   <node pkg="nodelet" type="nodelet" name="malloc_trim" args="load fluid_in_video/MallocTrim fiv_manager"/>
// Parameters (private):
//   period      (double, 10 s wall)  time between two trims; <= 0 = never trim (only the log)
//   log_period  (double, 60 s wall)  one INFO line: resident memory, heap in use, returned memory
#include <malloc.h>
#include <sys/resource.h>
#include <nodelet/nodelet.h>
#include <pluginlib/class_list_macros.hpp>
#include <ros/ros.h>

#include <algorithm>
#include <chrono>
#include <fstream>
#include <string>

namespace fiv {

namespace {

// VmRSS of this process in kB from /proc/self/status; -1 when unreadable.
long residentKb() {
  std::ifstream status("/proc/self/status");
  std::string key;
  while (status >> key) {
    if (key == "VmRSS:") {
      long kb = -1;
      status >> kb;
      return kb;
    }
    status.ignore(4096, '\n');
  }
  return -1;
}

}  // namespace

class MallocTrimNodelet : public nodelet::Nodelet {
 private:
  void onInit() override {
    ros::NodeHandle& pnh = getPrivateNodeHandle();
    double period = 10.0, log_period = 60.0;
    pnh.param("period", period, period);
    pnh.param("log_period", log_period, log_period);
    if (!(log_period > 0)) {
      NODELET_WARN("malloc_trim: log_period %.3f s is not > 0; using 60 s", log_period);
      log_period = 60.0;
    }
    const bool trim = period > 0;
    // Wall timers: a paused or slowed bag clock must not stop the trimming.
    if (trim) timer_ = pnh.createWallTimer(ros::WallDuration(period), &MallocTrimNodelet::onTrim, this);
    log_timer_ = pnh.createWallTimer(ros::WallDuration(log_period), &MallocTrimNodelet::onLog, this);
    if (trim)
      NODELET_INFO("malloc_trim: returning freed heap memory to the OS every %.1f s, resident memory logged every %.0f s",
                   period, log_period);
    else
      NODELET_INFO("malloc_trim: not trimming (period <= 0), resident memory logged every %.0f s", log_period);
  }

  void onTrim(const ros::WallTimerEvent&) {
    const long before = residentKb();
    const auto t0 = std::chrono::steady_clock::now();
    malloc_trim(0);
    const double ms = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const long after = residentKb();
    if (before >= 0 && after >= 0 && before > after) returned_kb_ += before - after;
    ++trims_;
    trim_ms_ += ms;
    trim_ms_max_ = std::max(trim_ms_max_, ms);
  }

  // Minor page faults of the process so far (each page given back and used again costs one).
  static long minorFaults() {
    rusage ru{};
    return getrusage(RUSAGE_SELF, &ru) == 0 ? ru.ru_minflt : 0;
  }

  void onLog(const ros::WallTimerEvent&) {
    const struct mallinfo2 mi = mallinfo2();
    const long faults = minorFaults();
    NODELET_INFO("malloc_trim: resident %.1f MB, heap in use %.1f MB, free in malloc's arenas %.1f MB (given-back pages "
                 "included); since the last line %d trims returned %.1f MB in %.1f ms (longest %.1f ms), "
                 "%ld minor page faults in the process",
                 residentKb() / 1024.0, mi.uordblks / 1048576.0, mi.fordblks / 1048576.0, trims_, returned_kb_ / 1024.0,
                 trim_ms_, trim_ms_max_, faults - faults_);
    faults_ = faults;
    trims_ = 0;
    returned_kb_ = 0;
    trim_ms_ = trim_ms_max_ = 0;
  }

  ros::WallTimer timer_, log_timer_;
  int trims_ = 0;
  long returned_kb_ = 0, faults_ = minorFaults();
  double trim_ms_ = 0, trim_ms_max_ = 0;
};

}  // namespace fiv

PLUGINLIB_EXPORT_CLASS(fiv::MallocTrimNodelet, nodelet::Nodelet)
