file(GLOB DIFFCTL_BENCH_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cc)
add_executable(diffctl-bench ${DIFFCTL_BENCH_SOURCES})
target_link_libraries(diffctl-bench PRIVATE diffctl_runtime diffctl_io benchmark::benchmark benchmark::benchmark_main)
