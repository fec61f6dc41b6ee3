file(GLOB DIFFCTL_RUNTIME_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(diffctl_runtime STATIC ${DIFFCTL_RUNTIME_SOURCES})
target_link_libraries(diffctl_runtime PUBLIC diffctl_core diffctl_sim diffctl_config)
