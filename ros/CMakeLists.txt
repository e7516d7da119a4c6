# The online ROS1 node `legslam_node` (Debian's roscpp, no catkin): like rosbag (cmake/Rosbag.cmake), an
# INTERFACE target with roscpp's headers and libraries found one by one. ROS1 headers need C++17.
find_path(LEGSLAM_ROSCPP_INCLUDE ros/node_handle.h REQUIRED)
set(LEGSLAM_ROSCPP_LIBRARIES "")
foreach(_l roscpp rosconsole xmlrpcpp roscpp_serialization rostime cpp_common)
  find_library(_roscpp_${_l} ${_l} REQUIRED)
  list(APPEND LEGSLAM_ROSCPP_LIBRARIES ${_roscpp_${_l}})
endforeach()
find_package(Boost REQUIRED COMPONENTS system thread)
add_library(legslam_roscpp INTERFACE)
target_include_directories(legslam_roscpp SYSTEM INTERFACE ${LEGSLAM_ROSCPP_INCLUDE})
target_link_libraries(legslam_roscpp INTERFACE ${LEGSLAM_ROSCPP_LIBRARIES} Boost::system Boost::thread)

add_executable(legslam_node main.cpp online_slam.cpp online_slam_outputs.cpp)
set_target_properties(legslam_node PROPERTIES CXX_STANDARD 17 RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(legslam_node PRIVATE legslam_core legslam_io legslam_eval legslam_roscpp legslam_rosbag
  CLI11::CLI11 nlohmann_json::nlohmann_json legslam_warnings)
install(TARGETS legslam_node)
