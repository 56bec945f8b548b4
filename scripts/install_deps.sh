#!/usr/bin/env bash
# Installs every Debian package fluid_in_video needs (Debian 12, ROS 1 from Debian).
# Idempotent: when everything is present it only runs dpkg-query and returns in ~1 s.
set -euo pipefail

PACKAGES=(
  build-essential make cmake pkg-config time ccache git ca-certificates
  ros-core-dev catkin libroscpp-dev librosbag-dev python3-rosbag python3-roslaunch
  python3-rostest librostest-dev rosbash python3-rostopic python3-rosnode python3-rosparam
  python3-paramiko  # roslaunch over ssh (pipeline_distributed.launch): python3-roslaunch only recommends it
  python3-rosmsg libtf2-ros-dev libtf2-eigen-dev libtf2-geometry-msgs-dev
  libcv-bridge-dev libimage-transport-dev libimage-geometry-dev image-transport-tools
  libpcl-conversions-dev libpcl-dev libopenvdb-dev libtbb-dev libcgal-dev libgmp-dev libmpfr-dev
  libegl-dev libgles-dev libgl-dev libegl-mesa0 libgl1-mesa-dri libeigen3-dev
  libopencv-dev libopencv-contrib-dev
  libsensor-msgs-dev libstereo-msgs-dev libshape-msgs-dev libvisualization-msgs-dev
  libgeometry-msgs-dev libstd-msgs-dev libdiagnostic-msgs-dev
  libdiagnostic-updater-dev libdiagnostic-aggregator-dev libdiagnostic-aggregator-tools python3-diagnostic-msgs  # /diagnostics, config/diagnostics.yaml
  ros-message-generation ros-message-runtime libmessage-filters-dev
  libgtest-dev googletest python3-rospkg python3-catkin-pkg
  rviz xvfb python3-numpy python3-opencv python3-cv-bridge
  libnodeletlib-dev libnodelet-dev libnodeletlib-tools python3-nodelet
  libmaxflow-dev libboost-graph-dev ros-stereo-image-proc libstereo-image-proc-dev
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  libinteractive-markers-dev python3-visualization-msgs ros-image-proc libimage-proc-dev libtopic-tools-dev topic-tools
  ffmpeg imagemagick mesa-utils libyaml-cpp-dev
  # package.xml's depends that the lines above got only as dependencies of others
  pluginlib-dev libtf2-dev libtf2-msgs-dev libros-rosgraph-msgs-dev libxmlrpcpp-dev libroslib-dev
  libboost-program-options-dev python3-rospy python3-rosgraph python3-rosgraph-msgs python3-roslib python3-genpy
  python3-std-msgs python3-sensor-msgs python3-geometry-msgs
  libdiagnostic-updater-dev libdiagnostic-aggregator-dev libdiagnostic-aggregator-tools python3-diagnostic-msgs
)

missing=()
for p in "${PACKAGES[@]}"; do
  if ! dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed"; then
    missing+=("$p")
  fi
done

if [ ${#missing[@]} -eq 0 ]; then
  echo "install_deps: all ${#PACKAGES[@]} packages present"
  exit 0
fi

echo "install_deps: installing ${#missing[@]} packages: ${missing[*]}"
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
export DEBIAN_FRONTEND=noninteractive
$SUDO apt-get update -qq
$SUDO apt-get install -y -qq --no-install-recommends "${missing[@]}"
echo "install_deps: done"
