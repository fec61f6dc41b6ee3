# libFuzzer targets (configure preset `fuzz`: clang++, DIFFCTL_BUILD_FUZZ=ON).
# The top-level CMakeLists.txt compiles every target with
# -fsanitize=fuzzer-no-link,address,undefined; the fuzzers link libFuzzer's
# main here. fuzz/run.sh builds and runs them on a copy of fuzz/corpus/.
foreach(name codec loader board ssl_vision udp_pose)
  add_executable(diffctl_${name}_fuzz ${name}_fuzz.cc)
  target_link_options(diffctl_${name}_fuzz PRIVATE -fsanitize=fuzzer)
endforeach()
target_link_libraries(diffctl_codec_fuzz PRIVATE diffctl_io nlohmann_json::nlohmann_json)
target_link_libraries(diffctl_loader_fuzz PRIVATE diffctl_config)
target_link_libraries(diffctl_board_fuzz PRIVATE diffctl_io)
target_link_libraries(diffctl_ssl_vision_fuzz PRIVATE diffctl_io)
target_link_libraries(diffctl_udp_pose_fuzz PRIVATE diffctl_io)
