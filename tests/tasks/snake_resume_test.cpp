// Resuming the snake training part-way (SnakeTrainingState, train_snake with SnakeTrainingOptions): the checkpoint
// support of tasks/snake_locomotion.*. A training interrupted anywhere and resumed from its last saved state,
// after a trip through JSON text as in a checkpoint file, must end with the uninterrupted result, bit for bit, on
// any thread count.
#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/tasks/experiments/snake_experiment.hpp>
#include <compctl/tasks/experiments/snake_training.hpp>
#include <functional>
#include <initializer_list>
#include <memory>
#include <stdexcept>
#include <string>
#include <vector>

namespace compctl {
namespace {

// Short episodes and 5 generations of rbm-es (9 episodes each) per style keep this fast.
SnakeExperiment small_experiment() {
  SnakeExperiment e;
  e.locomotion.episode.control_steps = 20;
  e.learner.max_evaluations = 45;
  return e;
}

constexpr std::uint64_t kSeed = 6;
constexpr std::uint64_t kGenerations = 5;  // per style
constexpr std::uint64_t kEvery = 2;

std::unique_ptr<Evaluator> evaluator_for(int threads) {
  if (threads == 1) return std::make_unique<SerialEvaluator>();
  return std::make_unique<OpenMpEvaluator>(threads);
}

// Every state a training saves (every kEvery generations and after each style), as checkpoint text.
std::vector<std::string> saved_states(const SnakeExperiment& e, SnakeTrainingResult& result) {
  std::vector<std::string> states;
  SnakeTrainingOptions options;
  options.save_every = kEvery;
  options.save = [&](const SnakeTrainingState& s) { states.push_back(s.to_json().dump()); };
  SerialEvaluator evaluator;
  result = train_snake(e, evaluator, kSeed, options);
  return states;
}

// A saved state without its wall times (every "seconds" member, wherever it is), as text.
std::string without_timings(const std::string& state_text) {
  std::function<void(nlohmann::json&)> strip = [&](nlohmann::json& j) {
    if (j.is_object()) j.erase("seconds");
    if (j.is_structured())
      for (auto& value : j) strip(value);
  };
  nlohmann::json j = nlohmann::json::parse(state_text);
  strip(j);
  return j.dump();
}

struct Interrupted : std::runtime_error {
  Interrupted() : std::runtime_error("interrupted") {}
};

class SnakeResume : public ::testing::TestWithParam<int> {};

TEST_P(SnakeResume, InterruptedAnywhereAndResumedGivesTheUninterruptedResultBitForBit) {
  const int threads = GetParam();
  const SnakeExperiment e = small_experiment();
  const std::size_t styles = e.locomotion.styles.size();
  SerialEvaluator serial;
  const SnakeTrainingResult plain = train_snake(e, serial, kSeed);
  const std::string expected = plain.to_json(false).dump();
  const std::string expected_controller = plain.controller.to_json().dump();
  ASSERT_EQ(plain.styles.size(), styles);
  for (const SnakeStyleResult& s : plain.styles) ASSERT_EQ(s.training.epochs, kGenerations);

  SnakeTrainingResult saving_run;
  const std::vector<std::string> states = saved_states(e, saving_run);
  ASSERT_EQ(saving_run.to_json(false).dump(), expected);           // saving changes nothing
  EXPECT_EQ(states.size(), styles * (kGenerations / kEvery + 1));  // generations 2 and 4 of each style, and its end
  EXPECT_TRUE(SnakeTrainingState::from_json(nlohmann::json::parse(states.back())).finished);

  // Interrupt the training at save number `stop` (the save throws, as if the process died right after the write),
  // then resume from the last saved state, through JSON text: part-way through the first style, at its end, at
  // the second save of the second style, the first of the third, and once all is done.
  for (const std::size_t stop : std::initializer_list<std::size_t>{0, 2, 4, 6, 8}) {
    std::string last;
    std::size_t saves = 0;
    SnakeTrainingOptions first;
    first.save_every = kEvery;
    first.save = [&](const SnakeTrainingState& s) {
      last = s.to_json().dump();
      if (saves++ == stop) throw Interrupted();
    };
    const std::unique_ptr<Evaluator> a = evaluator_for(threads);
    EXPECT_THROW(train_snake(e, *a, kSeed, first), Interrupted);
    ASSERT_TRUE(without_timings(last) == without_timings(states[stop])) << "save " << stop;

    const SnakeTrainingState state = SnakeTrainingState::from_json(nlohmann::json::parse(last));
    EXPECT_EQ(state.to_json().dump(), last);  // the state round-trips bit for bit
    SnakeTrainingOptions again;
    again.resume = &state;
    again.save_every = kEvery;
    std::vector<std::string> later;
    again.save = [&](const SnakeTrainingState& s) { later.push_back(s.to_json().dump()); };
    std::uint64_t generations_run = 0;
    again.callback = [&](std::size_t, std::size_t, const GenerationRecord&, const Optimizer&) {
      ++generations_run;
      return true;
    };
    const std::unique_ptr<Evaluator> b = evaluator_for(threads);
    const SnakeTrainingResult resumed = train_snake(e, *b, kSeed, again);
    const std::uint64_t done = kGenerations * state.done.size() + (state.current ? state.current->run.generations : 0);
    EXPECT_EQ(generations_run, kGenerations * styles - done) << "save " << stop;  // it went on, not over
    EXPECT_EQ(resumed.to_json(false).dump(), expected) << threads << " threads, resumed from save " << stop;
    EXPECT_EQ(resumed.controller.to_json().dump(), expected_controller);
    // The resumed training saves what the uninterrupted one saved after that point.
    ASSERT_EQ(later.size(), states.size() - stop - 1) << "save " << stop;
    for (std::size_t i = 0; i < later.size(); ++i)
      EXPECT_TRUE(without_timings(later[i]) == without_timings(states[stop + 1 + i])) << "save " << stop + 1 + i;
  }
}

INSTANTIATE_TEST_SUITE_P(Threads, SnakeResume, ::testing::Values(1, 2));

TEST(SnakeResume, RefusesAStateOfAnotherTraining) {
  const SnakeExperiment e = small_experiment();
  SnakeTrainingResult result;
  const std::vector<std::string> states = saved_states(e, result);
  // After the first style, and part-way through the second.
  const SnakeTrainingState after_one = SnakeTrainingState::from_json(nlohmann::json::parse(states.at(2)));
  ASSERT_EQ(after_one.done.size(), 1u);
  ASSERT_FALSE(after_one.current.has_value());
  const SnakeTrainingState midway = SnakeTrainingState::from_json(nlohmann::json::parse(states.at(3)));
  ASSERT_TRUE(midway.current.has_value());
  SerialEvaluator evaluator;
  SnakeTrainingOptions options;
  options.resume = &after_one;
  EXPECT_THROW(train_snake(e, evaluator, kSeed + 1, options), StateError);
  SnakeExperiment reordered = e;
  reordered.locomotion.styles = {SnakeStyle::left, SnakeStyle::straight, SnakeStyle::right};
  EXPECT_THROW(train_snake(reordered, evaluator, kSeed, options), StateError);
  SnakeExperiment other_tau = e;
  other_tau.tau = 2.0;
  EXPECT_THROW(train_snake(other_tau, evaluator, kSeed, options), StateError);
  SnakeExperiment fewer = e;
  fewer.locomotion.styles = {SnakeStyle::straight};
  options.resume = &midway;
  EXPECT_THROW(train_snake(fewer, evaluator, kSeed, options), StateError);
  SnakeTrainingState skipped = midway;
  skipped.current->task = 2;
  options.resume = &skipped;
  EXPECT_THROW(train_snake(e, evaluator, kSeed, options), StateError);
  // Malformed JSON content.
  nlohmann::json bad = nlohmann::json::parse(states.at(3));
  bad["done"][0]["error"] = "much";
  EXPECT_THROW(SnakeTrainingState::from_json(bad), StateError);
  bad = nlohmann::json::parse(states.at(3));
  bad.erase("controller");
  EXPECT_THROW(SnakeTrainingState::from_json(bad), nlohmann::json::exception);
}

}  // namespace
}  // namespace compctl
