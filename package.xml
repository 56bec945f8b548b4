<?xml version="1.0"?>
<package format="3">
  <name>fluid_in_video</name>
  <version>0.1.0</version>
  <description>
    Fluid in Video (Kwatra et al., Eurographics 2008) as a ROS 1 node suite: binocular video of a
    moving scene to closed 3D shapes and velocities, a fluid simulation pushed by the real
    objects, and the fluid rendered back into the video.
  </description>
  <maintainer email="dev@fluid-in-video.invalid">fluid_in_video developers</maintainer>
  <license>GPL-3.0-or-later</license>

  <buildtool_depend>catkin</buildtool_depend>
  <build_depend>message_generation</build_depend>
  <build_export_depend>message_runtime</build_export_depend>
  <exec_depend>message_runtime</exec_depend>

  <!-- Checked against the code by scripts/check_package_xml.py (ctest package_xml). -->
  <depend>roscpp</depend>
  <depend>rosbag</depend>
  <depend>roslib</depend>
  <depend>nodelet</depend>
  <depend>pluginlib</depend>
  <depend>std_msgs</depend>
  <depend>geometry_msgs</depend>
  <depend>sensor_msgs</depend>
  <depend>stereo_msgs</depend>
  <depend>visualization_msgs</depend>
  <depend>diagnostic_msgs</depend>
  <depend>diagnostic_updater</depend>
  <exec_depend>diagnostic_aggregator</exec_depend>
  <depend>tf2</depend>
  <depend>tf2_ros</depend>
  <depend>tf2_eigen</depend>
  <depend>tf2_msgs</depend>
  <depend>rosgraph_msgs</depend>
  <depend>xmlrpcpp</depend>
  <depend>cv_bridge</depend>
  <depend>image_geometry</depend>
  <depend>message_filters</depend>
  <depend>dynamic_reconfigure</depend>
  <depend>interactive_markers</depend>
  <depend>topic_tools</depend>
  <depend>eigen</depend>
  <depend>libpcl-all-dev</depend>
  <depend>libopencv-dev</depend>
  <depend>libopenvdb-dev</depend>
  <depend>tbb</depend>
  <depend>cgal</depend>
  <depend>libmaxflow-dev</depend>
  <depend>boost</depend>
  <depend>libegl-dev</depend>
  <depend>opengl</depend>
  <depend>yaml-cpp</depend>

  <exec_depend>rospy</exec_depend>
  <exec_depend>roslaunch</exec_depend>
  <exec_depend>image_proc</exec_depend>
  <exec_depend>stereo_image_proc</exec_depend>
  <!-- roslaunch's remote machines (launch/pipeline_distributed.launch): Debian's python3-roslaunch only recommends it -->
  <exec_depend>python3-paramiko</exec_depend>
  <exec_depend>rviz</exec_depend>
  <exec_depend>ffmpeg</exec_depend>
  <exec_depend>python3-numpy</exec_depend>
  <exec_depend>python3-opencv</exec_depend>

  <test_depend>rostest</test_depend>
  <test_depend>gtest</test_depend>
  <test_depend>xvfb</test_depend>
  <test_depend>rosnode</test_depend>
  <test_depend>rosgraph</test_depend>
  <test_depend>genpy</test_depend>
  <test_depend>python3-opencv</test_depend>
  <test_depend>python3-rospkg</test_depend>

  <export>
    <nodelet plugin="${prefix}/nodelet_plugins.xml"/>
  </export>
</package>
