// The compositional task families of comparisons: per-seed bases, every optimiser running on them, bad input.
#include <gtest/gtest.h>

#include <unistd.h>
#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/compositional_problem.hpp>
#include <compctl/tasks/registry.hpp>
#include <compctl/tasks/task_family.hpp>
#include <filesystem>
#include <fstream>

namespace compctl {
namespace {

// Small enough that a basis trains in milliseconds: 10 samples, a few epochs per basis function.
nlohmann::json tiny_fit() {
  return {{"samples", {{"steps", 10}, {"period", 5}}}, {"basis_learner", {{"max_epochs", 3}}}};
}
// Episodes of 5 control steps, 12 episodes per basis style.
nlohmann::json tiny_snake() {
  return {{"episode", {{"control_steps", 5}}}, {"basis_learner", {{"max_evaluations", 12}}}};
}

Genotype sample(const SearchSpace& space, std::uint64_t seed) {
  Rng rng(seed);
  Genotype x(space.init_lower.size());
  for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.uniform(space.init_lower[i], space.init_upper[i]);
  return x;
}

TEST(CompositionalProblem, BasesFollowThePapersOrder) {
  EXPECT_EQ(fit_basis_of("T4"), (std::vector<std::string>{"B1", "B2", "B3", "T1", "T2", "T3"}));
  EXPECT_TRUE(fit_basis_of("B1").empty());
  EXPECT_EQ(fit_basis_of("B3"), (std::vector<std::string>{"B1", "B2"}));
  EXPECT_EQ(fit_basis_of("T2-cubed-argument"), (std::vector<std::string>{"B1", "B2", "B3", "T1"}));
  EXPECT_TRUE(snake_basis_of(SnakeStyle::straight).empty());
  EXPECT_EQ(snake_basis_of(SnakeStyle::left), std::vector<SnakeStyle>{SnakeStyle::straight});
  EXPECT_EQ(snake_basis_of(SnakeStyle::right), (std::vector<SnakeStyle>{SnakeStyle::straight, SnakeStyle::left}));
}

TEST(CompositionalProblem, FamiliesHaveTheRowsGenotypeAndTheirMeasure) {
  const auto fit = make_task_family("fit:T4", tiny_fit());
  EXPECT_EQ(fit->dimension(), 56 + 7);  // the network, then g_0..g_6
  EXPECT_EQ(fit->measure(), ProblemMeasure::error);
  EXPECT_EQ(fit->threshold(), 0.9);
  EXPECT_TRUE(fit->seeded());
  EXPECT_EQ(fit->default_budget()->evaluations, 20000u * 16u);  // 4 + floor(3 ln 63) = 16
  EXPECT_EQ(fit->describe()["basis_learner"]["optimizer"], "cma-es");
  const auto snake = make_task_family("snake:left", tiny_snake());
  EXPECT_EQ(snake->dimension(), 16 + 2);
  EXPECT_EQ(snake->measure(), ProblemMeasure::reward);
  EXPECT_FALSE(snake->threshold());
  EXPECT_EQ(snake->default_budget()->evaluations, 600u);
  EXPECT_EQ(snake->describe()["basis_learner"]["optimizer"], "rbm-es");
  EXPECT_FALSE(make_task_family("snake:straight", tiny_snake())->seeded());
  EXPECT_FALSE(make_task_family("fit:B1", tiny_fit())->seeded());
  // Plain tasks, the same for every seed.
  const auto sphere = make_task_family("sphere", {{"dimension", 3}});
  EXPECT_FALSE(sphere->seeded());
  EXPECT_EQ(sphere->measure(), ProblemMeasure::fitness);
  SerialEvaluator serial;
  EXPECT_EQ(sphere->problem(1, serial).task, sphere->problem(2, serial).task);
  EXPECT_TRUE(sphere->problem(1, serial).basis.is_null());
  const auto scratch = make_task_family("fit:T4", {{"basis", "none"}});
  EXPECT_FALSE(scratch->seeded());
  EXPECT_EQ(scratch->dimension(), 57);
  EXPECT_EQ(scratch->measure(), ProblemMeasure::error);  // the same objective, on a fixed (empty) basis
  EXPECT_EQ(scratch->threshold(), 0.9);
  EXPECT_EQ(scratch->default_budget()->evaluations, 20000u * 16u);  // 4 + floor(3 ln 57) = 16
  const auto table = make_task_family("snake-table:left", nlohmann::json::object());
  EXPECT_EQ(table->measure(), ProblemMeasure::reward);
  EXPECT_FALSE(table->threshold());
  EXPECT_EQ(table->default_budget()->evaluations, 600u);
  EXPECT_EQ(fitting_budget(10).evaluations, 20000u * 10u);  // 4 + floor(3 ln 10) = 10
}

TEST(CompositionalProblem, TheBasisIsAFunctionOfTheSeedWhateverTheThreads) {
  for (const auto& [name, settings] : {std::pair{"fit:T4", tiny_fit()}, {"snake:right", tiny_snake()}}) {
    const auto family = make_task_family(name, settings);
    SerialEvaluator serial;
    OpenMpEvaluator parallel(2);
    std::vector<std::string> seen;
    const SeededProblem a = family->problem(3, serial, [&](const BasisProgress& p) {
      EXPECT_EQ(p.seed, 3u);
      if (seen.empty() || seen.back() != p.task) seen.push_back(p.task);
    });
    const SeededProblem b = family->problem(3, parallel);
    const SeededProblem other = family->problem(4, serial);
    EXPECT_EQ(seen, family->describe()["basis"].get<std::vector<std::string>>()) << name;
    EXPECT_EQ(a.basis.dump(), b.basis.dump()) << name;
    EXPECT_NE(a.basis["tasks"].dump(), other.basis["tasks"].dump()) << name;
    EXPECT_EQ(a.basis["basis"]["seed"], 3);
    const Genotype x = sample(family->search_space(), 9);
    EXPECT_EQ(a.task->evaluate(x, {}), b.task->evaluate(x, {})) << name;
    EXPECT_NE(a.task->evaluate(x, {}), other.task->evaluate(x, {})) << name;
    EXPECT_EQ(a.task->dimension(), family->dimension());
  }
}

TEST(CompositionalProblem, AFitBasisFileReplaysAsThePretrainedTask) {
  const auto family = make_task_family("fit:T3", tiny_fit());
  SerialEvaluator serial;
  const SeededProblem problem = family->problem(5, serial);
  const std::filesystem::path file =
      std::filesystem::temp_directory_path() / ("compositional_basis_" + std::to_string(::getpid()) + ".json");
  std::ofstream(file) << problem.basis.dump();
  const auto replay = make_task_family("fit:T3", {{"pretrained", file.string()}, {"samples", tiny_fit()["samples"]}});
  EXPECT_FALSE(replay->seeded());
  const std::shared_ptr<const Task> fixed = replay->problem(99, serial).task;
  for (std::uint64_t s = 0; s < 5; ++s) {
    const Genotype x = sample(family->search_space(), s);
    EXPECT_EQ(problem.task->evaluate(x, {}), fixed->evaluate(x, {}));
  }
  std::filesystem::remove(file);
}

// Every optimiser of the registry (every rbm-es and cma-es variant, every NLopt algorithm) on both families, under
// the same small budget: a finite best that the task confirms, inside the hard bounds, within the budget.
TEST(CompositionalProblem, EveryRegisteredOptimizerRunsOnBothFamilies) {
  constexpr std::uint64_t kBudget = 40;
  for (const auto& [name, settings] : {std::pair{"fit:T4", tiny_fit()}, {"snake:left", tiny_snake()}}) {
    const auto family = make_task_family(name, settings);
    SerialEvaluator serial;
    const SeededProblem problem = family->problem(2, serial);
    const SearchSpace space = family->search_space();
    int optimizers = 0;
    for (const auto& info : registered_optimizers()) {
      SCOPED_TRACE(std::string(name) + " " + info.name);
      ++optimizers;
      const auto optimizer = make_optimizer(info.name, space, nlohmann::json::object(), 2);
      RunOptions options;
      options.budget.max_evaluations = kBudget;
      std::uint64_t before_last = 0, last = 0;
      options.callbacks.push_back([&](const GenerationRecord& r, const Optimizer&) {
        before_last = last;
        last = r.evaluations;
        return true;
      });
      const RunResult r = run(*optimizer, *problem.task, serial, options);
      ASSERT_TRUE(std::isfinite(r.best.fitness));
      ASSERT_EQ(r.best.x.size(), family->dimension());
      EXPECT_EQ(problem.task->evaluate(r.best.x, {}), r.best.fitness);
      EXPECT_TRUE((r.best.x.array() >= space.lower.array()).all() && (r.best.x.array() <= space.upper.array()).all());
      EXPECT_GE(r.evaluations, 1u);
      // The budget is checked before each generation: the last one began below it.
      EXPECT_LT(before_last, kBudget);
      if (r.stop_reason == StopReason::max_evaluations) {
        EXPECT_GE(r.evaluations, kBudget);
      }
    }
    EXPECT_GT(optimizers, 20);  // random search, cma-es and its variants, rbm-es and its variant, NLopt's algorithms
  }
}

TEST(CompositionalProblem, BadInputNamesTheFieldAndValue) {
  struct Case {
    std::string name;
    nlohmann::json settings;
    std::string field;
  };
  const std::vector<Case> cases = {
      {"snake:up", nlohmann::json::object(), "task"},
      {"fit:T9", nlohmann::json::object(), "task"},
      {"fit:T4", {{"basis_learner", {{"optimizer", "nope"}}}}, "fit:T4.basis_learner.optimizer"},
      {"fit:T4", {{"basis_learner", {{"max_epochs", -1}}}}, "fit:T4.basis_learner.max_epochs"},
      {"fit:T4", {{"basis_learner", 3}}, "fit:T4.basis_learner"},
      {"fit:T4", {{"colour", 1}}, "fit:T4.colour"},
      {"fit:T4", {{"tau", -1}}, "fit:T4.tau"},
      {"fit:T4", {{"basis", "some"}}, "fit:T4.basis"},
      {"snake:left", {{"episode", {{"control_steps", 0}}}}, "episode.control_steps"},
      {"snake:left",
       {{"basis_learner", {{"optimizer", "cma-es"}, {"optimizer_parameters", {{"popsize", -3}}}}}},
       "snake:left.basis_learner.optimizer_parameters (cma-es.popsize)"},
      {"snake:left", {{"styles", {"left"}}}, "snake:left.styles"},
  };
  for (const auto& c : cases) {
    try {
      make_task_family(c.name, c.settings);
      ADD_FAILURE() << c.name << " " << c.settings.dump() << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), c.field) << e.what();
      EXPECT_FALSE(e.value().empty()) << e.what();
    }
  }
}

}  // namespace
}  // namespace compctl
