# Sourced by catkin-test.sh and install-test.sh: the environment a catkin
# workspace of this package builds in, as on Ubuntu 20.04 and on a robot
# without network. Sets ROOT and PYTOOLS_*; puts CMake 3.16 first on PATH
# and the system's python3 (pyenv's lacks catkin_pkg) before cargo's; makes
# vendor/ (the crates for an offline build); and sources the navigation
# stack and Move Base Flex, built from source by build-navigation.sh where
# they are not installed.
ROOT=$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)
CARGO_BIN=$(dirname "$(command -v cargo)")
# shellcheck source=scripts/pytools.sh
source "$ROOT/scripts/pytools.sh"
bash "$ROOT/scripts/vendor.sh"
export PATH="$PYTOOLS_CMAKE_BIN:/usr/sbin:/usr/bin:/sbin:/bin:$CARGO_BIN"
echo "$(basename "$0"): $(cmake --version | head -n 1)"
if ! rospack find move_base >/dev/null 2>&1 || ! rospack find mbf_costmap_nav >/dev/null 2>&1; then
  nav_setup=$(bash "$ROOT/scripts/build-navigation.sh")
  set +u
  # shellcheck disable=SC1090
  source "$nav_setup"
  set -u
fi
