# I/O: ROS1 bags, PointCloud2/PCD/KITTI decoding, YAML config, writers. ROS1 headers need C++17.
file(GLOB_RECURSE LEGSLAM_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT LEGSLAM_IO_SOURCES)  # a layer still without sources builds as an empty library
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp "")
  set(LEGSLAM_IO_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp)
endif()
add_library(legslam_io ${LEGSLAM_IO_SOURCES})
add_library(legslam::io ALIAS legslam_io)
set_target_properties(legslam_io PROPERTIES CXX_STANDARD 17)
target_include_directories(legslam_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(legslam_io PUBLIC legslam_core legslam_eval nlohmann_json::nlohmann_json
  PRIVATE $<BUILD_INTERFACE:legslam_rosbag> yaml-cpp $<BUILD_INTERFACE:legslam_warnings>)
install(TARGETS legslam_io EXPORT legslamTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
