#!/usr/bin/env bash
# What publishing for rviz costs a planning call in the real move_base, on a
# 1000 x 1000 @ 0.05 m full OctoMap (`nbv fine-map`): makePlan with nobody
# listening and with a subscriber on every planner topic, beside the core's
# own call time, for both planners. Needs a sourced workspace holding
# nbv_planner and move_base, and the `nbv` CLI (cargo build --release).
#
#   bash scripts/measure-publish-cost.sh [CALLS]
set -euo pipefail
here="$(cd "$(dirname "$0")/.." && pwd)"
calls="${1:-20}"
map="$here/target/fine1000.ot"
nbv="$here/target/release/nbv"
[ -x "$nbv" ] || (cd "$here" && cargo build --release -p nbv-cli)
[ -f "$map" ] || "$nbv" fine-map --side 1000 --seed 42 --out "$map"
export ROS_HOME="${ROS_HOME:-$(mktemp -d)}"
port=$((20000 + RANDOM % 10000))
for planner in ThresholdPlanner NBVPlanner; do
  echo "== $planner, $calls calls each"
  roslaunch -p "$port" "$here/scripts/measure_publish_cost.launch" map:="$map" planner:="$planner" calls:="$calls" 2>&1 |
    grep -E '^\||measure_publish_cost|ERROR' || true
done
