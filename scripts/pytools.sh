# Sourced by the test scripts: the Python tools Noetic users have, from PyPI,
# in a virtualenv kept in target/pytools (made again when the pins change).
# Sets PYTOOLS_VENV, and PYTOOLS_CMAKE_BIN: a folder holding only CMake 3.16,
# to put first on PATH without the virtualenv's python3 shadowing the
# system's, which catkin and ament's CMake modules run.
#
# Pinned: the versions the checks were written against. cmake 3.16 is Ubuntu
# 20.04's (3.16.3 there; PyPI's nearest is 3.16.8).
PYTOOLS_PINS="rosdep==0.27.0 catkin-lint==1.6.25 vermin==1.9.2 cmake==3.16.8 catkin-tools==0.9.5"
PYTOOLS_VENV="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)/target/pytools"
PYTOOLS_CMAKE_BIN="$PYTOOLS_VENV/cmake-3.16/bin"
if [ "$(cat "$PYTOOLS_VENV/.pins" 2>/dev/null)" != "$PYTOOLS_PINS" ]; then
  rm -rf "$PYTOOLS_VENV"
  # shellcheck disable=SC2086
  if ! { python3 -m venv "$PYTOOLS_VENV" &&
    "$PYTOOLS_VENV/bin/pip" install -q --disable-pip-version-check $PYTOOLS_PINS; }; then
    echo "pytools: installing $PYTOOLS_PINS from PyPI failed" >&2
    return 1
  fi
  echo "$PYTOOLS_PINS" >"$PYTOOLS_VENV/.pins"
fi
mkdir -p "$PYTOOLS_CMAKE_BIN"
ln -sf "$PYTOOLS_VENV/bin/cmake" "$PYTOOLS_CMAKE_BIN/cmake"
