#!/usr/bin/env bash
# `make vendor`: every crate Cargo.lock names, copied into vendor/crates, with
# vendor/cargo-config.toml, the cargo configuration that builds from them.
# With it present, CMakeLists.txt runs cargo with `--offline --config
# vendor/cargo-config.toml`: the catkin build then needs no network (an
# air-gapped robot, a build farm). Run it where crates.io is reachable, then
# carry the whole source tree (vendor/ included) to the offline machine.
# The copy is made again whenever Cargo.lock is newer than it.
set -euo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
cd "$ROOT"
if [ -f vendor/cargo-config.toml ] && [ vendor/cargo-config.toml -nt Cargo.lock ]; then
  echo "vendor: vendor/ is up to date with Cargo.lock"
  exit 0
fi
rm -rf vendor
mkdir -p vendor
# --versioned-dirs: the same crate at two versions side by side. The printed
# configuration names vendor/crates relative to the source tree, which is how
# cargo reads a path in a --config file (relative to the folder above it).
cargo vendor --locked --versioned-dirs vendor/crates >vendor/cargo-config.tmp
mv vendor/cargo-config.tmp vendor/cargo-config.toml
# catkin must not look for packages in there.
touch vendor/CATKIN_IGNORE
echo "vendor: $(find vendor/crates -mindepth 1 -maxdepth 1 | wc -l) crates in vendor/crates ($(du -sh vendor | cut -f1))"
