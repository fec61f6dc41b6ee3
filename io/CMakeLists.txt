file(GLOB DIFFCTL_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(diffctl_io STATIC ${DIFFCTL_IO_SOURCES})
target_link_libraries(diffctl_io PUBLIC diffctl_runtime nlohmann_json::nlohmann_json fmt::fmt)
