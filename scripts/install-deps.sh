#!/usr/bin/env bash
# Installs the Debian 12 packages the build and the tests need.
# As root it runs apt-get; otherwise it prints the exact command and stops.
set -euo pipefail

# ROS 1 from Debian (catkin, roscpp, pluginlib, rostest, tf2, messages),
# OctoMap, libclang for bindgen, the C++ toolchain, and rviz under Xvfb with
# imagemagick for the screenshot test.
PACKAGES=(
  ros-core-dev catkin ros-message-generation libroscpp-dev pluginlib-dev
  librostest-dev python3-rostest libtf2-ros-dev libtf2-geometry-msgs-dev
  libnav-msgs-dev libgeometry-msgs-dev libvisualization-msgs-dev libsensor-msgs-dev
  libtopic-tools-dev liboctomap-dev libclang-dev cmake g++ pkg-config libgtest-dev
  rviz xvfb xauth imagemagick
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
