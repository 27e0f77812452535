#!/usr/bin/env bash
# The endurance run (`make soak`, SOAK_SECONDS, an hour by default): builds
# the package in a throw-away catkin workspace, then runs the real move_base
# on nbv_sim_node with random goals (scripts/nbv_soak.py) in both built-in
# worlds, high noise, with each planner — a quarter of the time each — and
# prints the account (scripts/soak_report.py): every goal reached or, when
# really unreachable, aborted; resident memory after warm-up and at the end;
# planning-call times per quarter. Then the fault suite, each case once
# (tests/faults_test.py: camera and tf silences, malformed inputs, a goal
# storm, a goal in a wall, localisation jumps, time jumping back, a map
# flood), one row each. Fails if a goal is lost, memory grows, call times
# drift or a fault case fails.
#
#   bash scripts/soak.sh [SECONDS]
set -euo pipefail
seconds="${1:-3600}"
# shellcheck source=scripts/catkin-env.sh
source "$(dirname "$0")/catkin-env.sh"
WS=$(mktemp -d /tmp/nbv_soak_ws.XXXXXX)
trap 'rm -rf "$WS"' EXIT
mkdir -p "$WS/src" "$WS/cargo_home"
ln -s "$ROOT" "$WS/src/nbv_planner"
cd "$WS"
CARGO_HOME="$WS/cargo_home" CARGO_NET_OFFLINE=true \
  catkin_make -DPYTHON_EXECUTABLE=/usr/bin/python3 -DCMAKE_BUILD_TYPE=Release -DNBV_CARGO_TARGET_DIR="$ROOT/target" >"$WS/build.log" 2>&1 ||
  { tail -n 40 "$WS/build.log"; exit 1; }
set +u
# shellcheck disable=SC1091
source "$WS/devel/setup.bash"
set -u
export ROS_HOME="$WS/ros_home" ROSCONSOLE_STDOUT_LINE_BUFFERED=1
out_dir="${NBV_SOAK_DIR:-$ROOT/target/soak}"
mkdir -p "$out_dir"
out="$out_dir/soak.jsonl"
rm -f "$out"
# world, start, planner, mapping range: the Open world's right start and
# the Room's first. The threshold planner maps to
# 3.5 m (B3.5): on a 7 m map (B7) far, noisy hits above its single threshold
# close the Room's doorways, and B7 then declares reachable goals
# unreachable -- the baseline's known failure that the NBV planner exists to
# avoid (docs/RESULTS.md), not a fault of the stack this run soaks.
configs=("open 3,-6,90 NBVPlanner 7.0" "open 3,-6,90 ThresholdPlanner 3.5"
         "room 0,-6,90 NBVPlanner 7.0" "room 0,-6,90 ThresholdPlanner 3.5")
each=$((seconds / ${#configs[@]}))
port=$((20000 + RANDOM % 10000))
for c in "${configs[@]}"; do
  read -r world start planner range <<<"$c"
  echo "soak: $world, $planner, map range $range m, $each s"
  t0=$SECONDS
  log="$out_dir/$world-$planner.log"
  roslaunch -p "$port" "$ROOT/scripts/soak.launch" world:="$world" start:="$start" planner:="$planner" max_range:="$range" \
    >"$log" 2>&1 &
  launch=$!
  # The soak node needs the master (and waits itself for move_base).
  for _ in $(seq 60); do
    ROS_MASTER_URI="http://localhost:$port" rosnode list >/dev/null 2>&1 && break
    sleep 1
  done
  ROS_MASTER_URI="http://localhost:$port" python3 "$ROOT/scripts/nbv_soak.py" __name:=nbv_soak \
    _world:="$ROOT/config/worlds/$world.toml" _seconds:="$each" _label:="$world $planner ${range} m" \
    _outcome_topic:="/move_base/$planner/outcome" _out:="$out" >"${log%.log}.soak.log" 2>&1 || true
  kill -INT "$launch" 2>/dev/null || true
  wait "$launch" 2>/dev/null || true
  { grep -a "^nbv_soak: goal" "${log%.log}.soak.log" || true; } | sed 's/^nbv_soak: /  /' | tail -n 3
  echo "soak: $world, $planner done in $((SECONDS - t0)) s"
done
faults="$out_dir/faults.jsonl"
rm -f "$faults"
for suite in move_base_faults move_base_faults_clock move_base_faults_map_flood; do
  echo "soak: $suite"
  t0=$SECONDS
  rostest --text nbv_planner "$suite.test" out:="$faults" >"$out_dir/$suite.log" 2>&1 || true
  echo "soak: $suite done in $((SECONDS - t0)) s"
done
python3 "$ROOT/scripts/soak_report.py" "$out" --faults "$faults" | tee "$out_dir/soak.md"
