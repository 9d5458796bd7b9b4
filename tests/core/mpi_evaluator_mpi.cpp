// Tests of core/mpi_evaluator.* and core/mpi_units.*, run as one MPI job (CTest: mpiexec -n 3): rank 0 runs
// GoogleTest and asserts, ranks 1 and 2 serve evaluations and units, every rank exits with the result. With
// --throwing-run the program instead runs an optimiser on a task that throws on the workers and ends as the compctl
// program does (tests/bench/compctl_mpi_test.cpp checks every rank's exit code).
#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/core/mpi_evaluator.hpp>
#include <compctl/core/mpi_session.hpp>
#include <compctl/core/mpi_units.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/core/run.hpp>
#include <compctl/core/units.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/registry.hpp>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <set>
#include <string>
#include <thread>
#include <vector>

namespace {

using namespace compctl;

// A fitness that depends on the evaluation context, so that a candidate evaluated with the wrong index,
// generation or seed shows.
class ContextTask final : public Task {
 public:
  std::string name() const override { return "test:context"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(3, -1.0, 1.0); }
  double evaluate(const Genotype& x, const EvalContext& context) const override {
    Rng rng = context.rng();
    return x.sum() + rng.normal();
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<ContextTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

// Throws for the candidates whose index is listed in "fail".
class ThrowingTask final : public Task {
 public:
  explicit ThrowingTask(const std::vector<std::uint64_t>& fail) : fail_(fail.begin(), fail.end()) {}
  std::string name() const override { return "test:throws"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(4, -1.0, 1.0); }
  double evaluate(const Genotype& x, const EvalContext& context) const override {
    if (fail_.contains(context.index)) {
      std::string message = "test:throws: candidate ";
      message += std::to_string(context.index);
      throw std::runtime_error(message);
    }
    return x.squaredNorm();
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<ThrowingTask>(*this); }
  nlohmann::json describe() const override {
    return {{"name", name()}, {"fail", std::vector<std::uint64_t>(fail_.begin(), fail_.end())}};
  }

 private:
  std::set<std::uint64_t> fail_;
};

// Mutable scratch space: ThreadSafety::basic, so every worker thread needs a copy of its own.
class ScratchTask final : public Task {
 public:
  std::string name() const override { return "test:scratch"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(6, -2.0, 2.0); }
  double evaluate(const Genotype& x, const EvalContext& context) const override {
    scratch_ = x.array().square();
    for (int r = 0; r < 200; ++r) scratch_ = (scratch_.array() * 0.999 + 0.001).matrix();
    return scratch_.sum() + static_cast<double>(context.index % 3);
  }
  ThreadSafety thread_safety() const override { return ThreadSafety::basic; }
  std::unique_ptr<Task> clone() const override { return std::make_unique<ScratchTask>(); }
  nlohmann::json describe() const override { return {{"name", name()}}; }

 private:
  mutable Eigen::VectorXd scratch_;
};

// Costs differ by candidate (a busy loop of 0 to 6 units of about 0.25 ms), as snake episodes do.
class UnevenTask final : public Task {
 public:
  std::string name() const override { return "test:uneven"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(2, -1.0, 1.0); }
  double evaluate(const Genotype& x, const EvalContext& context) const override {
    double acc = x[0];
    const int units = static_cast<int>(context.index % 7);
    for (int i = 0; i < units * 100000; ++i) acc = acc * 0.9999999 + x[1];
    return acc;
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<UnevenTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

// Built on rank 0 only: its description names no registered task, so the workers cannot rebuild it.
class UnregisteredTask final : public Task {
 public:
  std::string name() const override { return "test:unregistered"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(2, -1.0, 1.0); }
  double evaluate(const Genotype& x, const EvalContext&) const override { return x.sum(); }
  std::unique_ptr<Task> clone() const override { return std::make_unique<UnregisteredTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

void register_test_tasks() {
  register_task({"test:context", "", [](const nlohmann::json&) { return std::make_unique<ContextTask>(); }});
  register_task({"test:throws", "", [](const nlohmann::json& s) {
                   return std::make_unique<ThrowingTask>(s.value("fail", std::vector<std::uint64_t>{}));
                 }});
  register_task({"test:scratch", "", [](const nlohmann::json&) { return std::make_unique<ScratchTask>(); }});
  register_task({"test:uneven", "", [](const nlohmann::json&) { return std::make_unique<UnevenTask>(); }});
}

MpiSession& session() { return *MpiSession::current(); }

Population population(const Task& task, std::size_t size, std::uint64_t seed) {
  Rng rng(seed);
  const SearchSpace space = task.search_space();
  Population p;
  for (std::size_t k = 0; k < size; ++k) {
    Genotype x(space.dimension());
    for (Eigen::Index i = 0; i < x.size(); ++i) x[i] = rng.uniform(space.init_lower[i], space.init_upper[i]);
    p.push_back(x);
  }
  return p;
}

// The bits of each fitness: equal vectors of these mean bit-identical results (NaN and -0 included).
std::vector<std::uint64_t> bits(const std::vector<double>& values) {
  std::vector<std::uint64_t> out(values.size());
  std::memcpy(out.data(), values.data(), values.size() * sizeof(double));
  return out;
}

std::vector<double> serial(const Task& task, const Population& p, std::uint64_t seed, std::uint64_t generation) {
  SerialEvaluator evaluator;
  return evaluator.evaluate(task, p, seed, generation);
}

struct Layout {
  int threads;
  std::size_t per_message;
  int workers;
};

std::string text(const Layout& l) {
  std::string t = "threads ";
  t += std::to_string(l.threads);
  t += ", per message ";
  t += std::to_string(l.per_message);
  t += ", workers ";
  t += std::to_string(l.workers);
  return t;
}

const std::vector<Layout> kLayouts = {{1, 0, 0}, {2, 0, 0}, {1, 1, 0}, {2, 3, 0}, {1, 100, 0}, {2, 1, 1}, {1, 0, 1}};

void expect_same_as_serial(const Task& task, std::size_t size, std::uint64_t seed, std::uint64_t generation) {
  const Population p = population(task, size, seed + generation);
  const std::vector<double> expected = serial(task, p, seed, generation);
  for (const Layout& layout : kLayouts) {
    MpiEvaluator evaluator(session(), {layout.threads, layout.per_message, layout.workers, 0.0});
    // Twice: the second batch uses the measured cost (automatic chunks) and the cached task.
    for (int repeat = 0; repeat < 2; ++repeat)
      EXPECT_EQ(bits(evaluator.evaluate(task, p, seed, generation)), bits(expected))
          << task.name() << ", " << text(layout);
  }
}

TEST(MpiEvaluator, RunsOnThreeRanks) {
  ASSERT_EQ(session().size(), 3) << "CTest launches this program with mpiexec -n 3";
  MpiEvaluator evaluator(session());
  EXPECT_EQ(evaluator.workers(), 2);
  const nlohmann::json d = evaluator.describe();
  EXPECT_EQ(d["name"], "mpi");
  EXPECT_EQ(d["ranks"], 3);
  EXPECT_EQ(d["workers"], 2);
  EXPECT_EQ(d["threads"], 1);
  EXPECT_EQ(d["candidates_per_message"], "auto");
}

TEST(MpiEvaluator, TestFunctionsBitIdenticalToSerial) {
  for (const char* name : {"sphere", "ellipsoid", "rosenbrock", "rastrigin", "ackley"}) {
    const auto task = make_task(name, {{"dimension", 13}});
    expect_same_as_serial(*task, 37, 5, 2);
  }
}

TEST(MpiEvaluator, CandidatesSeeTheirOwnContext) {
  const ContextTask task;
  expect_same_as_serial(task, 29, 11, 0);
  expect_same_as_serial(task, 29, 11, 7);
  expect_same_as_serial(task, 1, 12, 3);
}

TEST(MpiEvaluator, FunctionFittingTaskBitIdenticalToSerial) {
  const auto task = make_task("fit:T4", {});
  expect_same_as_serial(*task, 12, 3, 1);
}

// A compositional task on top of a saved basis: the workers load the same file the description names.
TEST(MpiEvaluator, PretrainedCompositionalTaskBitIdenticalToSerial) {
  CompositionalController basis(3.0);
  Rng rng(17);
  for (std::size_t k = 0; k < 2; ++k) {
    auto sub = std::make_unique<RecurrentNetwork>();
    Eigen::VectorXd p(sub->parameter_count());
    for (Eigen::Index i = 0; i < p.size(); ++i) p[i] = rng.uniform(-1.0, 1.0);
    sub->set_parameters(p);
    Eigen::VectorXd gating(static_cast<Eigen::Index>(k) + 1);
    for (Eigen::Index i = 0; i < gating.size(); ++i) gating[i] = rng.uniform(-1.0, 1.0);
    basis.add_task(std::move(sub), gating, k == 0 ? "B1" : "B2");
  }
  const std::filesystem::path path =
      std::filesystem::temp_directory_path() / ("compctl_mpi_basis_" + std::to_string(::getpid()) + ".json");
  basis.save(path.string());
  const auto task = make_task("fit:T4", {{"pretrained", path.string()}});
  EXPECT_GT(task->dimension(), 2);  // a new sub-controller and a gating row of 3
  expect_same_as_serial(*task, 10, 6, 2);
  std::filesystem::remove(path);
}

TEST(MpiEvaluator, SnakeTaskBitIdenticalToSerial) {
  const auto task = make_task("snake-table:left", {});
  const Population p = population(*task, 8, 9);
  const std::vector<double> expected = serial(*task, p, 1, 0);
  for (const Layout& layout : {Layout{1, 0, 0}, Layout{2, 1, 0}}) {
    MpiEvaluator evaluator(session(), {layout.threads, layout.per_message, layout.workers, 0.0});
    EXPECT_EQ(bits(evaluator.evaluate(*task, p, 1, 0)), bits(expected)) << text(layout);
  }
}

TEST(MpiEvaluator, BasicThreadSafetyTasksGetACopyPerThread) {
  const ScratchTask task;
  expect_same_as_serial(task, 40, 2, 4);
}

TEST(MpiEvaluator, UnevenCostsBitIdenticalToSerial) {
  const UnevenTask task;
  expect_same_as_serial(task, 21, 8, 1);
}

TEST(MpiEvaluator, FollowsTaskChangesAndServesSeveralEvaluators) {
  const auto sphere = make_task("sphere", {{"dimension", 5}});
  const auto shifted = make_task("rastrigin", {{"dimension", 5}});
  const Population p = population(*sphere, 17, 1);
  MpiEvaluator first(session());
  MpiEvaluator second(session(), {2, 2, 0, 0.0});
  for (int round = 0; round < 3; ++round) {
    EXPECT_EQ(bits(first.evaluate(*sphere, p, 1, 0)), bits(serial(*sphere, p, 1, 0)));
    EXPECT_EQ(bits(first.evaluate(*shifted, p, 1, 0)), bits(serial(*shifted, p, 1, 0)));
    EXPECT_EQ(bits(second.evaluate(*sphere, p, 1, 0)), bits(serial(*sphere, p, 1, 0)));
  }
}

TEST(MpiEvaluator, ThrowingTaskReportsTheLowestIndexAndTheWorkersGoOn) {
  const ThrowingTask task({20, 5, 9});
  const Population p = population(task, 24, 4);
  for (const Layout& layout : kLayouts) {
    MpiEvaluator evaluator(session(), {layout.threads, layout.per_message, layout.workers, 0.0});
    try {
      evaluator.evaluate(task, p, 1, 0);
      ADD_FAILURE() << "no EvaluationError, " << text(layout);
    } catch (const EvaluationError& e) {
      EXPECT_EQ(e.index(), 5u) << text(layout);
      EXPECT_EQ(e.original_message(), "test:throws: candidate 5") << text(layout);
      EXPECT_STREQ(e.what(), "evaluation of candidate 5 failed: test:throws: candidate 5");
    }
    // Every chunk came back before the error was thrown: the next batch gets its own results only.
    const ThrowingTask fine({});
    EXPECT_EQ(bits(evaluator.evaluate(fine, p, 1, 1)), bits(serial(fine, p, 1, 1))) << text(layout);
  }
}

TEST(MpiEvaluator, TaskTheWorkersCannotRebuildIsAConfigErrorNamingTheRank) {
  const UnregisteredTask task;
  const Population p = population(task, 6, 1);
  MpiEvaluator evaluator(session());
  try {
    evaluator.evaluate(task, p, 1, 0);
    ADD_FAILURE() << "no ConfigError";
  } catch (const ConfigError& e) {
    const std::string what = e.what();
    EXPECT_EQ(e.field(), "task");
    EXPECT_NE(what.find("MPI rank "), std::string::npos) << what;
    EXPECT_NE(what.find("cannot rebuild the task from its description"), std::string::npos) << what;
    EXPECT_NE(what.find("test:unregistered"), std::string::npos) << what;
  }
  const auto sphere = make_task("sphere", {{"dimension", 2}});
  EXPECT_EQ(bits(evaluator.evaluate(*sphere, p, 1, 0)), bits(serial(*sphere, p, 1, 0)));
}

TEST(MpiEvaluator, EmptyBatchNeedsNoWorker) {
  MpiEvaluator evaluator(session());
  const auto sphere = make_task("sphere", {{"dimension", 2}});
  EXPECT_TRUE(evaluator.evaluate(*sphere, {}, 1, 0).empty());
}

TEST(MpiEvaluator, InvalidSettingsAreConfigErrors) {
  EXPECT_THROW(MpiEvaluator(session(), {0, 0, 0, 0.0}), ConfigError);
  EXPECT_THROW(MpiEvaluator(session(), {1, 0, 3, 0.0}), ConfigError);
  EXPECT_THROW(MpiEvaluator(session(), {1, 0, -1, 0.0}), ConfigError);
  EXPECT_THROW(MpiEvaluator(session(), {1, 0, 0, -1.0}), ConfigError);
  try {
    MpiEvaluator(session(), {1, 0, 5, 0.0});
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "mpi.workers");
    EXPECT_EQ(e.value(), "5");
  }
}

TEST(MpiEvaluator, ChunksFollowTheMeasuredCost) {
  MpiEvaluator evaluator(session(), {2, 0, 0, 0.0});
  // Cost unknown: one candidate per worker thread.
  EXPECT_EQ(evaluator.candidates_per_message(64), 2u);
  // Cheap evaluations: as many per message as still leaves 4 messages per worker to balance.
  const auto sphere = make_task("sphere", {{"dimension", 4}});
  evaluator.evaluate(*sphere, population(*sphere, 64, 1), 1, 0);
  EXPECT_EQ(evaluator.candidates_per_message(64), 8u);
  EXPECT_EQ(evaluator.candidates_per_message(3), 2u);
  // Costly ones (0 to 1.5 ms): back to a few per message.
  const UnevenTask uneven;
  evaluator.evaluate(uneven, population(uneven, 64, 1), 1, 0);
  EXPECT_LT(evaluator.candidates_per_message(64), 8u);
  EXPECT_GE(evaluator.candidates_per_message(64), 2u);
  // A fixed setting wins, up to the batch size.
  MpiEvaluator fixed(session(), {1, 5, 0, 0.0});
  EXPECT_EQ(fixed.candidates_per_message(64), 5u);
  EXPECT_EQ(fixed.candidates_per_message(3), 3u);
}

TEST(MpiEvaluator, RunLoopGivesTheSerialRecord) {
  const auto task = make_task("rosenbrock", {{"dimension", 6}});
  RunOptions options;
  options.budget.max_evaluations = 1500;
  SerialEvaluator serial_evaluator;
  MpiEvaluator mpi_evaluator(session(), {2, 0, 0, 0.0});
  const auto a = make_optimizer("cma-es", task->search_space(), nlohmann::json::object(), 4);
  const auto b = make_optimizer("cma-es", task->search_space(), nlohmann::json::object(), 4);
  const RunResult expected = run(*a, *task, serial_evaluator, options);
  const RunResult got = run(*b, *task, mpi_evaluator, options);
  EXPECT_GT(got.generations, 10u);
  EXPECT_EQ(got.to_json(false).dump(), expected.to_json(false).dump());
}

// The units of the MpiUnitExecutor tests: {"square": x, "sleep_ms": t} -> {"square": x * x, "rank": the rank
// that ran it} after t ms; {"throw": message} throws it.
nlohmann::json test_unit(const nlohmann::json& unit) {
  if (unit.contains("throw")) throw std::runtime_error(unit["throw"].get<std::string>());
  std::this_thread::sleep_for(std::chrono::milliseconds(unit.value("sleep_ms", 0)));
  const double x = unit.at("square").get<double>();
  return {{"square", x * x}, {"rank", MpiSession::current()->rank()}};
}

// Units of uneven length: k = 0 mod 5 sleep 20 ms, the others 1 ms.
std::vector<nlohmann::json> uneven_units(int n) {
  std::vector<nlohmann::json> units;
  for (int k = 0; k < n; ++k) units.push_back({{"square", k}, {"sleep_ms", k % 5 == 0 ? 20 : 1}});
  return units;
}

TEST(MpiUnitExecutor, EveryUnitOnceWithItsResultSpreadOverBothWorkers) {
  MpiUnitExecutor executor(session());
  EXPECT_EQ(executor.describe()["workers"], 2);
  std::vector<double> squares(30, -1.0);
  std::set<int> ranks;
  int calls = 0;
  executor.run(uneven_units(30), [&](std::size_t k, UnitOutcome& outcome) {
    ++calls;
    ASSERT_TRUE(outcome.error.empty()) << outcome.error;
    squares[k] = outcome.result["square"].get<double>();
    ranks.insert(outcome.result["rank"].get<int>());
  });
  EXPECT_EQ(calls, 30);
  for (std::size_t k = 0; k < squares.size(); ++k) EXPECT_EQ(squares[k], static_cast<double>(k * k)) << k;
  EXPECT_EQ(ranks, (std::set<int>{1, 2}));
}

TEST(MpiUnitExecutor, SameOutcomesAsThreads) {
  std::vector<nlohmann::json> units = uneven_units(12);
  units[7] = {{"throw", "unit 7 cannot"}};
  std::vector<std::string> over_mpi(units.size()), on_threads(units.size());
  auto text = [](UnitOutcome& o) { return o.error.empty() ? o.result["square"].dump() : "error: " + o.error; };
  MpiUnitExecutor(session()).run(units, [&](std::size_t k, UnitOutcome& o) { over_mpi[k] = text(o); });
  ThreadUnitExecutor(test_unit, 2).run(units, [&](std::size_t k, UnitOutcome& o) { on_threads[k] = text(o); });
  EXPECT_EQ(over_mpi, on_threads);
  EXPECT_EQ(over_mpi[7], "error: unit 7 cannot");
}

TEST(MpiUnitExecutor, AThrowingDoneEndsTheUnitsUnderWayThenIsRethrownAndTheWorkersGoOn) {
  MpiUnitExecutor executor(session());
  int calls = 0;
  EXPECT_THROW(executor.run(uneven_units(40),
                            [&](std::size_t, UnitOutcome&) {
                              if (++calls == 2) throw std::runtime_error("disk full");
                            }),
               std::runtime_error);
  EXPECT_EQ(calls, 2);
  int later = 0;
  executor.run(uneven_units(4), [&](std::size_t, UnitOutcome&) { ++later; });
  EXPECT_EQ(later, 4);
}

TEST(MpiUnitExecutor, EvaluationsAndUnitsShareTheWorkers) {
  const auto task = make_task("sphere", {{"dimension", 3}});
  MpiEvaluator evaluator(session());
  SerialEvaluator serial;
  Population batch(7, Genotype::Constant(3, 0.5));
  EXPECT_EQ(evaluator.evaluate(*task, batch, 1, 0), serial.evaluate(*task, batch, 1, 0));
  int calls = 0;
  MpiUnitExecutor(session()).run(uneven_units(5), [&](std::size_t, UnitOutcome&) { ++calls; });
  EXPECT_EQ(calls, 5);
  EXPECT_EQ(evaluator.evaluate(*task, batch, 1, 1), serial.evaluate(*task, batch, 1, 1));
}

// What compctl's main does with an EvaluationError, on a task that throws on the workers: print it on rank
// 0, stop the workers with exit code 1, and every rank exits with it.
int throwing_run() {
  int code = 0;
  if (session().rank() == 0) {
    try {
      const ThrowingTask task({5, 9});
      MpiEvaluator evaluator(session());
      const auto optimizer = make_optimizer("random-search", task.search_space(), nlohmann::json::object(), 1);
      RunOptions options;
      options.budget.max_evaluations = 1000;
      run(*optimizer, task, evaluator, options);
    } catch (const EvaluationError& e) {
      std::fprintf(stderr, "error: %s\n", e.what());
      code = 1;
    }
    stop_evaluation_workers(session(), code);
  } else {
    code = serve_evaluations(session(), task_from_description);
  }
  return code;
}

}  // namespace

int main(int argc, char** argv) {
  MpiSession mpi;
  register_test_tasks();
  if (argc > 1 && std::string(argv[1]) == "--throwing-run") return throwing_run();
  if (mpi.rank() > 0) return serve_evaluations(mpi, task_from_description, test_unit);
  ::testing::InitGoogleTest(&argc, argv);
  const int code = RUN_ALL_TESTS();
  stop_evaluation_workers(mpi, code);
  return code;
}
