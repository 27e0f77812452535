#!/usr/bin/env bash
# Runs the cargo-fuzz targets of fuzz/ for a given time each.
#   bash scripts/fuzz.sh SECONDS TARGET...
# Needs the nightly toolchain and cargo-fuzz (`cargo install cargo-fuzz`).
# Seeds: maps of the built-in worlds made with `nbv map` (the project's
# mapper, noise-free views), as .ot files and as octomap messages, and the
# core's ASCII scenes as planner inputs. Prints each target's executions
# and coverage at the end.
set -euo pipefail
cd "$(dirname "$0")/.."
seconds=${1:?seconds per target}
shift
command -v cargo-fuzz >/dev/null || { echo "fuzz: cargo-fuzz not installed (cargo install cargo-fuzz)" >&2; exit 1; }
seeds=fuzz/seeds
mkdir -p "$seeds/maps"
nbv=target/release/nbv
[ -x "$nbv" ] || cargo build --release --locked -p nbv-cli
$nbv map --world open --view 3,-6,90 --out "$seeds/maps/open_start.ot" 2>/dev/null
$nbv map --world open --view 3,-6,90 --view 1,-3,120 --view 1,0,90 --out "$seeds/maps/open_walk.ot" 2>/dev/null
$nbv map --world empty --view 0,0,0 --out "$seeds/maps/empty.ot" 2>/dev/null
(cd fuzz && cargo +nightly run --quiet --release --bin make_seeds -- ../$seeds/corpus ../$seeds/maps/*.ot)
for t in "$@"; do
  mkdir -p "fuzz/corpus/$t"
  log="fuzz/artifacts/$t.log"
  mkdir -p fuzz/artifacts
  echo "fuzz: $t for ${seconds}s"
  (cd fuzz && cargo +nightly fuzz run "$t" "corpus/$t" "../$seeds/corpus/$t" -- \
     -max_total_time="$seconds" -rss_limit_mb=4096 -timeout=20 -print_final_stats=1) >"$log" 2>&1 || {
    echo "fuzz: $t FAILED (see $log and fuzz/artifacts/$t/)"; tail -30 "$log"; exit 1; }
  grep -E "^stat::number_of_executed_units|^#[0-9]+.*DONE" "$log" | tail -2
  grep -oE "cov: [0-9]+ ft: [0-9]+" "$log" | tail -1
done
