# Evaluation metrics: loop discrepancy, ATE/RPE, elevation error. Depends on core math only.
file(GLOB_RECURSE LEGSLAM_EVAL_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT LEGSLAM_EVAL_SOURCES)  # a layer still without sources builds as an empty library
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp "")
  set(LEGSLAM_EVAL_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp)
endif()
add_library(legslam_eval ${LEGSLAM_EVAL_SOURCES})
add_library(legslam::eval ALIAS legslam_eval)
set_target_properties(legslam_eval PROPERTIES EXPORT_NAME eval)
target_include_directories(legslam_eval PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(legslam_eval PUBLIC legslam_core PRIVATE $<BUILD_INTERFACE:legslam_warnings>)
install(TARGETS legslam_eval EXPORT legslamTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
