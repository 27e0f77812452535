#!/usr/bin/env bash
# Builds this repository as the catkin package `nbv_planner` in a throw-away
# workspace, as a ROS Noetic user's `catkin_make` would, on top of the ROS
# navigation stack (installed, or built from source by build-navigation.sh),
# then runs its rostests — the real move_base among them — with the standard
# `catkin_make run_tests` and gates on catkin_test_results (`run_tests`
# itself exits 0 even when tests fail).
#
# The build runs as on Ubuntu 20.04 and on a robot without network: with
# CMake 3.16 (scripts/pytools.sh) and with cargo cut off from crates.io (an
# empty CARGO_HOME, CARGO_NET_OFFLINE=true), building from vendor/
# (scripts/vendor.sh, `make vendor`).
set -euo pipefail
# shellcheck source=scripts/catkin-env.sh
source "$(dirname "$0")/catkin-env.sh"

WS=$(mktemp -d /tmp/nbv_ws.XXXXXX)
trap 'rm -rf "$WS"' EXIT
mkdir -p "$WS/src" "$WS/devel/lib/python3/dist-packages" "$WS/cargo_home"
ln -s "$ROOT" "$WS/src/nbv_planner"
cd "$WS"
# Cargo without network: nothing to fetch from, nothing cached.
CARGO_HOME="$WS/cargo_home" CARGO_NET_OFFLINE=true \
  catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release -DNBV_CARGO_TARGET_DIR="$ROOT/target"
grep -q -- "--offline" build/nbv_planner/CMakeFiles/nbv_rust.dir/build.make ||
  { echo "catkin-test: the build did not run cargo offline" >&2; exit 1; }
export ROSCONSOLE_STDOUT_LINE_BUFFERED=1
export ROS_HOME="$WS/ros_home"
# The rviz test's screenshot goes with the test logs.
export NBV_SCREENSHOT="${NBV_TEST_LOG_DIR:-$ROOT/target/test-logs}/rviz.png"
t0=$SECONDS
CARGO_HOME="$WS/cargo_home" CARGO_NET_OFFLINE=true catkin_make run_tests -DPYTHON_EXECUTABLE=/usr/bin/python3
echo "catkin-test: rostests ran in $((SECONDS - t0)) s"
catkin_test_results --verbose build/test_results
