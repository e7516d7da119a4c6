cmake_minimum_required(VERSION 3.25)
project(legslam VERSION 0.1.0 LANGUAGES CXX C)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)

option(LEGSLAM_SANITIZE "Build with AddressSanitizer and UndefinedBehaviorSanitizer" OFF)
option(LEGSLAM_BUILD_TESTS "Build the test suite" ON)
option(LEGSLAM_BUILD_BENCH "Build the benchmarks" ON)

add_library(legslam_warnings INTERFACE)
target_compile_options(legslam_warnings INTERFACE -Wall -Wextra)
if(LEGSLAM_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # Under ASan, Eigen stops trusting malloc's 16-byte alignment and offsets its blocks by hand, while the
  # prebuilt Ceres (libceres.a, no ASan) frees Eigen memory the plain way: the two disagree on who owns which
  # pointer (ASan: "attempting free on address which was not malloc()-ed" inside Ceres' sparse Cholesky).
  # glibc's and ASan's malloc both align to 16 bytes on x86-64, so telling Eigen so is true and consistent.
  add_compile_definitions(EIGEN_MALLOC_ALREADY_ALIGNED=1)
  # Tests that run in real time (the ROS node against rosbag play) slow their clock down by this much.
  add_compile_definitions(LEGSLAM_SANITIZED_BUILD=1)
endif()

find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(Ceres 2.1 REQUIRED)
find_package(TBB REQUIRED)
find_package(nanoflann REQUIRED)
find_package(tsl-robin-map REQUIRED)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(CLI11 REQUIRED)
find_package(PNG REQUIRED)
find_package(embree 3 REQUIRED)
include(cmake/Rosbag.cmake)

include(GNUInstallDirs)
add_subdirectory(core)
add_subdirectory(eval)
add_subdirectory(io)
add_subdirectory(sim)
add_subdirectory(apps)
add_subdirectory(ros)
if(LEGSLAM_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
if(LEGSLAM_BUILD_BENCH)
  add_subdirectory(bench)
endif()

# CMake package so that another project can find_package(legslam).
include(CMakePackageConfigHelpers)
install(EXPORT legslamTargets NAMESPACE legslam:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legslam)
configure_package_config_file(cmake/legslamConfig.cmake.in ${CMAKE_CURRENT_BINARY_DIR}/legslamConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legslam)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/legslamConfigVersion.cmake COMPATIBILITY SameMajorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/legslamConfig.cmake ${CMAKE_CURRENT_BINARY_DIR}/legslamConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/legslam)
