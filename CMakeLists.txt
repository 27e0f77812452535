cmake_minimum_required(VERSION 3.10)
project(nbv_planner)

# The planning core is a Cargo workspace (rust/). CMake drives cargo with a
# custom target (Corrosion is not packaged in Debian), so that `catkin_make`
# in a workspace holding this repository builds everything: the `nbv` tool,
# the C ABI staticlib with its cbindgen header, and the move_base plugins.

set(ROS_DEPS roscpp pluginlib tf2 tf2_ros tf2_geometry_msgs geometry_msgs nav_msgs sensor_msgs std_msgs visualization_msgs topic_tools dynamic_reconfigure)
find_package(catkin REQUIRED COMPONENTS ${ROS_DEPS})
find_package(octomap REQUIRED)

# nav_core where a navigation stack is installed; otherwise our
# interface-identical declaration (Debian ships no nav_core).
find_package(nav_core QUIET)
if(nav_core_FOUND)
  message(STATUS "nbv_planner: building against nav_core from ${nav_core_DIR}")
  set(NAV_CORE_INCLUDE ${nav_core_INCLUDE_DIRS})
  # costmap_2d, for the use_costmap_obstacles option (reading move_base's costmap).
  find_package(costmap_2d QUIET)
else()
  message(STATUS "nbv_planner: nav_core not found; using cpp_plugin/fallback/include")
  set(NAV_CORE_INCLUDE ${CMAKE_CURRENT_SOURCE_DIR}/cpp_plugin/fallback/include)
endif()

set(NBV_HEADER_DIR ${CATKIN_DEVEL_PREFIX}/${CATKIN_GLOBAL_INCLUDE_DESTINATION})
file(MAKE_DIRECTORY ${NBV_HEADER_DIR}/nbv_planner)

catkin_package(
  INCLUDE_DIRS cpp_plugin/include
  LIBRARIES nbv_planner_plugins
  CATKIN_DEPENDS ${ROS_DEPS})

find_program(CARGO_EXECUTABLE cargo HINTS "$ENV{HOME}/.cargo/bin" REQUIRED)
if(DEFINED ENV{CARGO_TARGET_DIR})
  set(NBV_CARGO_TARGET_DIR "$ENV{CARGO_TARGET_DIR}")
else()
  set(NBV_CARGO_TARGET_DIR "${CMAKE_BINARY_DIR}/cargo")
endif()
set(NBV_RUST_OUT "${NBV_CARGO_TARGET_DIR}/release")
set(NBV_FFI_LIB "${NBV_RUST_OUT}/libnbv_planner_ffi.a")
set(NBV_FFI_HEADER "${NBV_HEADER_DIR}/nbv_planner/nbv_planner_ffi.h")
set(NBV_SIM_FFI_LIB "${NBV_RUST_OUT}/libnbv_sim_ffi.a")
set(NBV_SIM_FFI_HEADER "${NBV_HEADER_DIR}/nbv_planner/nbv_sim_ffi.h")

# Always run cargo: it knows best whether anything changed.
add_custom_target(nbv_rust ALL
  COMMAND "${CARGO_EXECUTABLE}" build --release --locked
          --manifest-path "${CMAKE_CURRENT_SOURCE_DIR}/Cargo.toml"
          --target-dir "${NBV_CARGO_TARGET_DIR}" -p nbv-cli -p nbv-ffi -p nbv-sim-ffi
  # The cbindgen headers, from beside the libraries (only when they changed,
  # so that an unchanged ABI rebuilds no C++).
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${NBV_HEADER_DIR}/nbv_planner"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${NBV_RUST_OUT}/include/nbv_planner_ffi.h" "${NBV_FFI_HEADER}"
  COMMAND "${CMAKE_COMMAND}" -E copy_if_different "${NBV_RUST_OUT}/include/nbv_sim_ffi.h" "${NBV_SIM_FFI_HEADER}"
  COMMAND "${CMAKE_COMMAND}" -E make_directory "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}"
  COMMAND "${CMAKE_COMMAND}" -E copy "${NBV_RUST_OUT}/nbv" "${CATKIN_DEVEL_PREFIX}/${CATKIN_PACKAGE_BIN_DESTINATION}/nbv"
  BYPRODUCTS ${NBV_FFI_LIB} ${NBV_FFI_HEADER} ${NBV_SIM_FFI_LIB} ${NBV_SIM_FFI_HEADER}
  WORKING_DIRECTORY "${CMAKE_CURRENT_SOURCE_DIR}"
  COMMENT "Building the Rust planner core, its C ABI and the nbv tool with cargo"
  USES_TERMINAL)

# The Rust staticlib and what it needs at link time (its C++ OctoMap wrapper
# and Rust's std: `cargo rustc --print native-static-libs`).
add_library(nbv_planner_ffi STATIC IMPORTED GLOBAL)
set_target_properties(nbv_planner_ffi PROPERTIES
  IMPORTED_LOCATION ${NBV_FFI_LIB}
  INTERFACE_LINK_LIBRARIES "${OCTOMAP_LIBRARIES};stdc++;pthread;dl;m;rt;util")
add_dependencies(nbv_planner_ffi nbv_rust)
# The simulator's C ABI: a staticlib of its own, so that the plugin never
# links the simulator.
add_library(nbv_sim_ffi STATIC IMPORTED GLOBAL)
set_target_properties(nbv_sim_ffi PROPERTIES
  IMPORTED_LOCATION ${NBV_SIM_FFI_LIB}
  INTERFACE_LINK_LIBRARIES "${OCTOMAP_LIBRARIES};stdc++;pthread;dl;m;rt;util")
add_dependencies(nbv_sim_ffi nbv_rust)

add_library(nbv_planner_plugins cpp_plugin/src/planner_shim.cpp)
target_include_directories(nbv_planner_plugins PUBLIC cpp_plugin/include ${NBV_HEADER_DIR})
target_include_directories(nbv_planner_plugins SYSTEM PUBLIC ${NAV_CORE_INCLUDE} ${catkin_INCLUDE_DIRS})
target_compile_options(nbv_planner_plugins PRIVATE -Wall -Wextra)
target_compile_features(nbv_planner_plugins PRIVATE cxx_std_14)
target_link_libraries(nbv_planner_plugins nbv_planner_ffi ${catkin_LIBRARIES})
if(costmap_2d_FOUND)
  target_compile_definitions(nbv_planner_plugins PRIVATE NBV_HAVE_COSTMAP_2D)
  target_include_directories(nbv_planner_plugins SYSTEM PRIVATE ${costmap_2d_INCLUDE_DIRS})
  target_link_libraries(nbv_planner_plugins ${costmap_2d_LIBRARIES})
endif()
# Keep the Rust symbols out of the plugin's dynamic symbol table.
target_link_options(nbv_planner_plugins PRIVATE -Wl,--exclude-libs,ALL)
add_dependencies(nbv_planner_plugins nbv_rust)

# The mapping node: octomap_full with the paper's range-aware clamping.
add_executable(nbv_mapper cpp_plugin/src/mapper_node.cpp)
target_include_directories(nbv_mapper PRIVATE cpp_plugin/include ${NBV_HEADER_DIR})
target_include_directories(nbv_mapper SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_compile_options(nbv_mapper PRIVATE -Wall -Wextra)
target_compile_features(nbv_mapper PRIVATE cxx_std_14)
target_link_libraries(nbv_mapper nbv_planner_ffi ${catkin_LIBRARIES})
add_dependencies(nbv_mapper nbv_rust)

# The simulator as a ROS robot: cmd_vel in; odom, tf and a noisy depth cloud out.
add_executable(nbv_sim_node cpp_plugin/src/sim_node.cpp)
target_include_directories(nbv_sim_node PRIVATE ${NBV_HEADER_DIR})
target_include_directories(nbv_sim_node SYSTEM PRIVATE ${catkin_INCLUDE_DIRS})
target_compile_options(nbv_sim_node PRIVATE -Wall -Wextra)
target_compile_features(nbv_sim_node PRIVATE cxx_std_14)
target_link_libraries(nbv_sim_node nbv_sim_ffi ${catkin_LIBRARIES})
add_dependencies(nbv_sim_node nbv_rust)

install(TARGETS nbv_planner_plugins nbv_mapper nbv_sim_node
  ARCHIVE DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  LIBRARY DESTINATION ${CATKIN_PACKAGE_LIB_DESTINATION}
  RUNTIME DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
catkin_install_python(PROGRAMS scripts/nbv_send_goal.py DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(FILES ${NBV_FFI_HEADER} ${NBV_SIM_FFI_HEADER} DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION}/nbv_planner)
install(DIRECTORY cpp_plugin/include/nbv_planner DESTINATION ${CATKIN_GLOBAL_INCLUDE_DESTINATION})
install(FILES nbv_planner_plugins.xml DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})
install(PROGRAMS "${NBV_RUST_OUT}/nbv" DESTINATION ${CATKIN_PACKAGE_BIN_DESTINATION})
install(DIRECTORY config launch DESTINATION ${CATKIN_PACKAGE_SHARE_DESTINATION})

if(CATKIN_ENABLE_TESTING)
  find_package(rostest REQUIRED)
  add_rostest_gtest(nbv_plugin_test tests/plugin.test tests/plugin_test.cpp)
  target_include_directories(nbv_plugin_test PRIVATE cpp_plugin/include ${NBV_HEADER_DIR})
  target_include_directories(nbv_plugin_test SYSTEM PRIVATE ${NAV_CORE_INCLUDE} ${catkin_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
  target_compile_options(nbv_plugin_test PRIVATE -Wall -Wextra)
  # The C ABI itself too: the test reads the core's parameter list from it.
  target_link_libraries(nbv_plugin_test ${catkin_LIBRARIES} ${OCTOMAP_LIBRARIES} nbv_planner_ffi)
  if(costmap_2d_FOUND)
    # The use_costmap_obstacles option against a real Costmap2DROS.
    target_compile_definitions(nbv_plugin_test PRIVATE NBV_HAVE_COSTMAP_2D)
    target_include_directories(nbv_plugin_test SYSTEM PRIVATE ${costmap_2d_INCLUDE_DIRS} ${NBV_HEADER_DIR})
    target_link_libraries(nbv_plugin_test ${costmap_2d_LIBRARIES})
  endif()
  add_dependencies(nbv_plugin_test nbv_planner_plugins)

  # rviz with config/nbv.rviz under Xvfb, fed by a stand-in for move_base.
  add_executable(nbv_demo_planner tests/demo_planner_node.cpp)
  target_include_directories(nbv_demo_planner PRIVATE cpp_plugin/include)
  target_include_directories(nbv_demo_planner SYSTEM PRIVATE ${NAV_CORE_INCLUDE} ${catkin_INCLUDE_DIRS} ${OCTOMAP_INCLUDE_DIRS})
  target_compile_options(nbv_demo_planner PRIVATE -Wall -Wextra)
  target_link_libraries(nbv_demo_planner ${catkin_LIBRARIES} ${OCTOMAP_LIBRARIES})
  add_dependencies(nbv_demo_planner nbv_planner_plugins)
  add_rostest(tests/rviz.test DEPENDENCIES nbv_demo_planner)

  # The real move_base (navigation stack installed or built by
  # scripts/build-navigation.sh) on the simulator node.
  foreach(scenario nbv_open nbv_opt_open threshold_open wall_nbv wall_box wall_new_goal wall_mapper_restart)
    add_rostest(tests/move_base_${scenario}.test DEPENDENCIES nbv_planner_plugins nbv_mapper nbv_sim_node)
  endforeach()
endif()
