# The league's SSL-Vision messages (ssl_vision_*.proto) as a C++ library. protoc writes
# ssl_vision_*.pb.{h,cc} into this folder's build directory; users include them by bare
# name ("ssl_vision_wrapper.pb.h"), as the generated files include one another.
add_library(diffctl_proto STATIC ssl_vision_detection.proto ssl_vision_geometry.proto
                                 ssl_vision_wrapper.proto)
protobuf_generate(TARGET diffctl_proto LANGUAGE cpp)
# SYSTEM: the generated headers (and protobuf's, which they include) are protoc's code, not
# ours to keep free of the project's warnings in every file that includes them. protoc
# 3.21's sources compile without a warning under -Wall -Wextra -Wpedantic (g++ 12, clang 14).
target_include_directories(diffctl_proto SYSTEM PUBLIC ${CMAKE_CURRENT_BINARY_DIR})
target_link_libraries(diffctl_proto PUBLIC protobuf::libprotobuf)
