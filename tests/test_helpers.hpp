#pragma once
// Helpers shared by the Catch2 tests.
#include <exception>
#include <string>
#include <typeinfo>

#include <catch2/catch.hpp>

namespace propdune::testing {

/// The message of the exception of type E that `f` throws; fails the test when `f` throws
/// nothing or another type.
template <class E, class F> std::string error_message(F&& f) {
  try {
    f();
  } catch (const E& e) {
    return e.what();
  } catch (const std::exception& e) {
    FAIL_CHECK("threw a " << typeid(e).name() << " instead: " << e.what());
    return {};
  }
  FAIL_CHECK("no exception: the defect was not detected");
  return {};
}

} // namespace propdune::testing
