#!/usr/bin/env bash
# The package as a ROS Noetic user installs it: built with catkin_tools
# (`catkin build`) into an install space, on top of the navigation stack
# and Move Base Flex, then used from the install space alone (only
# install/setup.bash sourced):
#
#   - no installed file names the source tree or the build space;
#   - pluginlib's index (rospack plugins) finds both planners for move_base
#     (nav_core) and for MBF (mbf_costmap_core), and the library each XML
#     names is installed;
#   - the installed nbv tool runs;
#   - a move_base rostest (NBVPlanner on nbv_sim_node with nbv_mapper, the
#     installed sim_demo.launch, the Open world's right start) passes.
#
# Like catkin-test.sh: CMake 3.16, cargo offline from vendor/.
set -euo pipefail
# shellcheck source=scripts/catkin-env.sh
source "$(dirname "$0")/catkin-env.sh"
CATKIN="$PYTOOLS_VENV/bin/catkin"

WS=$(mktemp -d /tmp/nbv_install_ws.XXXXXX)
trap 'rm -rf "$WS"' EXIT
mkdir -p "$WS/src" "$WS/cargo_home"
ln -s "$ROOT" "$WS/src/nbv_planner"
cd "$WS"
t0=$SECONDS
"$CATKIN" init >/dev/null
"$CATKIN" config --install --cmake-args -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release \
  -DCATKIN_ENABLE_TESTING=OFF -DNBV_CARGO_TARGET_DIR="$ROOT/target" >/dev/null
CARGO_HOME="$WS/cargo_home" CARGO_NET_OFFLINE=true "$CATKIN" build --no-status --no-notify nbv_planner
echo "install-test: catkin build --install in $((SECONDS - t0)) s"

failed=0
check() {
  local name=$1; shift
  if "$@"; then echo "check $name: ok"; else echo "check $name: FAILED"; failed=$((failed + 1)); fi
}

# Nothing installed may reach back into the sources or the build. (The
# underlays' paths, which catkin's setup files name, may lie in target/ here:
# the navigation stack's and Move Base Flex's workspaces.)
no_source_paths() {
  local hits
  hits=$(grep -rIo -e "$ROOT[^\"' :;]*" -e "$WS/src[^\"' :;]*" -e "$WS/build[^\"' :;]*" "$WS/install" |
    grep -v -e ":$ROOT/target/navigation-ws" -e ":$ROOT/target/mbf-ws" || true)
  [ -z "$hits" ] || { echo "installed files that name the source tree or the build:"; echo "$hits"; return 1; }
}
check install-no-source-paths no_source_paths

# From here on, the install space alone.
unset ROS_PACKAGE_PATH CMAKE_PREFIX_PATH LD_LIBRARY_PATH PKG_CONFIG_PATH PYTHONPATH ROS_ROOT
set +u
# shellcheck disable=SC1091
source "$WS/install/setup.bash"
set -u
export ROS_HOME="$WS/ros_home" ROSCONSOLE_STDOUT_LINE_BUFFERED=1

plugins() {
  local base xml lib
  # move_base's base class and Move Base Flex's.
  for base in nav_core mbf_costmap_core; do
    xml=$(rospack plugins --attrib=plugin "$base" | awk '$1 == "nbv_planner" { print $2 }')
    echo "install-test: $base plugins of nbv_planner: $xml"
    [[ "$xml" == "$WS/install/"* ]] || { echo "not from the install space"; return 1; }
    grep -q 'name="nbv_planner/NBVPlanner"' "$xml" && grep -q 'name="nbv_planner/ThresholdPlanner"' "$xml" || return 1
    lib=$(sed -n 's/.*library path="\([^"]*\)".*/\1/p' "$xml")
    [ -f "$WS/install/$lib.so" ] || { echo "$WS/install/$lib.so is not installed"; return 1; }
  done
}
check install-pluginlib plugins

tool() {
  rosrun nbv_planner nbv --help | grep -q "nbv" && [ -x "$WS/install/lib/nbv_planner/nbv_mapper" ] &&
    [ -x "$WS/install/lib/nbv_planner/nbv_sim_node" ]
}
check install-nbv-tool tool

# A rostest from the install space: the test node is the source's
# move_base_test.py in a package of its own (tests are not installed).
TP="$WS/test_pkg/nbv_install_test"
mkdir -p "$TP"
cat >"$TP/package.xml" <<XML
<?xml version="1.0"?>
<package format="2"><name>nbv_install_test</name><version>0.0.0</version>
<description>nbv_planner from its install space</description>
<maintainer email="none@nbv-planner.invalid">none</maintainer><license>BSD-3-Clause</license>
<buildtool_depend>catkin</buildtool_depend></package>
XML
install -m 755 "$ROOT/tests/move_base_test.py" "$TP/move_base_test.py"
# It reads the simulator's world offset with nbv_soak.world_offset, from
# ../scripts as in the source tree.
install -D -m 644 "$ROOT/scripts/nbv_soak.py" "$WS/test_pkg/scripts/nbv_soak.py"
cat >"$TP/install.test" <<XML
<launch>
  <include file="\$(find nbv_planner)/launch/sim_demo.launch">
    <arg name="world" value="open"/>
    <arg name="start" value="3,-6,90"/>
    <arg name="planner" value="NBVPlanner"/>
    <arg name="goal" value="none"/>
    <arg name="rviz" value="false"/>
  </include>
  <test test-name="move_base_install" pkg="nbv_install_test" type="move_base_test.py" time-limit="400.0" retry="1">
    <param name="world" value="\$(find nbv_planner)/config/worlds/open.toml"/>
    <param name="goal_tolerance" value="0.5"/>
    <param name="scenario" value="nbv_open"/>
    <param name="planner" value="NBVPlanner"/>
  </test>
</launch>
XML
export ROS_PACKAGE_PATH="$WS/test_pkg:$ROS_PACKAGE_PATH"
rostest_install() {
  local t0=$SECONDS
  local rc=0
  rostest --text "$TP/install.test" >"$WS/rostest.log" 2>&1 || rc=$?
  grep -E "move_base_test:|SUMMARY|RESULT|FAILURE|ERROR|Error" "$WS/rostest.log" | tail -n 20
  echo "install-test: rostest in $((SECONDS - t0)) s"
  # rostest exits 0 when a test fails or its node never starts: only the
  # summary's verdict counts.
  [ "$rc" -eq 0 ] && grep -q "RESULT: SUCCESS" "$WS/rostest.log"
}
check install-move-base-rostest rostest_install
[ "$failed" -eq 0 ]
