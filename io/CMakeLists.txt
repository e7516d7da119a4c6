# I/O: ROS1 bags, PointCloud2/PCD/KITTI decoding, YAML config, writers. ROS1 headers need C++17.
file(GLOB_RECURSE LEGSLAM_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT LEGSLAM_IO_SOURCES)  # a layer still without sources builds as an empty library
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp "")
  set(LEGSLAM_IO_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp)
endif()
add_library(legslam_io ${LEGSLAM_IO_SOURCES})
add_library(legslam::io ALIAS legslam_io)
set_target_properties(legslam_io PROPERTIES EXPORT_NAME io)
set_target_properties(legslam_io PROPERTIES CXX_STANDARD 17)
target_include_directories(legslam_io PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
# Robot models (io/src/robot_model.cpp): urdfdom parses, orocos KDL does FK. kdl_parser is not used: its CMake
# config is catkin's and the library pulls roscpp/rosconsole; the URDF -> KDL tree step is a few lines.
find_package(orocos_kdl REQUIRED)
find_library(LEGSLAM_URDFDOM_MODEL urdfdom_model REQUIRED)
find_path(LEGSLAM_URDFDOM_INCLUDE urdf_parser/urdf_parser.h REQUIRED)
# GNSS fixes to local ENU (io/src/gnss.cpp): Debian's GeographicLib.
find_library(LEGSLAM_GEOGRAPHICLIB GeographicLib REQUIRED)
find_path(LEGSLAM_GEOGRAPHICLIB_INCLUDE GeographicLib/LocalCartesian.hpp REQUIRED)
# Report figures (io/src/plot.cpp): Cairo draws, antialiased, with fontconfig's fonts (fonts-dejavu-core).
find_library(LEGSLAM_CAIRO cairo REQUIRED)
find_path(LEGSLAM_CAIRO_INCLUDE cairo/cairo.h REQUIRED)
# ROS 2 recordings (io/src/mcap_file.cpp, mcap_writer.cpp, rosbag2_recording.cpp): MCAP chunks in lz4 frames
# or zstd, their CRC-32 from ISA-L (zlib's CRC at ~5x zlib's speed), rosbag2's .db3 files through SQLite; all
# Debian's.
find_library(LEGSLAM_LZ4 lz4 REQUIRED)
find_library(LEGSLAM_ZSTD zstd REQUIRED)
find_library(LEGSLAM_SQLITE3 sqlite3 REQUIRED)
find_library(LEGSLAM_ISAL isal REQUIRED)
find_path(LEGSLAM_ISAL_INCLUDE isa-l/crc.h REQUIRED)
target_link_libraries(legslam_io PUBLIC legslam_core legslam_eval nlohmann_json::nlohmann_json
  PRIVATE legslam_rosbag yaml-cpp $<BUILD_INTERFACE:legslam_warnings>
  ${orocos_kdl_LIBRARIES} ${LEGSLAM_URDFDOM_MODEL} ${LEGSLAM_GEOGRAPHICLIB} ${LEGSLAM_CAIRO}
  ${LEGSLAM_LZ4} ${LEGSLAM_ZSTD} ${LEGSLAM_SQLITE3} ${LEGSLAM_ISAL})
target_include_directories(legslam_io SYSTEM PRIVATE ${orocos_kdl_INCLUDE_DIRS} ${LEGSLAM_URDFDOM_INCLUDE}
  ${LEGSLAM_GEOGRAPHICLIB_INCLUDE} ${LEGSLAM_CAIRO_INCLUDE} ${LEGSLAM_ISAL_INCLUDE})
install(TARGETS legslam_io EXPORT legslamTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
