# Core: math, measurements, IMU, LiDAR front end, factors, lanes, smoother, Estimator. No files, no ROS.
file(GLOB_RECURSE LEGSLAM_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT LEGSLAM_CORE_SOURCES)  # a layer still without sources builds as an empty library
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp "")
  set(LEGSLAM_CORE_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp)
endif()
add_library(legslam_core ${LEGSLAM_CORE_SOURCES})
add_library(legslam::core ALIAS legslam_core)
set_target_properties(legslam_core PROPERTIES EXPORT_NAME core)
target_include_directories(legslam_core PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(legslam_core PUBLIC Eigen3::Eigen Ceres::ceres TBB::tbb nanoflann::nanoflann tsl::robin_map
  PRIVATE $<BUILD_INTERFACE:legslam_warnings>)
install(TARGETS legslam_core EXPORT legslamTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
