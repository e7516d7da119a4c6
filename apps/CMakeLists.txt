# The `legslam` command line. CLI11 is included in main.cpp only (its header is slow to compile).
file(GLOB LEGSLAM_APP_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp)
add_executable(legslam ${LEGSLAM_APP_SOURCES})
set_target_properties(legslam PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR})
target_link_libraries(legslam PRIVATE legslam_core legslam_io legslam_eval legslam_sim CLI11::CLI11
  nlohmann_json::nlohmann_json legslam_warnings)
install(TARGETS legslam)
