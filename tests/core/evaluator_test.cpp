#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <mutex>
#include <set>
#include <thread>

namespace compctl {
namespace {

// A noisy task: its value depends on the candidate and the context's stream, and it records the threads
// that ran it.
class NoisyTask : public Task {
 public:
  std::string name() const override { return "noisy"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(3, -1, 1); }
  double evaluate(const Genotype& x, const EvalContext& context) const override {
    if (x[0] == 99.0) throw std::runtime_error("candidate refuses");
    if (x[0] == 77.0) return std::nan("");
    Rng rng = context.rng();
    double noise = 0;
    for (int i = 0; i < 1000; ++i) noise += rng.normal();  // enough work for threads to interleave
    return x.squaredNorm() + 1e-3 * noise;
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<NoisyTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

Population make_population(int n) {
  Population pop;
  for (int i = 0; i < n; ++i) pop.push_back(Eigen::Vector3d(i * 0.1, -i * 0.2, 0.3));
  return pop;
}

TEST(Evaluator, OpenMpEqualsSerialBitForBit) {
  NoisyTask task;
  const Population pop = make_population(64);
  SerialEvaluator serial;
  OpenMpEvaluator parallel(2);
  const auto a = serial.evaluate(task, pop, 5, 3);
  const auto b = parallel.evaluate(task, pop, 5, 3);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) EXPECT_EQ(a[i], b[i]) << i;
  // The context really reaches the task: another generation draws other noise.
  EXPECT_NE(a[1], serial.evaluate(task, pop, 5, 4)[1]);
}

TEST(Evaluator, ThrowingCandidateIsReportedWithItsIndexAfterTheLoop) {
  NoisyTask task;
  Population pop = make_population(16);
  pop[11][0] = 99.0;
  pop[5][0] = 99.0;
  for (int threads : {1, 2}) {
    OpenMpEvaluator evaluator(threads);
    try {
      evaluator.evaluate(task, pop, 1, 0);
      FAIL() << "no exception";
    } catch (const EvaluationError& e) {
      EXPECT_EQ(e.index(), 5u);
      EXPECT_EQ(e.original_message(), "candidate refuses");
      EXPECT_NE(std::string(e.what()).find("candidate 5"), std::string::npos);
    }
  }
  SerialEvaluator serial;
  EXPECT_THROW(serial.evaluate(task, pop, 1, 0), EvaluationError);
}

TEST(Evaluator, NonFiniteFitnessIsPassedOnNotHidden) {
  NoisyTask task;
  Population pop = make_population(4);
  pop[2][0] = 77.0;
  OpenMpEvaluator evaluator(2);
  const auto f = evaluator.evaluate(task, pop, 1, 0);
  EXPECT_TRUE(std::isnan(f[2]));
  EXPECT_TRUE(std::isfinite(f[1]));
}

class CountingTask : public NoisyTask {
 public:
  explicit CountingTask(ThreadSafety safety, std::shared_ptr<std::atomic<int>> clones)
      : safety_(safety), clones_(std::move(clones)) {}
  ThreadSafety thread_safety() const override { return safety_; }
  std::unique_ptr<Task> clone() const override {
    ++*clones_;
    return std::make_unique<CountingTask>(*this);
  }
  double evaluate(const Genotype& x, const EvalContext& c) const override {
    {
      std::lock_guard lock(seen_->mutex);
      seen_->threads.insert(std::this_thread::get_id());
    }
    return NoisyTask::evaluate(x, c);
  }
  std::size_t distinct_threads() const { return seen_->threads.size(); }

 private:
  struct Seen {
    std::mutex mutex;
    std::set<std::thread::id> threads;
  };
  ThreadSafety safety_;
  std::shared_ptr<std::atomic<int>> clones_;
  std::shared_ptr<Seen> seen_ = std::make_shared<Seen>();  // shared with clones
};

TEST(Evaluator, HonoursDeclaredThreadSafety) {
  auto clones = std::make_shared<std::atomic<int>>(0);
  OpenMpEvaluator evaluator(2);
  CountingTask unsafe(ThreadSafety::none, clones);
  evaluator.evaluate(unsafe, make_population(32), 1, 0);
  EXPECT_EQ(unsafe.distinct_threads(), 1u);
  EXPECT_EQ(*clones, 0);

  CountingTask basic(ThreadSafety::basic, clones);
  evaluator.evaluate(basic, make_population(32), 1, 0);
  EXPECT_EQ(*clones, 2);  // one copy per thread
}

TEST(Evaluator, RejectsBadThreadCountAndUnknownName) {
  EXPECT_THROW(OpenMpEvaluator(0), ConfigError);
  EXPECT_THROW(make_evaluator("gpu", 2), ConfigError);
  EXPECT_EQ(make_evaluator("serial", 2)->name(), "serial");
}

}  // namespace
}  // namespace compctl
