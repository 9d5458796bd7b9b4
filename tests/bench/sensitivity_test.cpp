// sensitivity_study() as a library call (bench/studies/sensitivity.hpp): the table at a tiny size (2 trials per
// cell, at most 40 epochs per function), its structure, its seeds, its thread-count independence and its resume.
#include <gtest/gtest.h>

#include <algorithm>
#include <compctl/core/error.hpp>
#include <compctl/core/units.hpp>
#include <compctl/studies/sensitivity.hpp>
#include <compctl/studies/units.hpp>
#include <compctl/tasks/fitting_reading.hpp>
#include <set>
#include <string>

namespace compctl {
namespace {

SensitivitySpec tiny_sensitivity_spec(int threads) {
  SensitivitySpec spec;
  spec.trials = 2;
  spec.first_seed = 3;
  spec.max_epochs = 40;
  spec.threads = threads;
  return spec;
}

class Sensitivity : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { result_ = new SensitivityResult(sensitivity_study(tiny_sensitivity_spec(1))); }
  static void TearDownTestSuite() { delete result_; }
  static SensitivityResult* result_;
};
SensitivityResult* Sensitivity::result_ = nullptr;

const SensitivityCell& cell_of(const SensitivityResult& r, const std::string& reading, const nlohmann::json& params,
                               const std::string& function) {
  for (const auto& c : r.cells)
    if (c.reading == reading && c.optimizer_parameters == params && c.function == function) return c;
  throw std::runtime_error("no cell " + reading + " " + params.dump() + " " + function);
}

TEST_F(Sensitivity, HasACellForEveryReadingOptimiserAndFunction) {
  const SensitivityResult& r = *result_;
  const std::vector<std::string> functions = {"B1", "T1", "T2", "T3", "T4"};
  EXPECT_EQ(r.spec.function_names(), functions);
  ASSERT_EQ(r.cells.size(), fitting_readings().size() * (kSensitivityVariances.size() + 1) * functions.size());
  std::set<std::string> seen;
  for (const auto& reading : fitting_readings())
    for (const auto& f : functions) {
      for (double v : kSensitivityVariances) {
        const SensitivityCell& c = cell_of(r, reading.name, {{"variance", v}}, f);
        EXPECT_EQ(c.optimizer, "rbm-es");
        seen.insert(reading.name + f + std::to_string(v));
      }
      EXPECT_EQ(cell_of(r, reading.name, nlohmann::json::object(), f).optimizer, "cma-es");
    }
  EXPECT_EQ(seen.size(), fitting_readings().size() * kSensitivityVariances.size() * functions.size());
}

TEST_F(Sensitivity, CellsCountTrialsWithinTheLimit) {
  int reached = 0, missed = 0;
  for (const auto& c : result_->cells) {
    ASSERT_EQ(c.epochs.size(), 2u);
    ASSERT_EQ(c.reached.size(), 2u);
    for (std::size_t i = 0; i < 2; ++i) {
      EXPECT_GE(c.epochs[i], 1u);
      EXPECT_LE(c.epochs[i], 40u);
      if (!c.reached[i]) {
        EXPECT_EQ(c.epochs[i], 40u) << c.reading << " " << c.function;  // a miss uses the limit
      }
      (c.reached[i] ? reached : missed) += 1;
    }
    const nlohmann::json j = c.to_json();
    EXPECT_GE(j.at("reached_fraction").get<double>(), 0.0);
    EXPECT_LE(j.at("reached_fraction").get<double>(), 1.0);
    EXPECT_EQ(j.at("reached").get<int>(), c.reached_count());
    // 2 trials: the median interpolates a miss's epochs as soon as one trial missed.
    EXPECT_EQ(c.median_censored(), c.reached_count() < 2);
    if (c.reached_count() == 2) {
      EXPECT_LT(c.median_epochs(), 40.0);
    }
  }
  // The table tells cells apart: within 40 epochs some trials reach the threshold and some do not.
  EXPECT_GT(reached, 0);
  EXPECT_GT(missed, 0);
  // The paper's RBM-ES under the strict reading misses (issue 14: 0/25 on T1, T2 and T4 at 20000 epochs).
  EXPECT_EQ(cell_of(*result_, "strict", {{"variance", 0.4}}, "T1").reached_count(), 0);
}

TEST_F(Sensitivity, SameResultsOnTwoThreadsAndAsUnits) {
  const SensitivityResult two = sensitivity_study(tiny_sensitivity_spec(2));
  EXPECT_EQ(two.to_json(), result_->to_json());
  // A row's trial as the one unit runner every rank runs: the same epochs as the table's cells.
  const SensitivitySpec spec = tiny_sensitivity_spec(1);
  const nlohmann::json unit = {
      {"kind", "fit-sensitivity-trial"},
      {"experiment", spec.cell_experiment("coarse", "cma-es", nlohmann::json::object()).to_json()},
      {"seed", 4}};
  const nlohmann::json tasks = run_study_unit(unit).at("tasks");
  ASSERT_EQ(tasks.size(), 5u);
  for (std::size_t f = 0; f < 5; ++f) {
    const SensitivityCell& c = cell_of(*result_, "coarse", nlohmann::json::object(), spec.function_names()[f]);
    EXPECT_EQ(tasks[f].at("epochs").get<std::uint64_t>(), c.epochs[1]);  // seed 4 is trial 2
    EXPECT_EQ(tasks[f].at("reached").get<bool>(), c.reached[1]);
  }
}

// Threads that count the units they are given.
class CountingExecutor final : public UnitExecutor {
 public:
  void run(const std::vector<nlohmann::json>& units, const UnitDone& done) override {
    ran += units.size();
    threads_.run(units, done);
  }
  nlohmann::json describe() const override { return threads_.describe(); }
  std::size_t ran = 0;

 private:
  ThreadUnitExecutor threads_{run_study_unit, 2};
};

TEST(SensitivityResume, TakesTheFinishedUnitsAndGivesTheSameTable) {
  SensitivitySpec spec = tiny_sensitivity_spec(2);
  spec.readings = {"coarse", "strict"};
  spec.functions = {"T1", "T4"};
  ASSERT_EQ(spec.unit_count(), 16u);  // 2 readings x 4 optimisers x 2 trials
  std::vector<nlohmann::json> states;
  SensitivityCallbacks callbacks;
  callbacks.checkpoint = [&](const nlohmann::json& state) { states.push_back(state); };
  CountingExecutor all;
  const SensitivityResult whole = sensitivity_study(spec, callbacks, &all);
  EXPECT_EQ(all.ran, 16u);
  ASSERT_EQ(states.size(), 16u);  // one state per unit, the last one with every unit
  const nlohmann::json complete = states.back();
  for (const auto& unit : complete.at("units")) EXPECT_FALSE(unit.is_null());

  // A state with 5 units finished: the resume runs the 11 others and ends with the same table and state.
  const nlohmann::json partial = states.at(4);
  spec.resume = read_sensitivity_checkpoint(spec, partial);
  EXPECT_EQ(std::count_if(spec.resume.begin(), spec.resume.end(), [](const auto& u) { return u.has_value(); }), 5);
  states.clear();
  CountingExecutor rest;
  const SensitivityResult resumed = sensitivity_study(spec, callbacks, &rest);
  EXPECT_EQ(rest.ran, 11u);
  EXPECT_EQ(resumed.to_json(), whole.to_json());
  ASSERT_EQ(states.size(), 11u);
  EXPECT_EQ(states.back(), complete);

  // Everything done before: nothing runs.
  spec.resume = read_sensitivity_checkpoint(spec, states.back());
  CountingExecutor none;
  EXPECT_EQ(sensitivity_study(spec, {}, &none).to_json(), whole.to_json());
  EXPECT_EQ(none.ran, 0u);

  // A state of another table is refused.
  spec.trials = 3;
  EXPECT_THROW(read_sensitivity_checkpoint(spec, partial), StateError);
}

TEST(SensitivitySpecCheck, NamesTheBadSetting) {
  SensitivitySpec spec = tiny_sensitivity_spec(1);
  spec.variances = {0.4, 0.0};
  try {
    check_sensitivity_spec(spec);
    FAIL() << "variance 0 accepted";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "sensitivity.variances[1]");
  }
  spec = tiny_sensitivity_spec(1);
  spec.readings = {"coarse", "loose"};
  EXPECT_THROW(check_sensitivity_spec(spec), ConfigError);
  spec = tiny_sensitivity_spec(1);
  spec.functions = {"T1", "T1"};
  EXPECT_THROW(check_sensitivity_spec(spec), ConfigError);
  spec = tiny_sensitivity_spec(1);
  spec.trials = 0;
  EXPECT_THROW(sensitivity_study(spec), ConfigError);
}

}  // namespace
}  // namespace compctl
