file(GLOB DIFFCTL_CORE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(diffctl_core STATIC ${DIFFCTL_CORE_SOURCES})
target_link_libraries(diffctl_core PUBLIC Eigen3::Eigen)
