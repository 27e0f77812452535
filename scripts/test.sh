#!/usr/bin/env bash
# The whole test suite, stage by stage; stops at the first failure.
# Each stage prints its duration; the last line sums the tests that ran.
set -euo pipefail
cd "$(dirname "$0")/.."
ROOT=$(pwd)
LOG_DIR=${NBV_TEST_LOG_DIR:-$ROOT/target/test-logs}
mkdir -p "$LOG_DIR"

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

rust_tests() {
  cargo test --workspace --all-targets 2>&1 | tee "$LOG_DIR/cargo-test.log"
  local rc=${PIPESTATUS[0]}
  count_cargo "$LOG_DIR/cargo-test.log"
  return "$rc"
}

doc_tests() {
  cargo test --workspace --doc 2>&1 | tee "$LOG_DIR/cargo-doctest.log"
  local rc=${PIPESTATUS[0]}
  count_cargo "$LOG_DIR/cargo-doctest.log"
  return "$rc"
}

catkin_tests() {
  scripts/catkin-test.sh 2>&1 | tee "$LOG_DIR/catkin.log"
  local rc=${PIPESTATUS[0]}
  # catkin_test_results: "Summary: N tests, E errors, F failures, S skipped"
  local counts
  counts=$(awk '/^Summary: [0-9]+ tests/ { n = $2; e = $4; f = $6 } END { print n+0 - e - f, e + f }' "$LOG_DIR/catkin.log")
  passed=$((passed + ${counts% *}))
  failed=$((failed + ${counts#* }))
  return "$rc"
}

stage "dependencies" scripts/install-deps.sh
stage "cargo fmt --check" cargo fmt --all -- --check
stage "cargo clippy" cargo clippy --workspace --all-targets -- -D warnings
stage "cargo test" rust_tests
stage "doc tests" doc_tests
# Debian ships no navigation stack: build upstream move_base for the tests
# (once; kept in target/navigation-ws) unless one is installed.
navigation() {
  if PATH="/usr/sbin:/usr/bin:/sbin:/bin" rospack find move_base >/dev/null 2>&1; then
    echo "move_base is installed: using it"
  else
    scripts/build-navigation.sh >/dev/null
  fi
}
stage "navigation stack (upstream move_base)" navigation
stage "catkin build and tests" catkin_tests

echo "$passed passed, $failed failed"
