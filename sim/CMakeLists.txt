file(GLOB DIFFCTL_SIM_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(diffctl_sim STATIC ${DIFFCTL_SIM_SOURCES})
target_link_libraries(diffctl_sim PUBLIC diffctl_core)
