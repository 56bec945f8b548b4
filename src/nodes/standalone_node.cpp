// Standalone executable for one of our nodelets (the class is a compile definition), loaded
// in-process through nodelet::Loader, as image_pipeline's nodes do: one implementation, two
// ways to run it.
#include <nodelet/loader.h>
#include <ros/ros.h>

int main(int argc, char** argv) {
  ros::init(argc, argv, FIV_NODELET_CLASS, ros::init_options::AnonymousName);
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
