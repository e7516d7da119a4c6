# rosbag_storage without catkin (see TOOLCHAIN.md): an INTERFACE target with the headers and libraries.
find_path(ROSBAG_INCLUDE_DIR rosbag/bag.h REQUIRED)
set(_ros_libs rosbag_storage roscpp_serialization rostime cpp_common console_bridge roslz4)
set(ROSBAG_LIBRARIES "")
foreach(_l ${_ros_libs})
  find_library(_lib_${_l} ${_l} REQUIRED)
  list(APPEND ROSBAG_LIBRARIES ${_lib_${_l}})
endforeach()
find_package(Boost REQUIRED COMPONENTS filesystem)
add_library(legslam_rosbag INTERFACE)
target_include_directories(legslam_rosbag SYSTEM INTERFACE ${ROSBAG_INCLUDE_DIR}
  /usr/include/pluginlib /usr/include/class_loader /usr/include/rcutils /usr/include/rcpputils /usr/include/ament_index_cpp)
target_link_libraries(legslam_rosbag INTERFACE ${ROSBAG_LIBRARIES} Boost::filesystem)
# Exported with the libraries: the static legslam_io needs these libraries at a consumer's link time.
install(TARGETS legslam_rosbag EXPORT legslamTargets)
