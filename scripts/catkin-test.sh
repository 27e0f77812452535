#!/usr/bin/env bash
# Builds this repository as the catkin package `nbv_planner` in a throw-away
# workspace, exactly as a user's `catkin_make` would, then runs its tests and
# gates on catkin_test_results (`catkin_make run_tests` exits 0 even when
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
catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release
catkin_make run_tests -DPYTHON_EXECUTABLE=/usr/bin/python3
catkin_test_results --verbose build/test_results
