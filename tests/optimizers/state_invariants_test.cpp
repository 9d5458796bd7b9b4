// Every optimiser's load_state() refuses a state that is valid JSON but breaks an invariant of its update
// equations (a damaged checkpoint), naming the field, and keeps the state it had.
#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/test_functions.hpp>
#include <string>
#include <vector>

namespace compctl {
namespace {

using nlohmann::json;

struct Damage {
  std::string pointer;  ///< where in save_state()'s JSON
  json value;           ///< what is written there
  std::string words;    ///< expected in the StateError
};

// An optimiser after a few generations of a 3-D sphere, so that every part of its state is filled in.
std::unique_ptr<Optimizer> after_some_generations(const std::string& name, const json& parameters = json::object()) {
  const TestFunction sphere(TestFunctionKind::sphere, {.dimension = 3});
  auto optimizer = make_optimizer(name, sphere.search_space(), parameters, 7);
  SerialEvaluator serial;
  RunOptions options;
  options.budget.max_evaluations = 200;
  options.budget.target = std::nullopt;
  run(*optimizer, sphere, serial, options);
  return optimizer;
}

void expect_refused(const std::string& name, const std::vector<Damage>& damages,
                    const json& parameters = json::object()) {
  const auto optimizer = after_some_generations(name, parameters);
  const json good = optimizer->save_state();
  const TestFunction sphere(TestFunctionKind::sphere, {.dimension = 3});
  for (const Damage& d : damages) {
    json bad = good;
    ASSERT_TRUE(bad.contains(json::json_pointer(d.pointer))) << name << ": no " << d.pointer;
    bad[json::json_pointer(d.pointer)] = d.value;
    auto fresh = make_optimizer(name, sphere.search_space(), parameters, 7);
    try {
      fresh->load_state(bad);
      ADD_FAILURE() << name << ": " << d.pointer << " = " << d.value.dump() << " was accepted";
    } catch (const StateError& e) {
      EXPECT_NE(std::string(e.what()).find(d.words), std::string::npos)
          << name << ": " << d.pointer << " = " << d.value.dump() << ": " << e.what();
    }
  }
  // The undamaged state still loads (the damages above are what was refused).
  auto fresh = make_optimizer(name, sphere.search_space(), parameters, 7);
  EXPECT_NO_THROW(fresh->load_state(good)) << name;
}

TEST(StateInvariants, EveryOptimiserChecksTheSharedPart) {
  for (const std::string name : {"random-search", "cma-es", "rbm-es", "rbm-es-adaptive", "nlopt:LN_BOBYQA"})
    expect_refused(name, {{"/best/fitness", "nan", "best"},
                          {"/best/fitness", "inf", "best"},
                          {"/best/x", json::array(), "best"},
                          {"/best/x", {1.0, 2.0}, "best"},
                          {"/evaluations", -1, "evaluations"},
                          {"/non_finite", 100000, "non_finite"},
                          {"/stop_reason", "tired", "tired"}});
}

TEST(StateInvariants, Cmaes) {
  const std::vector<Damage> damages = {{"/state/run/sigma", -1.0, "run.sigma"},
                                       {"/state/run/sigma", 0.0, "run.sigma"},
                                       {"/state/run/sigma", "nan", "run.sigma"},
                                       {"/state/run/mean/0", "nan", "run.mean"},
                                       {"/state/run/D/1", 0.0, "run.D"},
                                       {"/state/run/pc/2", "inf", "run.pc"},
                                       {"/state/run/generation", -5, "run.generation"},
                                       {"/state/run/eigen_generation", 1000000, "run.eigen_generation"},
                                       {"/state/run/lambda", 1, "lambda"},
                                       {"/state/run/lambda", 1000000000, "lambda"},
                                       {"/state/run/mean", {1.0}, "mean"},
                                       {"/state/restarts/regime", "medium", "regime"}};
  expect_refused("cma-es", damages);
  std::vector<Damage> full = damages;
  full.push_back({"/state/run/C/0/1", 5.0, "symmetric"});
  full.push_back({"/state/run/C/1/1", -1.0, "positive diagonal"});
  full.push_back({"/state/run/C/0/0", "nan", "run.C"});
  expect_refused("cma-es", full);
  expect_refused("sep-cma-es", {{"/state/run/sigma", 0.0, "run.sigma"},
                                {"/state/run/C/1/0", -1.0, "diagonal covariance"},
                                {"/state/run/C/0/0", "nan", "run.C"}});
}

TEST(StateInvariants, RbmEs) {
  for (const std::string name : {"rbm-es", "rbm-es-scaled"})
    expect_refused(name, {{"/state/noise/0", -1.0, "noise[0]"},
                          {"/state/noise/1", "nan", "noise[1]"},
                          {"/state/noise", {1.0}, "noise"},
                          {"/state/parents/0/0", "nan", "parents[0][0]"},
                          {"/state/population/1/2", "inf", "population[1][2]"},
                          {"/state/fitness/0", "nan", "fitness[0]"},
                          {"/state/generation", -1, "generation"},
                          {"/state/variant", "other", "variant"},
                          {"/state/rbm/variance/0", 0.0, "variance[0]"},
                          {"/state/rbm/W/0/0", "nan", "W[0][0]"},
                          {"/state/rbm/b/0", "inf", "b[0]"},
                          {"/state/rbm/velocity/W/1/0", "nan", "velocity.W[1][0]"},
                          {"/state/rbm/velocity/log_variance/0", "nan", "velocity.log_variance[0]"},
                          {"/state/rbm/updates", -3, "updates"}});
}

TEST(StateInvariants, RbmEsAdaptive) {
  const auto optimizer = after_some_generations("rbm-es-adaptive");
  const json state = optimizer->save_state();
  json short_parents = state["state"]["parents"], short_asked = state["state"]["asked"];
  ASSERT_GE(short_parents.size(), 2u);
  ASSERT_GE(short_asked.size(), 2u);
  short_parents.erase(0);
  short_asked.erase(0);
  expect_refused("rbm-es-adaptive", {{"/state/sigma", 0.0, "sigma"},
                                     {"/state/sigma", "nan", "sigma"},
                                     {"/state/sigma", -2.0, "sigma"},
                                     {"/state/hidden_activity", 1.5, "hidden_activity"},
                                     {"/state/hidden_activity", "nan", "hidden_activity"},
                                     {"/state/mean/0", "nan", "mean[0]"},
                                     {"/state/scales/1", 0.0, "scales[1]"},
                                     {"/state/scales/1", -1.0, "scales[1]"},
                                     {"/state/path/2", "inf", "path[2]"},
                                     {"/state/parents", short_parents, "parents"},
                                     {"/state/parents/0/0", "nan", "parents[0][0]"},
                                     {"/state/asked", short_asked, "asked"},
                                     {"/state/asked/0/1", "inf", "asked[0][1]"},
                                     {"/state/generation", -1, "generation"},
                                     {"/state/rbm/variance/0", -1.0, "variance[0]"}});
}

TEST(StateInvariants, Nlopt) {
  for (const std::string name : {"nlopt:LN_BOBYQA", "nlopt:GN_CRS2_LM"})
    expect_refused(name, {{"/state/start/0", 1e300, "start[0]"},
                          {"/state/start/1", "nan", "start[1]"},
                          {"/state/start", {0.5}, "start"},
                          {"/state/fitness/0", "nan", "fitness[0]"},
                          {"/state/fitness/3", "inf", "fitness[3]"},
                          {"/state/point_hash/0", "-1", "16 hex digits"},
                          {"/state/point_hash/1", " 0123456789abcde", "16 hex digits"},
                          {"/state/point_hash/2", 5, "16 hex digits"},
                          {"/state/nlopt_seed", "-5", "nlopt_seed"},
                          {"/state/nlopt_seed", "18446744073709551616", "nlopt_seed"},
                          {"/state/nlopt_seed", "12zz", "nlopt_seed"}});
}

}  // namespace
}  // namespace compctl
