#pragma once

#include <gtest/gtest.h>

#include <functional>
#include <string>

#include "core/errors.h"

namespace simip::planner::testing {

/// The message of the InputError that `f` throws; a test failure (and "") when it throws none.
inline std::string ErrorOf(const std::function<void()>& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  }
  ADD_FAILURE() << "no InputError";
  return "";
}

}  // namespace simip::planner::testing
