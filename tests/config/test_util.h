// Helpers shared by the config tests.
#pragma once

#include <functional>
#include <string>

#include <gtest/gtest.h>

#include "config/scenario.h"

namespace diffctl::test {

/// The message of the ConfigError that `load` throws ("" and a test failure
/// if it throws none).
inline std::string ErrorOf(const std::function<void()>& load) {
  try {
    load();
  } catch (const ConfigError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no ConfigError thrown";
  return "";
}

}  // namespace diffctl::test
