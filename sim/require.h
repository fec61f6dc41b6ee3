// Checks of simulator parameters at construction: a bad value throws
// std::invalid_argument naming the owner, the value and the rule.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

namespace diffctl::sim_require {

/// Throws "<owner><what> must be <rule>, got <value>" unless `ok`.
inline void Require(bool ok, const char* owner, const char* what, const char* rule, double value) {
  if (!ok) {
    throw std::invalid_argument(std::string(owner) + what + " must be " + rule + ", got " +
                                std::to_string(value));
  }
}

inline void Positive(const char* owner, double value, const char* what) {
  Require(std::isfinite(value) && value > 0.0, owner, what, "finite and > 0", value);
}

inline void NonNegative(const char* owner, double value, const char* what) {
  Require(std::isfinite(value) && value >= 0.0, owner, what, "finite and >= 0", value);
}

}  // namespace diffctl::sim_require
