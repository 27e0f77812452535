# 3.16: Ubuntu 20.04's CMake, the oldest the package is built with in the
# tests (scripts/noetic-checks.sh); 3.13 would do for target_link_options.
cmake_minimum_required(VERSION 3.16)
project(nbv_planner)

# The planning core is a Cargo workspace (rust/). CMake drives cargo with a
# custom target (Corrosion is not packaged in Debian), so that `catkin_make`
# in a workspace holding this repository builds everything: the `nbv` tool,
# the C ABI staticlib with its cbindgen header, and the move_base plugins.

set(ROS_DEPS roscpp pluginlib tf2 tf2_ros tf2_geometry_msgs geometry_msgs nav_msgs sensor_msgs std_msgs rosgraph_msgs visualization_msgs topic_tools dynamic_reconfigure)
find_package(catkin REQUIRED COMPONENTS ${ROS_DEPS})
find_package(octomap REQUIRED)

# nav_core where a navigation stack is installed; otherwise our
# interface-identical declaration (Debian ships no nav_core). nav_core's
# own header includes costmap_2d's, so with nav_core comes costmap_2d,
# which the use_costmap_obstacles option reads: required, never silently
# left out.
find_package(nav_core QUIET)
if(nav_core_FOUND)
  message(STATUS "nbv_planner: building against nav_core from ${nav_core_DIR}")
  find_package(costmap_2d REQUIRED)
  set(NAV_CORE_INCLUDE ${nav_core_INCLUDE_DIRS} ${costmap_2d_INCLUDE_DIRS})
else()
  message(STATUS "nbv_planner: nav_core not found; using cpp_plugin/fallback/include (no use_costmap_obstacles)")
  set(NAV_CORE_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/cpp_plugin/fallback/include)
endif()

# A plugin package: move_base loads the library through pluginlib and
# nothing links against it, so it exports no headers or libraries.
catkin_package(CATKIN_DEPENDS ${ROS_DEPS})

# Cargo, at least as new as the workspace's rust-version (Cargo.toml, the one
# place that says it). Ubuntu 20.04's own cargo (1.75) is older: a ROS Noetic
# user installs Rust with rustup. Checked here so that a missing or old cargo
# is one clear message at configure time, not a failure deep in the build.
file(STRINGS "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml" NBV_RUST_VERSION_LINE REGEX "^rust-version *=")
string(REGEX MATCH "[0-9]+\\.[0-9]+(\\.[0-9]+)?" NBV_RUST_MSRV "${NBV_RUST_VERSION_LINE}")
set(NBV_RUSTUP_HINT "Install Rust ${NBV_RUST_MSRV} or newer with rustup (https://rustup.rs: curl --proto '=https' --tlsv1.2 -sSf https://sh.rustup.rs | sh), then `source ~/.cargo/env` before building, or point -DCARGO_EXECUTABLE=/path/to/cargo at a new enough cargo.")
find_program(CARGO_EXECUTABLE cargo)
if(NOT CARGO_EXECUTABLE)
  message(FATAL_ERROR "nbv_planner: cargo not found. ${NBV_RUSTUP_HINT}")
endif()
execute_process(COMMAND "${CARGO_EXECUTABLE}" --version
  OUTPUT_VARIABLE NBV_CARGO_VERSION_OUT ERROR_QUIET OUTPUT_STRIP_TRAILING_WHITESPACE
  RESULT_VARIABLE NBV_CARGO_VERSION_RC)
string(REGEX MATCH "[0-9]+\\.[0-9]+\\.[0-9]+" NBV_CARGO_VERSION "${NBV_CARGO_VERSION_OUT}")
if(NOT NBV_CARGO_VERSION_RC EQUAL 0 OR NOT NBV_CARGO_VERSION)
  message(FATAL_ERROR "nbv_planner: `${CARGO_EXECUTABLE} --version` failed. ${NBV_RUSTUP_HINT}")
endif()
if(NBV_CARGO_VERSION VERSION_LESS NBV_RUST_MSRV)
  message(FATAL_ERROR "nbv_planner: ${CARGO_EXECUTABLE} is cargo ${NBV_CARGO_VERSION}; the locked dependencies need ${NBV_RUST_MSRV}. ${NBV_RUSTUP_HINT}")
endif()
message(STATUS "nbv_planner: cargo ${NBV_CARGO_VERSION} (${CARGO_EXECUTABLE}), rust-version ${NBV_RUST_MSRV}")

set(NBV_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo" CACHE PATH "cargo's target directory for the Rust core")
set(NBV_RUST_OUT "${NBV_CARGO_TARGET_DIR}/release")
# The cbindgen headers, copied out of cargo's target directory.
set(NBV_HEADER_DIR "${CMAKE_CURRENT_BINARY_DIR}/include")
file(MAKE_DIRECTORY "${NBV_HEADER_DIR}/nbv_planner")
set(NBV_FFI_LIB "${NBV_RUST_OUT}/libnbv_planner_ffi.a")
set(NBV_FFI_HEADER "${NBV_HEADER_DIR}/nbv_planner/nbv_planner_ffi.h")
set(NBV_SIM_FFI_LIB "${NBV_RUST_OUT}/libnbv_sim_ffi.a")
set(NBV_SIM_FFI_HEADER "${NBV_HEADER_DIR}/nbv_planner/nbv_sim_ffi.h")
set(NBV_TOOL "${NBV_RUST_OUT}/nbv")

# The source tree by its real path: a workspace's src/ often holds a symlink
# to a clone, and cargo keys its build cache by the manifest's path, so every
# workspace on one clone shares one build.
get_filename_component(NBV_SOURCE_DIR "${CMAKE_CURRENT_SOURCE_DIR}" REALPATH)
# An offline build: `make vendor` puts every locked crate in vendor/ with a
# cargo configuration that uses it; with it present cargo never touches the
# network (an air-gapped robot, a build farm).
set(NBV_CARGO_OFFLINE)
if(EXISTS "${NBV_SOURCE_DIR}/vendor/cargo-config.toml")
  message(STATUS "nbv_planner: building the Rust core offline from vendor/")
  set(NBV_CARGO_OFFLINE --offline --config "${NBV_SOURCE_DIR}/vendor/cargo-config.toml")
endif()

# Always run cargo: it knows best whether anything changed.
add_custom_target(nbv_rust ALL
  COMMAND "${CARGO_EXECUTABLE}" build --release --locked ${NBV_CARGO_OFFLINE}
          --manifest-path "${NBV_SOURCE_DIR}/Cargo.toml"
          --target-dir "${NBV_CARGO_TARGET_DIR}" -p nbv-cli -p nbv-ffi -p nbv-sim-ffi
  # The cbindgen headers, from beside the libraries (only when they changed,
  # so that an unchanged ABI rebuilds no C++).
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${NBV_HEADER_DIR}/nbv_planner"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${NBV_RUST_OUT}/include/nbv_planner_ffi.h" "${NBV_FFI_HEADER}"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${NBV_RUST_OUT}/include/nbv_sim_ffi.h" "${NBV_SIM_FFI_HEADER}"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}"
  COMMAND "${CMAKE_COMMAND}" -E copy "${NBV_TOOL}" "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}/nbv"
  BYPRODUCTS ${NBV_FFI_LIB} ${NBV_FFI_HEADER} ${NBV_SIM_FFI_LIB} ${NBV_SIM_FFI_HEADER} ${NBV_TOOL}
  WORKING_DIRECTORY "${NBV_SOURCE_DIR}"
  COMMENT "Building the Rust planner core, its C ABI and the nbv tool with cargo"
  USES_TERMINAL)

# The Rust staticlib and what it needs at link time (its C++ OctoMap wrapper
# and Rust's std: `cargo rustc --print native-static-libs`).
add_library(nbv_planner_ffi STATIC IMPORTED GLOBAL)
set_target_properties(nbv_planner_ffi PROPERTIES
  IMPORTED_LOCATION ${NBV_FFI_LIB}
  INTERFACE_INCLUDE_DIRECTORIES ${NBV_HEADER_DIR}
  INTERFACE_LINK_LIBRARIES "${OCTOMAP_LIBRARIES};stdc++;pthread;dl;m;rt;util")
add_dependencies(nbv_planner_ffi nbv_rust)
# The simulator's C ABI: a staticlib of its own, so that the plugin never
# links the simulator.
add_library(nbv_sim_ffi STATIC IMPORTED GLOBAL)
set_target_properties(nbv_sim_ffi PROPERTIES
  IMPORTED_LOCATION ${NBV_SIM_FFI_LIB}
  INTERFACE_INCLUDE_DIRECTORIES ${NBV_HEADER_DIR}
  INTERFACE_LINK_LIBRARIES "${OCTOMAP_LIBRARIES};stdc++;pthread;dl;m;rt;util")
add_dependencies(nbv_sim_ffi nbv_rust)
# The C ABI's header alone (its types), for code that calls the core only
# through the plugin library: the MBF front-end.
add_library(nbv_planner_ffi_header INTERFACE IMPORTED GLOBAL)
set_target_properties(nbv_planner_ffi_header PROPERTIES INTERFACE_INCLUDE_DIRECTORIES ${NBV_HEADER_DIR})

add_library(nbv_planner_plugins cpp_plugin/src/planner_shim.cpp cpp_plugin/src/shim_parameters.cpp cpp_plugin/src/shim_rviz.cpp)
target_include_directories(nbv_planner_plugins PRIVATE cpp_plugin/include)
target_include_directories(nbv_planner_plugins SYSTEM PRIVATE ${NAV_CORE_INCLUDE} ${catkin_INCLUDE_DIRS})
target_compile_options(nbv_planner_plugins PRIVATE -Wall -Wextra)
target_compile_features(nbv_planner_plugins PRIVATE cxx_std_14)
target_link_libraries(nbv_planner_plugins nbv_planner_ffi ${catkin_LIBRARIES})
if(nav_core_FOUND)
  target_compile_definitions(nbv_planner_plugins PRIVATE NBV_HAVE_COSTMAP_2D)
  target_link_libraries(nbv_planner_plugins ${costmap_2d_LIBRARIES})
endif()
# Keep the Rust symbols out of the plugin's dynamic symbol table.
target_link_options(nbv_planner_plugins PRIVATE -Wl,--exclude-libs,ALL)
add_dependencies(nbv_planner_plugins nbv_rust)

# The native Move Base Flex planners, where MBF is installed: a library of
# their own on top of the move_base one (same shim, same core), so that the
# move_base plugins neither need nor load MBF.
find_package(mbf_costmap_core QUIET)
find_package(mbf_msgs QUIET)
if(nav_core_FOUND AND mbf_costmap_core_FOUND AND mbf_msgs_FOUND)
  message(STATUS "nbv_planner: building the Move Base Flex planners against ${mbf_costmap_core_DIR}")
  add_library(nbv_planner_mbf_plugins cpp_plugin/src/mbf_planner.cpp)
  target_include_directories(nbv_planner_mbf_plugins PRIVATE cpp_plugin/include)
  target_include_directories(nbv_planner_mbf_plugins SYSTEM PRIVATE ${NAV_CORE_INCLUDE} ${mbf_costmap_core_INCLUDE_DIRS}
                             ${mbf_msgs_INCLUDE_DIRS} ${catkin_INCLUDE_DIRS})
  target_compile_options(nbv_planner_mbf_plugins PRIVATE -Wall -Wextra)
  target_compile_features(nbv_planner_mbf_plugins PRIVATE cxx_std_14)
  target_compile_definitions(nbv_planner_mbf_plugins PRIVATE NBV_HAVE_COSTMAP_2D)
  # The Rust code is in nbv_planner_plugins; the generated header is needed for its types.
  target_link_libraries(nbv_planner_mbf_plugins nbv_planner_plugins nbv_planner_ffi_header ${mbf_costmap_core_LIBRARIES}
                        ${catkin_LIBRARIES})
  install(TARGETS nbv_planner_mbf_plugins
    ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
    LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION})
  set(NBV_HAVE_MBF TRUE)
else()
  message(STATUS "nbv_planner: Move Base Flex (mbf_costmap_core) not found; building the move_base plugins only")
  set(NBV_HAVE_MBF FALSE)
endif()

# The mapping node: octomap_full with the paper's range-aware clamping.
add_executable(nbv_mapper cpp_plugin/src/mapper_node.cpp)
target_include_directories(nbv_mapper PRIVATE cpp_plugin/include)
target_include_directories(nbv_mapper SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_compile_options(nbv_mapper PRIVATE -Wall -Wextra)
target_compile_features(nbv_mapper PRIVATE cxx_std_14)
target_link_libraries(nbv_mapper nbv_planner_ffi ${catkin_LIBRARIES})
add_dependencies(nbv_mapper nbv_rust)

# The simulator as a ROS robot: cmd_vel in; odom, tf and a noisy depth cloud out.
add_executable(nbv_sim_node cpp_plugin/src/sim_node.cpp)
target_include_directories(nbv_sim_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_compile_options(nbv_sim_node PRIVATE -Wall -Wextra)
target_compile_features(nbv_sim_node PRIVATE cxx_std_14)
target_link_libraries(nbv_sim_node nbv_sim_ffi ${catkin_LIBRARIES})
add_dependencies(nbv_sim_node nbv_rust)

install(TARGETS nbv_mapper nbv_planner_plugins nbv_sim_node
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
catkin_install_python(PROGRAMS scripts/nbv_send_goal.py scripts/measure_publish_cost.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES nbv_planner_plugins.xml nbv_planner_mbf_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
# The nbv tool is cargo's output, a byproduct of nbv_rust (catkin_lint sees
# no rule that makes it, hence the pragma).
#catkin_lint: ignore_once missing_file
install(PROGRAMS "${NBV_TOOL}" DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest_gtest(nbv_plugin_test tests/plugin.test tests/plugin_test.cpp)
  target_include_directories(nbv_plugin_test PRIVATE cpp_plugin/include)
  target_include_directories(nbv_plugin_test SYSTEM PRIVATE ${NAV_CORE_INCLUDE} ${catkin_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
  target_compile_options(nbv_plugin_test PRIVATE -Wall -Wextra)
  # The C ABI itself too: the test reads the core's parameter list from it.
  target_link_libraries(nbv_plugin_test ${catkin_LIBRARIES} ${OCTOMAP_LIBRARIES} nbv_planner_ffi)
  if(nav_core_FOUND)
    # The use_costmap_obstacles option against a real Costmap2DROS.
    target_compile_definitions(nbv_plugin_test PRIVATE NBV_HAVE_COSTMAP_2D)
    target_link_libraries(nbv_plugin_test ${costmap_2d_LIBRARIES})
  endif()
  add_dependencies(nbv_plugin_test nbv_planner_plugins)
  # -DNBV_SANITIZE=thread (scripts/tsan-test.sh): the plugins and their
  # test built with ThreadSanitizer, to check the shim's threading model.
  set(NBV_SANITIZE "" CACHE STRING "A sanitizer for the plugins and their test (thread), or empty")
  if(NBV_SANITIZE)
    foreach(target nbv_planner_plugins nbv_plugin_test)
      target_compile_options(${target} PRIVATE -fsanitize=${NBV_SANITIZE} -g -fno-omit-frame-pointer)
      target_link_options(${target} PRIVATE -fsanitize=${NBV_SANITIZE})
    endforeach()
  endif()

  # rviz with config/nbv.rviz under Xvfb, fed by a stand-in for move_base
  # (a test node: not installed, and named so for catkin_lint).
  add_executable(nbv_test_demo_planner tests/demo_planner_node.cpp)
  target_include_directories(nbv_test_demo_planner PRIVATE cpp_plugin/include)
  target_include_directories(nbv_test_demo_planner SYSTEM PRIVATE ${NAV_CORE_INCLUDE} ${catkin_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
  target_compile_options(nbv_test_demo_planner PRIVATE -Wall -Wextra)
  target_link_libraries(nbv_test_demo_planner ${catkin_LIBRARIES} ${OCTOMAP_LIBRARIES})
  add_dependencies(nbv_test_demo_planner nbv_planner_plugins)
  add_rostest(tests/rviz.test DEPENDENCIES nbv_test_demo_planner)

  # A mapper gone wild for the fault suite: a 100 m x 100 m full OctoMap at
  # 0.05 m on octomap_full at 10 Hz (a test node, not installed).
  add_executable(nbv_test_map_flood tests/map_flood_node.cpp)
  target_include_directories(nbv_test_map_flood PRIVATE cpp_plugin/include)
  target_include_directories(nbv_test_map_flood SYSTEM PRIVATE ${catkin_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
  target_compile_options(nbv_test_map_flood PRIVATE -Wall -Wextra)
  target_link_libraries(nbv_test_map_flood ${catkin_LIBRARIES} ${OCTOMAP_LIBRARIES})

  # The real move_base (navigation stack installed or built by
  # scripts/build-navigation.sh) on the simulator node: the paper's worlds,
  # the wall scene, a doorway (open and closed), and each of our planners
  # and navfn, move_base's default, through the same doorway with each
  # local planner; goals inside a box with the robot turning beside it; the
  # fault suite (tests/faults_test.py) and two short endurance runs
  # (tests/soak_test.py).
  foreach(scenario nbv_open nbv_opt_open threshold_open wall_nbv wall_box wall_new_goal wall_mapper_restart
          doorway_nbv doorway_threshold doorway_navfn doorway_nbv_dwa doorway_threshold_dwa doorway_navfn_dwa
          doorway_closed wall_nbv_dwa nbv_open_dwa faults faults_clock faults_map_flood
          box_sides soak_open_nbv soak_room_threshold)
    add_rostest(tests/move_base_${scenario}.test DEPENDENCIES nbv_planner_plugins nbv_mapper nbv_sim_node nbv_test_map_flood)
  endforeach()
  # Move Base Flex's real mbf_costmap_nav with the native MBF planners: each
  # get_path outcome code in a scene made for it, and MBF's move_base action
  # through the NBV detour with each local planner.
  if(NBV_HAVE_MBF)
    foreach(scenario mbf_outcomes mbf_nbv_open mbf_wall_nbv_dwa)
      add_rostest(tests/move_base_${scenario}.test DEPENDENCIES nbv_planner_mbf_plugins nbv_mapper nbv_sim_node)
    endforeach()
  endif()
endif()
