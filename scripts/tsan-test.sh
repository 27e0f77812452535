#!/usr/bin/env bash
# The plugin test (tests/plugin.test: the plugins loaded through pluginlib,
# among them a test that plans, reconfigures, serves ~make_plan and takes
# new maps at once) built with ThreadSanitizer in a throw-away workspace.
# Fails on any ThreadSanitizer report as well as on a failed test. The Rust
# core is not instrumented: what is checked is the C++ shim's own state.
set -euo pipefail
# shellcheck source=scripts/catkin-env.sh
source "$(dirname "$0")/catkin-env.sh"

WS=$(mktemp -d /tmp/nbv_tsan.XXXXXX)
trap '[ -n "${NBV_KEEP_WS:-}" ] || rm -rf "$WS"' EXIT
mkdir -p "$WS/src" "$WS/cargo_home"
ln -s "$ROOT" "$WS/src/nbv_planner"
cd "$WS"
CARGO_HOME="$WS/cargo_home" CARGO_NET_OFFLINE=true \
  catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=RelWithDebInfo \
  -DNBV_CARGO_TARGET_DIR="$ROOT/target" -DNBV_SANITIZE=thread nbv_planner_plugins nbv_plugin_test >/dev/null
# shellcheck disable=SC1091
source devel/setup.bash
export ROSCONSOLE_STDOUT_LINE_BUFFERED=1 ROS_HOME="$WS/ros_home"
log="$WS/tsan.log"
export TSAN_OPTIONS="log_path=$WS/tsan second_deadlock_stack=1 suppressions=$ROOT/tests/tsan.supp"
rc=0
rostest --text nbv_planner plugin.test >"$log" 2>&1 || rc=$?
grep -a -E '^\[ *(OK|FAILED|PASSED) *\]|tests? from' "$log" || true
reports=$(cat "$WS"/tsan.* 2>/dev/null | grep -c '^WARNING: ThreadSanitizer' || true)
if [ "$reports" -gt 0 ]; then
  cat "$WS"/tsan.* | head -n 150 || true
fi
failed=$(grep -a -c '^\[  FAILED  \]' "$log" || true)
echo "tsan-test: $reports ThreadSanitizer report(s), $failed failed test line(s), rostest status $rc"
[ "$reports" -eq 0 ] && [ "$failed" -eq 0 ] && [ "$rc" -eq 0 ] && grep -aq '^\[  PASSED  \]' "$log"
