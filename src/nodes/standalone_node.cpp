// Standalone executable for one of our nodelets (the class is a compile definition), loaded
// in-process through nodelet::Loader, as image_pipeline's nodes do: one implementation, two
// ways to run it.
#include "tools/common/cli.h"

#include <nodelet/loader.h>
#include <ros/ros.h>

#include <algorithm>
#include <string>

int main(int argc, char** argv) {
  // Node names may not contain '/': fluid_in_video/Stereo -> fluid_in_video_Stereo.
  std::string name = FIV_NODELET_CLASS;
  std::replace(name.begin(), name.end(), '/', '_');
  ros::init(argc, argv, name, ros::init_options::AnonymousName);  // removes the name:=value remappings
  const std::string exe = std::string(argv[0]).substr(std::string(argv[0]).rfind('/') + 1);
  fiv::cli::Parser cli(exe, "usage: rosrun fluid_in_video " + exe + " [_param:=value ...] [topic:=remapped ...]\n"
                            "  Loads the nodelet " FIV_NODELET_CLASS " in its own process (needs a ROS master); its\n"
                            "  parameters are private ROS parameters (see its launch file and config/*.yaml).\n");
  if (const int rc = cli.parse(argc, argv); rc >= 0) return rc;
  nodelet::Loader loader;
  nodelet::M_string remappings(ros::names::getRemappings());
  nodelet::V_string my_argv(argv + 1, argv + argc);
  if (!loader.load(ros::this_node::getName(), FIV_NODELET_CLASS, remappings, my_argv)) {
    ROS_FATAL("could not load nodelet %s (is the plugin registered in nodelet_plugins.xml?)", FIV_NODELET_CLASS);
    return 1;
  }
  ros::spin();
  return 0;
}
