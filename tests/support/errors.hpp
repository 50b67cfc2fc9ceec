// Catching the typed errors of trj in tests.
#pragma once

#include <gtest/gtest.h>

#include <exception>
#include <string>

#include "trj/core/error.hpp"

namespace trj::test {

/// The message of the InputError `f` throws, or "" if it throws nothing; fails the
/// test if it throws anything else.
template <class F>
std::string inputErrorOf(F&& f) {
  try {
    f();
  } catch (const InputError& e) {
    return e.what();
  } catch (const std::exception& e) {
    ADD_FAILURE() << "expected InputError, got another exception: " << e.what();
  }
  return "";
}

}  // namespace trj::test
