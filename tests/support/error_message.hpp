#pragma once
// What a call throws as cascade::Error, or "" when it throws nothing (the tests that compare a
// backend run's error with the CPU run's).
#include <string>

#include "cascade/core/error.hpp"

namespace cascade::test {

template <class F>
std::string error_message(F&& f) {
  try {
    f();
  } catch (const Error& e) {
    return e.what();
  }
  return {};
}

}  // namespace cascade::test
