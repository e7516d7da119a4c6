find_package(benchmark REQUIRED)
file(GLOB _bench_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
if(_bench_srcs)
  add_executable(legslam_bench ${_bench_srcs})
  target_link_libraries(legslam_bench PRIVATE legslam_core legslam_io legslam_eval legslam_sim benchmark::benchmark benchmark::benchmark_main
    legslam_warnings)
  target_compile_definitions(legslam_bench PRIVATE LEGSLAM_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data"
    LEGSLAM_SOURCE_DIR="${PROJECT_SOURCE_DIR}" LEGSLAM_BINARY="$<TARGET_FILE:legslam>")
  add_dependencies(legslam_bench legslam)  # bench_read.cpp simulates its bag with the command
endif()
