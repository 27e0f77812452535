#!/usr/bin/env bash
# Checks that the package installs where ROS 1 users are (Ubuntu 20.04 +
# ROS Noetic), with the tools they have, from this Debian machine:
#
#   rosdep-keys     every key package.xml names resolves for ubuntu:focal /
#                   noetic (offline, from a rosdistro snapshot);
#   package-deps    what CMake finds, the build scripts probe, the sources
#                   include and import and the launch/config files start is
#                   declared in package.xml (scripts/check_package_deps.py);
#   catkin-lint     catkin_lint reports no error and no warning;
#   python-3.8      every Python file of the package runs on Python 3.8 (vermin);
#   rust-version    Cargo.toml's rust-version is the newest any locked crate
#                   needs (and the lockfile's format is readable by it);
#   cmake-no-cargo  CMake 3.16 stops at configure time, with a clear message,
#   cmake-old-cargo when cargo is missing or older than rust-version;
#   release-files   LICENSE is the licence package.xml names, and CHANGELOG.rst
#                   (REP 132) has a section for package.xml's version.
#
# Every check runs; each prints "check NAME: ok" or "check NAME: FAILED", and
# the script fails if any did. The tools come from PyPI (scripts/pytools.sh).
# The rosdistro snapshot: $NBV_ROSDISTRO_ARCHIVE (a
# ros/rosdistro archive holding index-v4.yaml, noetic/ and rosdep/).
set -uo pipefail
ROOT=$(cd "$(dirname "$0")/.." && pwd)
# Outside the source tree: a second copy of the package inside it would
# make `roslaunch nbv_planner FILE` find every launch file twice.
WORK=$(mktemp -d /tmp/nbv_noetic_checks.XXXXXX)
trap 'rm -rf "$WORK"' EXIT
# shellcheck source=scripts/pytools.sh
source "$ROOT/scripts/pytools.sh" || exit 1
VENV=$PYTOOLS_VENV

# The package as it would be released: the files git knows (tracked, or new
# and not ignored), without target/, vendor/ and other build output.
PKG=$WORK/nbv_planner
mkdir -p "$PKG"
(cd "$ROOT" && git ls-files -co --exclude-standard -z | xargs -0 -I{} find {} -maxdepth 0 -type f -print0 |
  tar --null -T - -cf -) | tar -xf - -C "$PKG"

# rosdep offline: a sources list of the snapshot's files and a private ROS_HOME.
ARCHIVE=${NBV_ROSDISTRO_ARCHIVE:-}
if [ -z "$ARCHIVE" ] || [ ! -f "$ARCHIVE" ]; then
  echo "noetic-checks: NBV_ROSDISTRO_ARCHIVE must name a rosdistro snapshot (.tar.gz)" >&2
  exit 1
fi
tar -xzf "$ARCHIVE" -C "$WORK"
DISTRO=$(dirname "$(find "$WORK" -maxdepth 3 -name index-v4.yaml | head -n 1)")
mkdir -p "$WORK/sources.list.d"
for f in base python ruby; do echo "yaml file://$DISTRO/rosdep/$f.yaml"; done >"$WORK/sources.list.d/20-default.list"
export ROSDEP_SOURCE_PATH=$WORK/sources.list.d
export ROSDISTRO_INDEX_URL=file://$DISTRO/index-v4.yaml
export ROS_HOME=$WORK/ros_home
ROSDEP=("$VENV/bin/rosdep")
OS=(--os=ubuntu:focal --rosdistro noetic)
"${ROSDEP[@]}" update --include-eol-distros --rosdistro noetic >"$WORK/rosdep-update.log" 2>&1 ||
  { cat "$WORK/rosdep-update.log" >&2; exit 1; }

failed=0
check() {
  local name=$1; shift
  if "$@" >"$WORK/$name.log" 2>&1; then
    echo "check $name: ok"
  else
    sed 's/^/    /' "$WORK/$name.log"
    echo "check $name: FAILED"
    failed=$((failed + 1))
  fi
}

rosdep_keys() {
  local keys
  keys=$("${ROSDEP[@]}" keys --from-paths "$PKG" --ignore-src "${OS[@]}") || return 1
  [ -n "$keys" ] || { echo "no keys"; return 1; }
  # shellcheck disable=SC2086
  "${ROSDEP[@]}" resolve $keys "${OS[@]}"
}

package_deps() {
  "$VENV/bin/python" "$ROOT/scripts/check_package_deps.py" "$PKG" "$DISTRO/noetic/distribution.yaml"
}

catkin_lint_check() {
  # Debian's python tools first (catkin_lint imports catkin_pkg from its venv).
  ROS_DISTRO=noetic "$VENV/bin/catkin_lint" --offline -W1 --strict "$PKG"
}

python_38() {
  local files
  mapfile -t files < <(cd "$PKG" && find . -name '*.py' | sort)
  [ ${#files[@]} -gt 0 ] || { echo "no Python files"; return 1; }
  (cd "$PKG" && "$VENV/bin/vermin" --target=3.8- --violations --no-tips --no-parse-comments "${files[@]}")
}

rust_version() {
  cargo metadata --locked --format-version 1 --manifest-path "$ROOT/Cargo.toml" >"$WORK/metadata.json" || return 1
  "$VENV/bin/python" - "$WORK/metadata.json" "$ROOT/Cargo.toml" "$ROOT/Cargo.lock" <<'PY'
import json, re, sys
meta = json.load(open(sys.argv[1]))
ver = lambda s: tuple(int(x) for x in s.split("."))[:2]
ours = set(meta["workspace_members"])
needs = [(ver(p["rust_version"]), p["name"] + " " + p["version"]) for p in meta["packages"]
         if p.get("rust_version") and p["id"] not in ours]
need, who = max(needs)
declared = re.search(r'^rust-version\s*=\s*"([^"]+)"', open(sys.argv[2]).read(), re.M).group(1)
lock = int(re.search(r"^version\s*=\s*(\d+)", open(sys.argv[3]).read(), re.M).group(1))
# Cargo.lock format 4 is read by cargo 1.78 and later, 3 by 1.53.
lock_needs = {4: (1, 78), 3: (1, 53)}.get(lock, (99, 0))
print("rust-version %s; the locked crates need %d.%d (%s); Cargo.lock v%d needs cargo %d.%d"
      % (declared, need[0], need[1], who, lock, lock_needs[0], lock_needs[1]))
ok = ver(declared) == need and lock_needs <= need
if not ok:
    print("rust-version must be %d.%d: the newest any locked crate declares" % need)
sys.exit(0 if ok else 1)
PY
}

# CMake 3.16, as on Ubuntu 20.04, configuring the package without and with an
# old cargo: it must stop with one message that names the fix.
cmake_configure() {
  local build=$1; shift
  rm -rf "$build" && mkdir -p "$build"
  (cd "$build" && PATH="$PYTOOLS_CMAKE_BIN:/usr/sbin:/usr/bin:/sbin:/bin" cmake -DPYTHON_EXECUTABLE=/usr/bin/python3 \
    -DCATKIN_DEVEL_PREFIX="$build/devel" -DCATKIN_ENABLE_TESTING=OFF "$@" "$PKG")
}
cmake_no_cargo() {
  ! cmake_configure "$WORK/cmake-no-cargo" -DCARGO_EXECUTABLE=CARGO_EXECUTABLE-NOTFOUND >"$WORK/cmake-no-cargo.out" 2>&1
  local rc=$?
  cat "$WORK/cmake-no-cargo.out"
  [ $rc -eq 0 ] && grep -q "cmake version 3.16" <("$VENV/bin/cmake" --version) &&
    grep -q "nbv_planner: cargo not found.*rustup" <(tr -s '[:space:]' ' ' <"$WORK/cmake-no-cargo.out")
}
cmake_old_cargo() {
  local fake=$WORK/old-cargo/cargo
  mkdir -p "$(dirname "$fake")"
  printf '#!/bin/sh\necho "cargo 1.75.0"\n' >"$fake" && chmod +x "$fake"
  ! cmake_configure "$WORK/cmake-old-cargo" -DCARGO_EXECUTABLE="$fake" >"$WORK/cmake-old-cargo.out" 2>&1
  local rc=$?
  cat "$WORK/cmake-old-cargo.out"
  [ $rc -eq 0 ] && grep -q "is cargo 1.75.0; the locked dependencies need [0-9.]*.*rustup" <(tr -s '[:space:]' ' ' <"$WORK/cmake-old-cargo.out")
}

release_files() {
  "$VENV/bin/python" - "$PKG" <<'PY'
import os, sys
from catkin_pkg.changelog import get_changelog_from_path
from catkin_pkg.package import parse_package
root = sys.argv[1]
pkg = parse_package(os.path.join(root, "package.xml"))
text = open(os.path.join(root, "LICENSE")).read()
ok = pkg.licenses == ["BSD-3-Clause"] and "BSD 3-Clause License" in text and "Neither the name" in text
print("package.xml: %s; LICENSE: %s" % (pkg.licenses, text.splitlines()[0]))
versions = [v for v, _, _ in get_changelog_from_path(os.path.join(root, "CHANGELOG.rst"), pkg.name).foreach_version()]
print("package.xml: version %s; CHANGELOG.rst: %s" % (pkg.version, versions))
sys.exit(0 if ok and pkg.version in versions else 1)
PY
}

check rosdep-keys rosdep_keys
check package-deps package_deps
check catkin-lint catkin_lint_check
check python-3.8 python_38
check rust-version rust_version
check cmake-no-cargo cmake_no_cargo
check cmake-old-cargo cmake_old_cargo
check release-files release_files
[ "$failed" -eq 0 ]
