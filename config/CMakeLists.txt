file(GLOB DIFFCTL_CONFIG_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(diffctl_config STATIC ${DIFFCTL_CONFIG_SOURCES})
target_link_libraries(diffctl_config PUBLIC diffctl_core diffctl_sim yaml-cpp)
