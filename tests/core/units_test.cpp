// Tests of core/units.*: ThreadUnitExecutor runs every unit once on real OpenMP threads, hands each outcome
// (result, error, interruption) to done one at a time, and honours stop requests and a throwing done.
#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/core/units.hpp>
#include <set>
#include <stdexcept>
#include <string>
#include <vector>

namespace {

using compctl::ThreadUnitExecutor;
using compctl::UnitOutcome;

// {"square": x} -> x * x; {"throw": message} throws it; {"interrupt": true} throws Interrupted.
nlohmann::json test_unit(const nlohmann::json& unit) {
  if (unit.contains("throw")) throw std::runtime_error(unit["throw"].get<std::string>());
  if (unit.contains("interrupt")) throw compctl::Interrupted("stopped");
  const double x = unit.at("square").get<double>();
  return x * x;
}

std::vector<nlohmann::json> squares(int n) {
  std::vector<nlohmann::json> units;
  for (int k = 0; k < n; ++k) units.push_back({{"square", k}});
  return units;
}

TEST(ThreadUnitExecutor, RunsEveryUnitOnceWithItsOwnResult) {
  for (int threads : {1, 2, 4}) {
    ThreadUnitExecutor executor(test_unit, threads);
    std::vector<double> results(50, -1.0);
    std::multiset<std::size_t> seen;
    int in_done = 0;
    executor.run(squares(50), [&](std::size_t k, UnitOutcome& outcome) {
      EXPECT_EQ(++in_done, 1) << "done calls overlap";
      ASSERT_TRUE(outcome.error.empty()) << outcome.error;
      results[k] = outcome.result.get<double>();
      seen.insert(k);
      --in_done;
    });
    ASSERT_EQ(seen.size(), 50u);
    for (std::size_t k = 0; k < 50; ++k) {
      EXPECT_EQ(seen.count(k), 1u) << k;
      EXPECT_EQ(results[k], static_cast<double>(k * k)) << k;
    }
    EXPECT_EQ(executor.describe(), (nlohmann::json{{"name", "threads"}, {"threads", threads}}));
  }
}

TEST(ThreadUnitExecutor, ErrorsAndInterruptionsAreOutcomesNotExceptions) {
  ThreadUnitExecutor executor(test_unit, 2);
  std::vector<UnitOutcome> outcomes(3);
  executor.run({{{"square", 3}}, {{"throw", "unit 1 failed"}}, {{"interrupt", true}}},
               [&](std::size_t k, UnitOutcome& outcome) { outcomes[k] = outcome; });
  EXPECT_EQ(outcomes[0].result, 9.0);
  EXPECT_EQ(outcomes[1].error, "unit 1 failed");
  EXPECT_TRUE(outcomes[2].interrupted);
  EXPECT_TRUE(outcomes[2].error.empty());
}

TEST(ThreadUnitExecutor, NoUnitBeginsAfterAStopRequest) {
  ThreadUnitExecutor executor(test_unit, 2);
  int done = 0;
  compctl::request_stop();
  executor.run(squares(10), [&](std::size_t, UnitOutcome&) { ++done; });
  compctl::clear_stop_request();
  EXPECT_EQ(done, 0);
}

TEST(ThreadUnitExecutor, AThrowingDoneEndsTheRunAndIsRethrown) {
  ThreadUnitExecutor executor(test_unit, 2);
  int done = 0;
  EXPECT_THROW(executor.run(squares(200),
                            [&](std::size_t, UnitOutcome&) {
                              if (++done == 3) throw std::runtime_error("disk full");
                            }),
               std::runtime_error);
  EXPECT_EQ(done, 3);  // no done call after the one that threw
}

TEST(ThreadUnitExecutor, FewerThanOneThreadIsAConfigError) {
  EXPECT_THROW(ThreadUnitExecutor(test_unit, 0), compctl::ConfigError);
}

}  // namespace
