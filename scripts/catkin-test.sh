#!/usr/bin/env bash
# Builds this repository as the catkin package `nbv_planner` in a throw-away
# workspace, exactly as a user's `catkin_make` would, then runs its rostests
# and gates on catkin_test_results (`catkin_make run_tests` exits 0 even when
# tests fail).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CARGO_BIN=$(dirname "$(command -v cargo)")
WS=$(mktemp -d /tmp/nbv_ws.XXXXXX)
trap 'rm -rf "$WS"' EXIT
mkdir -p "$WS/src" "$WS/devel/lib/python3/dist-packages"
ln -s "$ROOT" "$WS/src/nbv_planner"
cd "$WS"
# pyenv's python3 lacks catkin_pkg: ROS tools run with the system's.
export PATH="/usr/sbin:/usr/bin:/sbin:/bin:$CARGO_BIN"
# Reuse the repository's cargo target dir so catkin does not rebuild Rust from scratch.
export CARGO_TARGET_DIR="$ROOT/target"

# pluginlib finds nav_core::BaseGlobalPlanner plugins through the packages
# that depend on nav_core, and Debian has no nav_core. Where it is missing,
# the workspace gets a stand-in nav_core package made of our interface-
# identical fallback headers, so that the plugin builds against a nav_core
# package and pluginlib finds it, as in a Noetic workspace.
if ! rospack find nav_core >/dev/null 2>&1; then
  mkdir -p "$WS/src/nav_core"
  cp -r "$ROOT/cpp_plugin/fallback/include" "$WS/src/nav_core/"
  cat > "$WS/src/nav_core/package.xml" <<'XML'
<?xml version="1.0"?>
<package format="2">
  <name>nav_core</name>
  <version>1.17.0</version>
  <description>Stand-in for tests: the interface-identical nav_core headers of nbv_planner.</description>
  <maintainer email="nobody@example.com">nobody</maintainer>
  <license>BSD</license>
  <buildtool_depend>catkin</buildtool_depend>
  <depend>geometry_msgs</depend>
</package>
XML
  cat > "$WS/src/nav_core/CMakeLists.txt" <<'CMAKE'
cmake_minimum_required(VERSION 3.10)
project(nav_core)
find_package(catkin REQUIRED COMPONENTS geometry_msgs)
catkin_package(INCLUDE_DIRS include CATKIN_DEPENDS geometry_msgs)
CMAKE
fi

catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release
export ROSCONSOLE_STDOUT_LINE_BUFFERED=1
export ROS_HOME="$WS/ros_home"
# rviz renders on a virtual screen (llvmpipe); the screenshot goes with the test logs.
export NBV_SCREENSHOT="${NBV_TEST_LOG_DIR:-$ROOT/target/test-logs}/rviz.png"
DISPLAY_NUM=$((90 + RANDOM % 100))
Xvfb ":$DISPLAY_NUM" -screen 0 1280x800x24 -nolisten tcp >/dev/null 2>&1 &
XVFB_PID=$!
trap 'kill $XVFB_PID 2>/dev/null; rm -rf "$WS"' EXIT
export DISPLAY=":$DISPLAY_NUM"
export LIBGL_ALWAYS_SOFTWARE=1
catkin_make run_tests -DPYTHON_EXECUTABLE=/usr/bin/python3
catkin_test_results --verbose build/test_results
