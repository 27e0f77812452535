#!/usr/bin/env bash
# navfn, move_base's default global planner, and the planner core on the
# same maps, one after the other on this machine: `nbv families` writes the
# map families (1000 × 1000 cells at 0.05 m), cpp_plugin/bench/navfn_compare.cpp
# (built against the navigation stack, installed or built from source by
# build-navigation.sh) times navfn on them, called by `nbv bench-families`
# on each family just before it times the core on the same files; it
# prints the table with the ratios. Then the
# core's `astar1000` and `baseline1000` criterion benchmarks.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
OUT="$ROOT/target/navfn_compare"
mkdir -p "$ROOT/target"

# navfn's header and library: an installed ROS first, else the source build.
INCLUDE=""
LIBDIR=""
for prefix in /opt/ros/*; do
  if [ -f "$prefix/include/navfn/navfn.h" ]; then
    INCLUDE="$prefix/include"
    LIBDIR="$prefix/lib"
  fi
done
if [ -z "$INCLUDE" ]; then
  bash scripts/build-navigation.sh >/dev/null
  WS="$ROOT/target/navigation-ws"
  INCLUDE=$(dirname "$(dirname "$(find "$WS/src" -path '*/navfn/include/navfn/navfn.h' | head -n 1)")")
  LIBDIR="$WS/devel/lib"
fi
g++ -O2 -std=c++14 -Wall -Wextra -Werror -isystem "$INCLUDE" \
  cpp_plugin/bench/navfn_compare.cpp -L"$LIBDIR" -lnavfn \
  -Wl,--disable-new-dtags,-rpath,"$LIBDIR" -o "$OUT"
cargo build --release --locked -p nbv-cli
MAPS="$ROOT/target/families"
"$ROOT/target/release/nbv" families --out "$MAPS"
uptime
# navfn runs on each family just before the planner does, nine rounds:
# each ratio compares times taken seconds apart (this machine's speed
# moves by half within minutes).
"$ROOT/target/release/nbv" bench-families --maps "$MAPS" --navfn-bin "$OUT" --calls 11 --rounds 9
uptime
# The same with what the shipped move_base configuration adds to the
# paper's parameters on the baseline's path: the elastic band that keeps
# clearance, and the plugins' time budget (read from config/nbv_planner.yaml,
# not restated here).
SHIPPED="$MAPS/shipped.toml"
awk -F': *' '/^(plan_clearance_m|time_budget_ms):/ { print $1 " = " $2 }' \
  config/nbv_planner.yaml > "$SHIPPED"
"$ROOT/target/release/nbv" bench-families --maps "$MAPS" --navfn-bin "$OUT" --calls 11 --rounds 3 \
  --params "$SHIPPED" | sed -n '1,10p'
uptime
cargo bench -p nbv-core --bench planner -- "astar1000|baseline1000"
