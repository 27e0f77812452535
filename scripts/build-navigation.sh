#!/usr/bin/env bash
# Builds the upstream ROS packages the move_base and Move Base Flex tests
# need, once, from source archives, where they are not installed (Debian
# ships neither):
#
# - the navigation stack (nav_core, costmap_2d, voxel_grid,
#   base_local_planner, dwa_local_planner, navfn, move_base and the two
#   recovery behaviours) from a ros-planning/navigation noetic-devel archive,
#   $NBV_NAVIGATION_ARCHIVE, into target/navigation-ws;
# - Move Base Flex (mbf_utility, mbf_msgs, mbf_abstract_core,
#   mbf_abstract_nav, mbf_costmap_core, mbf_costmap_nav) from a
#   magazino/move_base_flex noetic archive, $NBV_MBF_ARCHIVE, into
#   target/mbf-ws on top of the first (skipped when MBF is installed or no
#   archive is named).
#
# Each build is reused while its archive's checksum (and, for MBF, the
# navigation build's) is unchanged. Prints the setup.bash to source: the
# last workspace built (it chains the ones below it).
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
NAV_ARCHIVE=${NBV_NAVIGATION_ARCHIVE:-}
MBF_ARCHIVE=${NBV_MBF_ARCHIVE:-}
if [ -z "$NAV_ARCHIVE" ] || [ ! -f "$NAV_ARCHIVE" ]; then
  cat >&2 <<MSG
build-navigation: the move_base tests need the ROS navigation stack, and none
is installed. Either install it (ROS Noetic: ros-noetic-navigation) or point
NBV_NAVIGATION_ARCHIVE at a source archive of ros-planning/navigation
(noetic-devel), e.g.
  NBV_NAVIGATION_ARCHIVE=/path/to/navigation-noetic.tar.gz make test
MSG
  exit 1
fi

# build_ws DIR KEY ARCHIVE PACKAGES [CMAKE_ARGS...]: catkin_make of
# PACKAGES from ARCHIVE in DIR, in the environment sourced so far.
build_ws() {
  local ws=$1 key=$2 archive=$3 packages=$4
  shift 4
  if [ -f "$ws/.built" ] && [ "$(cat "$ws/.built")" = "$key" ]; then
    echo "build-navigation: reusing $ws" >&2
    return
  fi
  local t0=$SECONDS
  rm -rf "$ws"
  mkdir -p "$ws/src" "$ws/devel/lib/python3/dist-packages"
  tar -xzf "$archive" -C "$ws/src"
  # pyenv's python3 lacks catkin_pkg: ROS tools run with the system's.
  (cd "$ws" && PATH="/usr/sbin:/usr/bin:/sbin:/bin" catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 \
    -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=OFF \
    -DCATKIN_WHITELIST_PACKAGES="$packages" "$@" >"$ws/build.log" 2>&1) || {
    tail -n 40 "$ws/build.log" >&2
    echo "build-navigation: catkin_make failed (log: $ws/build.log)" >&2
    exit 1
  }
  echo "$key" >"$ws/.built"
  echo "build-navigation: built $packages in $((SECONDS - t0)) s" >&2
}

source_setup() {
  set +u
  # shellcheck disable=SC1090
  source "$1"
  set -u
}

NAV_WS="$ROOT/target/navigation-ws"
NAV_KEY=$(sha256sum "$NAV_ARCHIVE" | cut -d' ' -f1)
build_ws "$NAV_WS" "$NAV_KEY" "$NAV_ARCHIVE" \
  "nav_core;costmap_2d;voxel_grid;base_local_planner;dwa_local_planner;navfn;move_base;clear_costmap_recovery;rotate_recovery"
SETUP="$NAV_WS/devel/setup.bash"

if [ -n "$MBF_ARCHIVE" ]; then
  if [ ! -f "$MBF_ARCHIVE" ]; then
    echo "build-navigation: NBV_MBF_ARCHIVE=$MBF_ARCHIVE does not exist" >&2
    exit 1
  fi
  source_setup "$SETUP"
  if ! rospack find mbf_costmap_nav >/dev/null 2>&1; then
    MBF_WS="$ROOT/target/mbf-ws"
    MBF_KEY="$(sha256sum "$MBF_ARCHIVE" | cut -d' ' -f1)-$NAV_KEY"
    # MBF 0.4 uses boost::bind's placeholders unqualified, which Boost 1.74
    # (Debian 12) no longer puts in the global namespace by default.
    build_ws "$MBF_WS" "$MBF_KEY" "$MBF_ARCHIVE" \
      "mbf_utility;mbf_msgs;mbf_abstract_core;mbf_abstract_nav;mbf_costmap_core;mbf_costmap_nav" \
      "-DCMAKE_CXX_FLAGS=-DBOOST_BIND_GLOBAL_PLACEHOLDERS -include boost/bind.hpp"
    SETUP="$MBF_WS/devel/setup.bash"
  fi
fi
echo "$SETUP"
