find_package(Boost 1.74 REQUIRED)
find_package(Threads REQUIRED)
file(GLOB DIFFCTL_IO_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_library(diffctl_io STATIC ${DIFFCTL_IO_SOURCES})
target_link_libraries(diffctl_io PUBLIC diffctl_runtime diffctl_proto nlohmann_json::nlohmann_json
                                        fmt::fmt Boost::headers Threads::Threads)
# Asio: no deprecated interfaces, no Boost.System library to link (header-only since 1.69).
target_compile_definitions(diffctl_io PUBLIC BOOST_ASIO_NO_DEPRECATED)
