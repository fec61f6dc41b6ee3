// A fixed-capacity error text, so that validation can run where allocation is
// not allowed (inside the control cycle) and still say what was wrong.
#pragma once

#include <cstdarg>
#include <cstdio>
#include <string>
#include <string_view>

namespace diffctl {

class Message {
 public:
  static constexpr int kCapacity = 320;

  /// printf-style; truncates at kCapacity − 1 characters.
  __attribute__((format(printf, 2, 3))) void Set(const char* format, ...) {
    va_list args;
    va_start(args, format);
    std::vsnprintf(text_, kCapacity, format, args);
    va_end(args);
  }
  void Clear() { text_[0] = '\0'; }
  bool empty() const { return text_[0] == '\0'; }
  std::string_view view() const { return text_; }
  std::string str() const { return text_; }
  const char* c_str() const { return text_; }

 private:
  char text_[kCapacity] = {};
};

}  // namespace diffctl
