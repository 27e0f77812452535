#!/usr/bin/env bash
# The whole test suite, stage by stage; stops at the first failure.
# Each stage prints its duration; the last line sums the tests that ran.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
LOG_DIR=${NBV_TEST_LOG_DIR:-$ROOT/target/test-logs}
mkdir -p "$LOG_DIR"
SYS_PATH="/usr/sbin:/usr/bin:/sbin:/bin"

passed=0
failed=0
stage() {
  local name=$1; shift
  local t0=$SECONDS
  echo "==> $name"
  if "$@"; then
    echo "==> $name: ok ($((SECONDS - t0)) s)"
  else
    local rc=$?
    echo "==> $name: FAILED ($((SECONDS - t0)) s)"
    echo "$passed passed, $((failed + 1)) failed"
    exit "$rc"
  fi
}

# Adds the counts of cargo's "test result:" lines in a log to the totals.
count_cargo() {
  local counts
  counts=$(awk '/^test result:/ { for (i = 1; i <= NF; i++) { if ($i ~ /^passed;?$/) p += $(i-1); if ($i ~ /^failed;?$/) f += $(i-1) } } END { print p+0, f+0 }' "$1")
  passed=$((passed + ${counts% *}))
  failed=$((failed + ${counts#* }))
}

# Adds the "check NAME: ok|FAILED" lines of a log to the totals.
count_checks() {
  passed=$((passed + $(grep -c '^check .*: ok$' "$1" || true)))
  failed=$((failed + $(grep -c '^check .*: FAILED$' "$1" || true)))
}

# Adds catkin_test_results' "Summary: N tests, E errors, F failures, S skipped".
count_catkin() {
  local counts
  counts=$(awk '/^Summary: [0-9]+ tests/ { n = $2; e = $4; f = $6 } END { print n+0 - e - f, e + f }' "$1")
  passed=$((passed + ${counts% *}))
  failed=$((failed + ${counts#* }))
}

# The ThreadSanitizer run: one test (the plugin test's gtest cases as one),
# passed only with no report.
count_tsan() {
  if grep -q '^tsan-test: 0 ThreadSanitizer report(s), 0 failed' "$1"; then
    passed=$((passed + 1))
  else
    failed=$((failed + 1))
  fi
}

# Runs a command with its output in a log, then counts the log.
logged() {
  local log=$1 counter=$2; shift 2
  "$@" 2>&1 | tee "$LOG_DIR/$log"
  local rc=${PIPESTATUS[0]}
  "$counter" "$LOG_DIR/$log"
  return "$rc"
}

# What the suite needs from outside the repository, checked before anything
# runs: the ROS navigation stack and Move Base Flex (installed, or upstream
# source archives to build them from) and a rosdistro snapshot for the
# offline rosdep checks.
prerequisites() {
  local missing=()
  if ! PATH="$SYS_PATH" rospack find move_base >/dev/null 2>&1 &&
    { [ -z "${NBV_NAVIGATION_ARCHIVE:-}" ] || [ ! -f "$NBV_NAVIGATION_ARCHIVE" ]; }; then
    missing+=("the ROS navigation stack: install it (ROS Noetic: apt install ros-noetic-navigation) or set
    NBV_NAVIGATION_ARCHIVE to a ros-planning/navigation noetic-devel source archive (.tar.gz)")
  fi
  if ! PATH="$SYS_PATH" rospack find mbf_costmap_nav >/dev/null 2>&1 &&
    { [ -z "${NBV_MBF_ARCHIVE:-}" ] || [ ! -f "$NBV_MBF_ARCHIVE" ]; }; then
    missing+=("Move Base Flex: install it (ROS Noetic: apt install ros-noetic-move-base-flex) or set
    NBV_MBF_ARCHIVE to a magazino/move_base_flex noetic source archive (.tar.gz)")
  fi
  if [ -z "${NBV_ROSDISTRO_ARCHIVE:-}" ] || [ ! -f "$NBV_ROSDISTRO_ARCHIVE" ]; then
    missing+=("a rosdistro snapshot for the offline rosdep checks: set NBV_ROSDISTRO_ARCHIVE to a
    ros/rosdistro archive (.tar.gz) holding index-v4.yaml, noetic/ and rosdep/")
  fi
  if [ ${#missing[@]} -gt 0 ]; then
    echo "make test needs, and this machine lacks:" >&2
    printf '  - %s\n' "${missing[@]}" >&2
    echo "e.g. NBV_NAVIGATION_ARCHIVE=/path/navigation-noetic.tar.gz NBV_MBF_ARCHIVE=/path/move_base_flex-noetic.tar.gz NBV_ROSDISTRO_ARCHIVE=/path/rosdistro.tar.gz make test" >&2
    return 1
  fi
  echo "navigation stack: ${NBV_NAVIGATION_ARCHIVE:-installed}; MBF: ${NBV_MBF_ARCHIVE:-installed}; rosdistro: $NBV_ROSDISTRO_ARCHIVE"
}

# Debian ships no navigation stack and no MBF: build upstream move_base and
# MBF for the tests (once; kept in target/navigation-ws and target/mbf-ws)
# unless they are installed.
navigation() {
  if PATH="$SYS_PATH" rospack find move_base >/dev/null 2>&1 &&
    PATH="$SYS_PATH" rospack find mbf_costmap_nav >/dev/null 2>&1; then
    echo "move_base and MBF are installed: using them"
  else
    bash scripts/build-navigation.sh >/dev/null
  fi
}

stage "prerequisites" prerequisites
stage "dependencies" bash scripts/install-deps.sh
stage "Noetic checks (rosdep, package.xml, catkin_lint, Python 3.8, MSRV, CMake 3.16)" \
  logged noetic-checks.log count_checks bash scripts/noetic-checks.sh
stage "cargo fmt --check" cargo fmt --all -- --check
stage "cargo clippy" cargo clippy --workspace --all-targets -- -D warnings
stage "cargo test" logged cargo-test.log count_cargo cargo test --workspace --all-targets
stage "doc tests" logged cargo-doctest.log count_cargo cargo test --workspace --doc
stage "navigation stack and Move Base Flex (upstream)" navigation
stage "catkin_make (CMake 3.16, cargo offline) and rostests" logged catkin.log count_catkin scripts/catkin-test.sh
stage "ThreadSanitizer: the plugin test with the shim instrumented" \
  logged tsan-test.log count_tsan bash scripts/tsan-test.sh
stage "catkin build --install and a rostest from the install space" \
  logged install-test.log count_checks bash scripts/install-test.sh

echo "$passed passed, $failed failed"
