#pragma once
/// The test functions the optimiser tests run on, built in one line.
#include <compctl/tasks/test_functions.hpp>

namespace compctl::test {

/// kind in `dimension` dimensions, started uniformly in [lo, hi]^n; with hard_bounds also bounded there.
inline TestFunction make_function(TestFunctionKind kind, int dimension, double lo, double hi, bool hard_bounds) {
  TestFunctionSettings s;
  s.dimension = dimension;
  s.init_lower = lo;
  s.init_upper = hi;
  if (hard_bounds) {
    s.lower = lo;
    s.upper = hi;
  }
  return TestFunction(kind, s);
}

}  // namespace compctl::test
