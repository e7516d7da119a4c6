# One GoogleTest executable per test file (tests/<layer>/test_*.cpp), so a test file builds on its own
# and adding one needs no CMake edit.
find_package(GTest REQUIRED)
include(GoogleTest)
set(LEGSLAM_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH "Real public data for tests")
file(GLOB _test_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*/test_*.cpp)
foreach(_src ${_test_srcs})
  get_filename_component(_name ${_src} NAME_WE)
  get_filename_component(_dir ${_src} DIRECTORY)
  get_filename_component(_layer ${_dir} NAME)
  set(_target ${_layer}_${_name})
  add_executable(${_target} ${_src})
  target_include_directories(${_target} PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
  target_link_libraries(${_target} PRIVATE legslam_core legslam_io legslam_eval legslam_sim
    GTest::gtest GTest::gtest_main nlohmann_json::nlohmann_json PNG::PNG legslam_warnings)
  target_compile_definitions(${_target} PRIVATE LEGSLAM_DATA_DIR="${LEGSLAM_DATA_DIR}"
    LEGSLAM_BINARY="$<TARGET_FILE:legslam>" LEGSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  add_dependencies(${_target} legslam)
  if(_layer STREQUAL "ros")  # the online node's tests talk ROS themselves (ros/CMakeLists.txt)
    set_target_properties(${_target} PROPERTIES CXX_STANDARD 17)
    target_link_libraries(${_target} PRIVATE legslam_roscpp legslam_rosbag)
    target_compile_definitions(${_target} PRIVATE LEGSLAM_NODE_BINARY="$<TARGET_FILE:legslam_node>")
    add_dependencies(${_target} legslam_node)
    # One process for the whole file: its tests share one roscore, one node and one rosbag play (~1 min).
    add_test(NAME ${_target} COMMAND ${_target})
    set_tests_properties(${_target} PROPERTIES TIMEOUT 900)
    continue()
  endif()
  gtest_discover_tests(${_target} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 900)
endforeach()

# The installed package works for another project (find_package(legslam)).
add_test(NAME package_find_package COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/package/check_find_package.sh ${PROJECT_BINARY_DIR})
set_tests_properties(package_find_package PROPERTIES TIMEOUT 600)

# Fuzz targets and their corpus replays (tests/fuzz/CMakeLists.txt).
add_subdirectory(fuzz)
