#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>

#include <gtest/gtest.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <set>
#include <span>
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

// Whether a batch runs serially, in a region or partly both (the measured first candidate), the bits are
// the serial evaluator's.
TEST(Evaluator, EveryPathGivesTheSerialBits) {
  NoisyTask task;
  SerialEvaluator serial;
  OpenMpEvaluator measured(2, Parallelism::measured);
  OpenMpEvaluator always(2, Parallelism::always);
  OpenMpEvaluator one(1);
  for (int size : {1, 2, 3, 64}) {
    const Population pop = make_population(size);
    for (std::uint64_t generation = 0; generation < 3; ++generation) {
      const auto expected = serial.evaluate(task, pop, 5, generation);
      EXPECT_EQ(measured.evaluate(task, pop, 5, generation), expected) << size;
      EXPECT_EQ(always.evaluate(task, pop, 5, generation), expected) << size;
      EXPECT_EQ(one.evaluate(task, pop, 5, generation), expected) << size;
    }
  }
  EXPECT_GT(always.parallel_batches(), 0u);
  EXPECT_EQ(one.parallel_batches(), 0u);
}

class CheapTask : public Task {
 public:
  std::string name() const override { return "cheap"; }
  SearchSpace search_space() const override { return SearchSpace::unbounded(3, -1, 1); }
  double evaluate(const Genotype& x, const EvalContext&) const override { return x.squaredNorm(); }
  std::unique_ptr<Task> clone() const override { return std::make_unique<CheapTask>(*this); }
  nlohmann::json describe() const override { return {{"name", name()}}; }
};

// A single candidate never pays for waking a thread, whatever it costs; two do when the user says always.
TEST(Evaluator, NoRegionForOneCandidate) {
  CheapTask task;
  OpenMpEvaluator measured(2);
  OpenMpEvaluator always(2, Parallelism::always);
  for (std::uint64_t generation = 0; generation < 20; ++generation) {
    measured.evaluate(task, make_population(1), 1, generation);
    always.evaluate(task, make_population(1), 1, generation);
  }
  EXPECT_EQ(always.parallel_batches(), 0u);
  EXPECT_EQ(measured.parallel_batches(), 0u);
  always.evaluate(task, make_population(2), 1, 0);
  EXPECT_EQ(always.parallel_batches(), 1u);
}

// Nanoseconds of work per candidate never pay for a region: a batch of 16 whose work is below the cheapest
// region (4 us) is done serially. The premise is checked here
// with a margin of 2, timed as the evaluator times (clock to clock): 70-80 ns a candidate under
// ThreadSanitizer, where a batch of 64 was at the threshold and once got a region.
TEST(Evaluator, NoRegionForCheapWork) {
#if defined(__SANITIZE_THREAD__) || defined(__SANITIZE_ADDRESS__) || \
    (defined(__has_feature) && (__has_feature(thread_sanitizer) || __has_feature(address_sanitizer)))
  // The choice is made from measured times, and the sanitizers' are slower and noisy: in CI's ten TSan repeats a
  // descheduled batch once measured above the floor and rightly opened a region, and so did one ASan run beside
  // the paper tests. The Release suite checks it.
  GTEST_SKIP() << "a measured choice; a sanitizer's timings are not the machine's";
#endif
  CheapTask task;
  const Population pop = make_population(16);
  double cheapest = std::numeric_limits<double>::infinity();
  auto last = std::chrono::steady_clock::now();
  for (const Genotype& x : pop) {
    volatile double value = task.evaluate(x, {1, 0, 0});
    (void)value;
    const auto now = std::chrono::steady_clock::now();
    cheapest = std::min(cheapest, std::chrono::duration<double>(now - last).count());
    last = now;
  }
  if (static_cast<double>(pop.size()) * cheapest > 2e-6)
    GTEST_SKIP() << "a cheap candidate costs " << cheapest << " s here (a sanitizer build?)";
  OpenMpEvaluator measured(2);
  for (std::uint64_t generation = 0; generation < 20; ++generation) measured.evaluate(task, pop, 1, generation);
  // Whether the region's overhead gets measured is left open: the evaluator's own first timings include cold
  // calls (under TSan two of them reached the 4 us floor once, and it measured 111 us a region).
  EXPECT_EQ(measured.parallel_batches(), 0u);
}

class SlowTask : public CheapTask {
 public:
  double evaluate(const Genotype& x, const EvalContext& context) const override {
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
    return CheapTask::evaluate(x, context);
  }
};

// Milliseconds per candidate are worth a region: the first batch runs two candidates serially to measure
// them and shares the rest. A region costs microseconds on an idle machine; with ten times more runnable
// threads than cores, waking a thread was measured at 70 ms, and then even this batch rightly stays serial.
TEST(Evaluator, SlowCandidatesGetARegion) {
  SlowTask task;
  OpenMpEvaluator measured(2);
  for (std::uint64_t generation = 0; generation < 3; ++generation)
    measured.evaluate(task, make_population(8), 1, generation);
  if (4 * measured.region_seconds() > 0.060)
    GTEST_SKIP() << "a region costs " << measured.region_seconds() << " s on this machine now (too loaded)";
  EXPECT_GE(measured.parallel_batches(), 1u);
}

TEST(Evaluator, ThrowingCandidateIsReportedWithItsIndexAfterTheLoop) {
  NoisyTask task;
  Population pop = make_population(16);
  pop[11][0] = 99.0;
  pop[5][0] = 99.0;
  for (int threads : {1, 2}) {
    OpenMpEvaluator evaluator(threads, Parallelism::always);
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

// A task evaluated in batches of three: the evaluators hand it chunks, the bits stay the serial ones, and a
// candidate that throws inside a batch is still reported with its own index.
class BatchedNoisyTask : public NoisyTask {
 public:
  std::size_t batch_size() const override { return 3; }
  void evaluate_batch(std::span<const Genotype> candidates, const EvalContext& first,
                      std::span<double> fitness) const override {
    if (candidates.size() > 3) throw std::logic_error("a chunk larger than batch_size()");
    batches_ += 1;
    NoisyTask::evaluate_batch(candidates, first, fitness);
  }
  std::unique_ptr<Task> clone() const override { return std::make_unique<BatchedNoisyTask>(); }
  mutable std::atomic<int> batches_{0};
};

TEST(Evaluator, BatchesGiveTheSerialBitsAndTheirErrorsTheirIndex) {
  NoisyTask plain;
  BatchedNoisyTask batched;
  SerialEvaluator serial;
  OpenMpEvaluator always(2, Parallelism::always);
  OpenMpEvaluator measured(2, Parallelism::measured);
  for (int size : {1, 2, 7, 64}) {
    const Population pop = make_population(size);
    const auto expected = serial.evaluate(plain, pop, 5, 1);
    EXPECT_EQ(serial.evaluate(batched, pop, 5, 1), expected) << size;
    EXPECT_EQ(always.evaluate(batched, pop, 5, 1), expected) << size;
    EXPECT_EQ(measured.evaluate(batched, pop, 5, 1), expected) << size;
  }
  EXPECT_GT(batched.batches_.load(), 0);
  Population pop = make_population(16);
  pop[7][0] = 99.0;
  pop[13][0] = 99.0;
  for (Evaluator* evaluator : std::initializer_list<Evaluator*>{&serial, &always}) {
    try {
      evaluator->evaluate(batched, pop, 1, 0);
      FAIL() << "no exception";
    } catch (const EvaluationError& e) {
      EXPECT_EQ(e.index(), 7u) << evaluator->name();
      EXPECT_EQ(e.original_message(), "candidate refuses");
    }
  }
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
  OpenMpEvaluator evaluator(2, Parallelism::always);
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
