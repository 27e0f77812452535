#!/usr/bin/env bash
# Installs the Debian 12 packages the build and the tests need.
# As root it runs apt-get; otherwise it prints the exact command and stops.
set -euo pipefail

# ROS 1 from Debian (catkin, roscpp, pluginlib, rostest, tf2, messages),
# OctoMap, libclang for bindgen, the C++ toolchain, rviz under Xvfb with
# imagemagick for the screenshot test, and what the navigation stack needs.
PACKAGES=(
  ros-core-dev catkin ros-message-generation libroscpp-dev pluginlib-dev
  librostest-dev python3-rostest libtf2-ros-dev libtf2-geometry-msgs-dev
  libnav-msgs-dev libgeometry-msgs-dev libvisualization-msgs-dev libsensor-msgs-dev
  libtopic-tools-dev liboctomap-dev libclang-dev cmake g++ pkg-config libgtest-dev
  rviz xvfb xauth imagemagick
  # The move_base tests read the worlds' TOML on Python 3.8 too (no tomllib);
  # the Noetic checks make a virtualenv of PyPI tools.
  python3-toml python3-venv
  # The upstream navigation stack (nav_core, costmap_2d, base_local_planner,
  # navfn, move_base, recoveries) built from source for the move_base tests,
  # and the action client of nbv_send_goal.py and the tests.
  libdynamic-reconfigure-config-init-mutex-dev python3-dynamic-reconfigure
  liblaser-geometry-dev libangles-dev python3-angles libmap-msgs-dev
  python3-map-msgs libmove-base-msgs-dev python3-move-base-msgs
  libtf2-sensor-msgs-dev libtf-dev python3-tf python3-actionlib python3-tf2-ros
  libbullet-dev libyaml-cpp-dev python3-numpy libsdl-image1.2-dev libsdl1.2-dev
  # Move Base Flex, built from source for its tests, on top of the above.
  libstd-srvs-dev python3-std-srvs libactionlib-dev
)

missing=()
for p in "${PACKAGES[@]}"; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ ${#missing[@]} -eq 0 ]; then
  echo "install-deps: all ${#PACKAGES[@]} Debian packages present"
  exit 0
fi
cmd="apt-get install -y ${missing[*]}"
if [ "$(id -u)" -ne 0 ]; then
  echo "install-deps: missing packages; run as root:" >&2
  echo "  apt-get update && $cmd" >&2
  exit 1
fi
echo "install-deps: installing ${missing[*]}"
export DEBIAN_FRONTEND=noninteractive
apt-get update -qq
# shellcheck disable=SC2086
apt-get install -y -qq ${missing[*]} >/dev/null
echo "install-deps: done"
