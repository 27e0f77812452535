#!/usr/bin/env bash
# Builds this repository as the catkin package `nbv_planner` in a throw-away
# workspace, exactly as a user's `catkin_make` would, on top of the ROS
# navigation stack (installed, or built from source by build-navigation.sh),
# then runs its rostests — the real move_base among them — with the standard
# `catkin_make run_tests` and gates on catkin_test_results (`run_tests`
# itself exits 0 even when tests fail).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
CARGO_BIN=$(dirname "$(command -v cargo)")
# pyenv's python3 lacks catkin_pkg: ROS tools run with the system's.
export PATH="/usr/sbin:/usr/bin:/sbin:/bin:$CARGO_BIN"
# Reuse the repository's cargo target dir so catkin does not rebuild Rust from scratch.
export CARGO_TARGET_DIR="$ROOT/target"

if ! rospack find move_base >/dev/null 2>&1; then
  t0=$SECONDS
  setup=$("$ROOT/scripts/build-navigation.sh")
  set +u
  # shellcheck disable=SC1090
  source "$setup"
  set -u
  echo "catkin-test: navigation stack ready ($((SECONDS - t0)) s)"
fi

WS=$(mktemp -d /tmp/nbv_ws.XXXXXX)
trap 'rm -rf "$WS"' EXIT
mkdir -p "$WS/src" "$WS/devel/lib/python3/dist-packages"
ln -s "$ROOT" "$WS/src/nbv_planner"
cd "$WS"
catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release
export ROSCONSOLE_STDOUT_LINE_BUFFERED=1
export ROS_HOME="$WS/ros_home"
# The rviz test's screenshot goes with the test logs.
export NBV_SCREENSHOT="${NBV_TEST_LOG_DIR:-$ROOT/target/test-logs}/rviz.png"
t0=$SECONDS
catkin_make run_tests -DPYTHON_EXECUTABLE=/usr/bin/python3
echo "catkin-test: rostests ran in $((SECONDS - t0)) s"
catkin_test_results --verbose build/test_results
