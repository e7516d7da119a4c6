# Simulator: procedural worlds ray cast with Embree, legged motion, sensor models, bags with ground truth.
file(GLOB_RECURSE LEGSLAM_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
if(NOT LEGSLAM_SIM_SOURCES)  # a layer still without sources builds as an empty library
  file(WRITE ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp "")
  set(LEGSLAM_SIM_SOURCES ${CMAKE_CURRENT_BINARY_DIR}/empty.cpp)
endif()
add_library(legslam_sim ${LEGSLAM_SIM_SOURCES})
add_library(legslam::sim ALIAS legslam_sim)
set_target_properties(legslam_sim PROPERTIES EXPORT_NAME sim)
target_include_directories(legslam_sim PUBLIC
  $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include> $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(legslam_sim PUBLIC legslam_core legslam_io PRIVATE embree $<BUILD_INTERFACE:legslam_warnings>)
install(TARGETS legslam_sim EXPORT legslamTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
