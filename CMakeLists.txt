cmake_minimum_required(VERSION 3.10)
project(nbv_planner)

# The planning core is a Cargo workspace (rust/). CMake drives cargo with a
# custom target (Corrosion is not packaged in Debian), so that `catkin_make`
# in a workspace holding this repository builds everything.

find_package(catkin REQUIRED)
catkin_package()

find_program(CARGO_EXECUTABLE cargo HINTS "$ENV{HOME}/.cargo/bin" REQUIRED)
if(DEFINED ENV{CARGO_TARGET_DIR})
  set(NBV_CARGO_TARGET_DIR "$ENV{CARGO_TARGET_DIR}")
else()
  set(NBV_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo")
endif()
set(NBV_RUST_OUT "${NBV_CARGO_TARGET_DIR}/release")

# Always run cargo: it knows best whether anything changed.
add_custom_target(nbv_rust ALL
  COMMAND "${CARGO_EXECUTABLE}" build --release --locked
          --manifest-path "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml"
          --target-dir "${NBV_CARGO_TARGET_DIR}" -p nbv-cli
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}"
  COMMAND "${CMAKE_COMMAND}" -E copy "${NBV_RUST_OUT}/nbv" "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}/nbv"
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
  COMMENT "Building the Rust planner core and the nbv tool with cargo"
  USES_TERMINAL)

# `rosrun nbv_planner nbv ...`
install(PROGRAMS "${NBV_RUST_OUT}/nbv" DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION} OPTIONAL)
