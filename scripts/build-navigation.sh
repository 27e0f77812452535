#!/usr/bin/env bash
# Builds the parts of the upstream ROS navigation stack that the move_base
# tests need (nav_core, costmap_2d, voxel_grid, base_local_planner, dwa_local_planner, navfn,
# move_base and the two recovery behaviours) from a ros-planning/navigation
# noetic-devel source archive, once, into target/navigation-ws. Debian
# ships no navigation stack; where one is installed the tests use it and
# this script is not called.
#
# The archive: $NBV_NAVIGATION_ARCHIVE. The build is reused while the
# archive's checksum is unchanged. Prints the workspace's setup.bash.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
WS="$ROOT/target/navigation-ws"
ARCHIVE=${NBV_NAVIGATION_ARCHIVE:-}
if [ -z "$ARCHIVE" ] || [ ! -f "$ARCHIVE" ]; then
  cat >&2 <<MSG
build-navigation: the move_base tests need the ROS navigation stack, and none
is installed. Either install it (ROS Noetic: ros-noetic-navigation) or point
NBV_NAVIGATION_ARCHIVE at a source archive of ros-planning/navigation
(noetic-devel), e.g.
  NBV_NAVIGATION_ARCHIVE=/path/to/navigation-noetic.tar.gz make test
MSG
  exit 1
fi
KEY=$(sha256sum "$ARCHIVE" | cut -d' ' -f1)
if [ -f "$WS/.built" ] && [ "$(cat "$WS/.built")" = "$KEY" ]; then
  echo "build-navigation: reusing $WS" >&2
  echo "$WS/devel/setup.bash"
  exit 0
fi
t0=$SECONDS
rm -rf "$WS"
mkdir -p "$WS/src" "$WS/devel/lib/python3/dist-packages"
tar -xzf "$ARCHIVE" -C "$WS/src"
cd "$WS"
PACKAGES="nav_core;costmap_2d;voxel_grid;base_local_planner;dwa_local_planner;navfn;move_base;clear_costmap_recovery;rotate_recovery"
# pyenv's python3 lacks catkin_pkg: ROS tools run with the system's.
PATH="/usr/sbin:/usr/bin:/sbin:/bin" catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 \
  -DCMAKE_BUILD_TYPE=Release -DCATKIN_ENABLE_TESTING=OFF \
  -DCATKIN_WHITELIST_PACKAGES="$PACKAGES" >"$WS/build.log" 2>&1 || {
  tail -n 40 "$WS/build.log" >&2
  echo "build-navigation: catkin_make failed (log: $WS/build.log)" >&2
  exit 1
}
echo "$KEY" >"$WS/.built"
echo "build-navigation: built $PACKAGES in $((SECONDS - t0)) s" >&2
echo "$WS/devel/setup.bash"
