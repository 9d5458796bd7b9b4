// Resuming the function-fitting experiment part-way (TaskProgress, TrialState): the checkpoint support of
// tasks/experiments/incremental_learner.* and tasks/function_fitting.*. A resumed task, trial or set of parallel trials
// must end with the uninterrupted one's results, bit for bit.
#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/core/evaluator.hpp>
#include <compctl/tasks/experiments/fitting_experiment.hpp>
#include <compctl/tasks/experiments/fitting_scenario.hpp>
#include <compctl/tasks/experiments/fitting_trials.hpp>
#include <compctl/tasks/experiments/incremental_learner.hpp>
#include <compctl/tasks/fitting_objective.hpp>
#include <mutex>

#include "random_basis.hpp"

namespace compctl {
namespace {

LearnerSettings settings_for(const std::string& optimizer, std::uint64_t epochs) {
  LearnerSettings s;
  s.optimizer = optimizer;
  s.max_epochs = epochs;
  s.threshold = 0.0;  // never reached: every task runs all its epochs
  s.record_history = true;
  return s;
}

// What a checkpoint keeps of a task under way, after a trip through JSON text as in the file.
TaskProgress through_text(const TaskProgress& p) {
  return TaskProgress::from_json(nlohmann::json::parse(p.to_json().dump()));
}

class LearnerResume : public ::testing::TestWithParam<const char*> {};

TEST_P(LearnerResume, ResumedTaskEqualsTheUninterruptedOneBitForBit) {
  const FunctionFitting objective({"B1", "B2", "T1"});
  const CompositionalController frozen = testing::random_basis(2, 23);
  SerialEvaluator evaluator;
  IncrementalLearner learner(settings_for(GetParam(), 12), evaluator);
  std::vector<TaskProgress> saved;
  learner.on_state([&](std::size_t row, std::size_t task, const RunResult& so_far, const Optimizer& o) {
    EXPECT_EQ(row, 2u);
    EXPECT_EQ(task, 2u);
    saved.push_back(TaskProgress{task, o.save_state(), so_far});
  });
  CompositionalController full = frozen;
  const TaskResult reference = learner.learn_task(full, objective, 2, RecurrentNetwork(), 99);
  ASSERT_EQ(saved.size(), 12u);
  ASSERT_EQ(reference.history.size(), 12u);

  SerialEvaluator other;
  IncrementalLearner resumer(settings_for(GetParam(), 12), other);
  std::size_t epochs_run = 0;
  resumer.on_generation([&](std::size_t, std::size_t, const GenerationRecord&, const Optimizer&) {
    ++epochs_run;
    return true;
  });
  for (std::size_t g : {std::size_t{0}, std::size_t{5}, std::size_t{10}, std::size_t{11}}) {
    CompositionalController controller = frozen;
    epochs_run = 0;
    const TaskResult r = resumer.learn_task(controller, objective, 2, RecurrentNetwork(), 99, through_text(saved[g]));
    EXPECT_EQ(epochs_run, 12 - (g + 1));  // it went on, rather than starting over
    EXPECT_EQ(r.to_json(false).dump(), reference.to_json(false).dump()) << GetParam() << " after epoch " << g + 1;
    EXPECT_EQ(controller.to_json().dump(), full.to_json().dump());
  }
  // The progress of another task, or another optimiser's state, is refused.
  CompositionalController controller = frozen;
  TaskProgress wrong = saved[3];
  wrong.task = 1;
  EXPECT_THROW(resumer.learn_task(controller, objective, 2, RecurrentNetwork(), 99, wrong), StateError);
  wrong = saved[3];
  wrong.optimizer_state["optimizer"] = "random-search";
  EXPECT_THROW(resumer.learn_task(controller, objective, 2, RecurrentNetwork(), 99, wrong), StateError);
  EXPECT_EQ(controller.task_count(), 2u);
}

INSTANTIATE_TEST_SUITE_P(Optimizers, LearnerResume, ::testing::Values("cma-es", "rbm-es"));

TEST(TaskResultJson, RoundTripsBitForBit) {
  const FunctionFitting objective({"T3"});
  SerialEvaluator evaluator;
  IncrementalLearner learner(settings_for("cma-es", 4), evaluator);
  CompositionalController c;
  const TaskResult r = learner.learn_task(c, objective, 0, RecurrentNetwork(), 7);
  const nlohmann::json j = nlohmann::json::parse(r.to_json().dump());
  EXPECT_EQ(TaskResult::from_json(j).to_json().dump(), r.to_json().dump());
  nlohmann::json bad = j;
  bad["error"] = "much";
  EXPECT_THROW(TaskResult::from_json(bad), StateError);
}

FittingExperiment small_experiment(const std::string& optimizer, std::uint64_t epochs) {
  FittingExperiment e;
  e.learner.optimizer = optimizer;
  e.learner.max_epochs = epochs;
  e.learner.threshold.reset();  // every task runs all its epochs
  e.basis = {"B1", "B2"};
  e.targets = {"T1", "T4"};
  return e;
}

// Every state a trial saves (after each task and every `every` epochs), as checkpoint text.
std::vector<std::string> saved_states(const FittingExperiment& e, const std::string& scenario, std::uint64_t seed,
                                      std::uint64_t every, ScenarioResult& result) {
  std::vector<std::string> states;
  TrialOptions options;
  options.save_every = every;
  options.save = [&](const TrialState& s) { states.push_back(s.to_json().dump()); };
  SerialEvaluator evaluator;
  result = fit_trial(e, scenario, evaluator, seed, options);
  return states;
}

class TrialResume : public ::testing::TestWithParam<std::tuple<const char*, const char*>> {};

TEST_P(TrialResume, ResumedFromEverySavedStateGivesTheUninterruptedTrial) {
  const auto [optimizer, scenario] = GetParam();
  const FittingExperiment e = small_experiment(optimizer, 9);
  SerialEvaluator evaluator;
  const ScenarioResult plain =
      std::string(scenario) == "scratch" ? fit_scratch(e, evaluator, 5) : fit_pretrained(e, evaluator, 5);
  ScenarioResult reference;
  const std::vector<std::string> states = saved_states(e, scenario, 5, 4, reference);
  ASSERT_EQ(reference.to_json(false).dump(), plain.to_json(false).dump());  // saving changes nothing
  const std::size_t tasks = plain.tasks.size();
  ASSERT_EQ(tasks, std::string(scenario) == "scratch" ? 2u : 4u);
  EXPECT_EQ(states.size(), tasks * (2 + 1));  // epochs 4 and 8 of each task, and its end
  EXPECT_TRUE(TrialState::from_json(nlohmann::json::parse(states.back())).finished);
  for (std::size_t i = 0; i < states.size(); ++i) {
    const TrialState state = TrialState::from_json(nlohmann::json::parse(states[i]));
    SerialEvaluator again;
    TrialOptions options;
    options.resume = &state;
    std::uint64_t epochs_run = 0;
    options.callback = [&](std::size_t, std::size_t, const GenerationRecord&, const Optimizer&) {
      ++epochs_run;
      return true;
    };
    const ScenarioResult resumed = fit_trial(e, scenario, again, 5, options);
    const std::uint64_t epochs_done =
        9 * state.done.tasks.size() + (state.current ? state.current->run.generations : 0);
    EXPECT_EQ(epochs_run, 9 * tasks - epochs_done) << "state " << i;
    EXPECT_EQ(resumed.to_json(false).dump(), plain.to_json(false).dump())
        << optimizer << " " << scenario << " state " << i;
  }
}

INSTANTIATE_TEST_SUITE_P(OptimizersAndScenarios, TrialResume,
                         ::testing::Combine(::testing::Values("cma-es", "rbm-es"),
                                            ::testing::Values("scratch", "pretrained")));

TEST(TrialResume, RefusesAnotherTrialsState) {
  const FittingExperiment e = small_experiment("cma-es", 3);
  ScenarioResult result;
  const std::vector<std::string> states = saved_states(e, "pretrained", 5, 2, result);
  const TrialState state = TrialState::from_json(nlohmann::json::parse(states[1]));
  SerialEvaluator evaluator;
  TrialOptions options;
  options.resume = &state;
  EXPECT_THROW(fit_trial(e, "pretrained", evaluator, 6, options), StateError);
  EXPECT_THROW(fit_trial(e, "scratch", evaluator, 5, options), StateError);
  TrialState skipped = state;
  skipped.done.tasks.at(0).task = 3;
  options.resume = &skipped;
  EXPECT_THROW(fit_trial(e, "pretrained", evaluator, 5, options), StateError);
  TrialsCheckpointing one_state;
  one_state.resume = {std::nullopt};
  EXPECT_THROW(fit_trials(e, "pretrained", {5, 6}, 1, {}, one_state), ConfigError);
}

// The fit command's path: parallel trials, each saving from its worker thread, killed part-way (here: the
// states of some moment kept), then resumed on another thread count.
TEST(FitTrials, ParallelResumeFromAMidwayMomentGivesTheUninterruptedResults) {
  const FittingExperiment e = small_experiment("rbm-es", 10);
  const std::vector<std::uint64_t> seeds = {3, 4, 5};
  const std::vector<ScenarioResult> reference = fit_trials(e, "pretrained", seeds, 2);

  std::mutex mutex;
  std::vector<std::vector<std::string>> history(seeds.size());
  TrialsCheckpointing saving;
  saving.save_every = 3;
  saving.save = [&](std::size_t k, const TrialState& s) {
    std::string text = s.to_json().dump();
    std::lock_guard lock(mutex);
    history.at(k).push_back(std::move(text));
  };
  const std::vector<ScenarioResult> saved_run = fit_trials(e, "pretrained", seeds, 2, {}, saving);
  for (std::size_t k = 0; k < seeds.size(); ++k) {
    EXPECT_EQ(saved_run[k].to_json(false).dump(), reference[k].to_json(false).dump());
    ASSERT_EQ(history[k].size(), 4u * (3 + 1));
  }
  // Trial 0 in its second task, trial 1 finished, trial 2 not begun.
  TrialsCheckpointing resume;
  resume.resume = {TrialState::from_json(nlohmann::json::parse(history[0][5])),
                   TrialState::from_json(nlohmann::json::parse(history[1].back())), std::nullopt};
  ASSERT_TRUE(resume.resume[0]->current.has_value());
  EXPECT_EQ(resume.resume[0]->done.tasks.size(), 1u);
  const std::vector<ScenarioResult> resumed = fit_trials(e, "pretrained", seeds, 3, {}, resume);
  for (std::size_t k = 0; k < seeds.size(); ++k)
    EXPECT_EQ(resumed[k].to_json(false).dump(), reference[k].to_json(false).dump()) << "seed " << seeds[k];
}

}  // namespace
}  // namespace compctl
