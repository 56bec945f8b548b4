#!/bin/bash
# Environment loader of launch/pipeline_distributed.launch (<machine env-loader="...">): roslaunch
# runs it over ssh on each remote host as `fiv_env_loader.sh roslaunch -c <name> -u <uri> ...`.
# It sets up Debian's ROS (/usr) and this package's build, then runs the command.
#
# Per host, optional ~/.fiv_ros_env (sourced first), e.g.
#   export ROS_IP=192.168.1.20                       # this host's address as the others reach it
#   export FIV_SETUP=/home/me/fluid_in_video/build/devel/setup.bash
# Without FIV_SETUP the build is looked for next to this script (<source>/build*/devel/setup.bash,
# or an install space <prefix>/setup.bash three levels up). Same build path on every host.
[ -f "$HOME/.fiv_ros_env" ] && . "$HOME/.fiv_ros_env"
export PATH=/usr/bin:$PATH                           # Debian's ROS needs /usr/bin/python3
here=$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)
setup=${FIV_SETUP:-}
if [ -z "$setup" ]; then
  for c in "$here"/../build/devel/setup.bash "$here"/../build*/devel/setup.bash "$here"/../../../setup.bash; do
    if [ -f "$c" ]; then setup=$c; break; fi
  done
fi
if [ -z "$setup" ] || [ ! -f "$setup" ]; then
  echo "fiv_env_loader: no setup.bash of the fluid_in_video build on $(hostname) (set FIV_SETUP in ~/.fiv_ros_env)" >&2
  exit 1
fi
# shellcheck disable=SC1090
. "$setup"
if [ $# -eq 0 ]; then
  echo "fiv_env_loader: $(hostname): $setup, ROS_IP=${ROS_IP:-unset} ROS_MASTER_URI=${ROS_MASTER_URI:-unset}"
  exit 0
fi
exec "$@"
