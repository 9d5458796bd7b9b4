// fit_study() as a library call (bench/studies/fit.hpp): the function-fitting experiment without the program.
#include <gtest/gtest.h>

#include <algorithm>
#include <compctl/core/error.hpp>
#include <compctl/core/units.hpp>
#include <compctl/studies/fit.hpp>
#include <compctl/studies/gnuplot.hpp>
#include <compctl/studies/units.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include <unistd.h>

namespace compctl {
namespace {

namespace fs = std::filesystem;

// Two basis functions and two targets, every task running all of its few epochs.
FitSpec tiny_fit_spec() {
  FitSpec spec;
  spec.experiment.learner.max_epochs = 12;
  spec.experiment.learner.threshold.reset();
  spec.experiment.basis = {"B1", "B2"};
  spec.experiment.targets = {"T1", "T4"};
  spec.trials = 3;
  spec.threads = 1;
  return spec;
}

// Every trial's results without wall times.
std::string trials_without_timings(const FitResult& result) {
  nlohmann::json trials = nlohmann::json::array();
  for (const auto& t : result.trials) trials.push_back(t.to_json(false));
  return trials.dump();
}

std::size_t count_lines(const std::string& text) {
  std::size_t n = 0;
  for (const char c : text) n += c == '\n';
  return n;
}

TEST(FitStudy, SameBitsForOneAndTwoThreadsAndOneCsvRowPerTask) {
  FitSpec spec = tiny_fit_spec();
  std::vector<std::string> lines;
  FitCallbacks callbacks;
  callbacks.line = [&](const std::string& text) { lines.push_back(text); };
  const FitResult one = fit_study(spec, callbacks);
  spec.threads = 2;
  const FitResult two = fit_study(spec);
  EXPECT_EQ(trials_without_timings(one), trials_without_timings(two));
  EXPECT_EQ(one.trials_csv(), two.trials_csv());
  EXPECT_EQ(one.summary_table(), two.summary_table());

  ASSERT_EQ(one.trials.size(), 6u);  // scratch then pretrained, seeds 1..3 each
  EXPECT_EQ(one.trials[0].scenario, "scratch");
  EXPECT_EQ(one.trials[3].scenario, "pretrained");
  EXPECT_EQ(one.trials[5].seed, 3u);
  const std::string csv = one.trials_csv();
  EXPECT_EQ(csv.substr(0, csv.find('\n')),
            "scenario,seed,row,function,epochs,evaluations,error,reached_threshold,stop_reason");
  EXPECT_EQ(count_lines(csv), 1 + 3 * 2 + 3 * 4);  // header; scratch: T1, T4; pretrained: B1, B2, T1, T4
  ASSERT_EQ(lines.size(), 2u);
  EXPECT_EQ(lines[0].rfind("fit scratch: 3 trials in ", 0), 0u) << lines[0];
  EXPECT_EQ(lines[1].rfind("fit pretrained: 3 trials in ", 0), 0u) << lines[1];

  const nlohmann::json j = one.to_json();
  EXPECT_EQ(j["command"], "fit");
  EXPECT_EQ(j["settings"]["threads"], 1);
  EXPECT_FALSE(j.contains("build"));
  EXPECT_FALSE(j.contains("forgetting"));
  EXPECT_TRUE(j["summary"]["pretrained"].contains("gating"));
}

TEST(FitStudy, ResumedFromASavedStateGivesTheUninterruptedResults) {
  FitSpec spec = tiny_fit_spec();
  spec.threads = 2;
  spec.save_every = 5;
  std::vector<std::string> states;
  FitCallbacks callbacks;
  callbacks.checkpoint = [&](const std::string& state) { states.push_back(state); };
  const FitResult plain = fit_study(spec, callbacks);
  ASSERT_GT(states.size(), 4u);
  for (const std::size_t k : {states.size() / 3, states.size() - 1}) {
    FitSpec resumed = spec;
    resumed.resume = read_fit_checkpoint(spec, nlohmann::json::parse(states[k]));
    ASSERT_EQ(resumed.resume.size(), 2u);
    FitCallbacks keep_saving;
    keep_saving.checkpoint = [](const std::string&) {};
    const FitResult again = fit_study(resumed, keep_saving);
    EXPECT_EQ(trials_without_timings(again), trials_without_timings(plain)) << "resumed from state " << k;
  }
  // The last state holds every trial, finished.
  const FitTrialStates last = read_fit_checkpoint(spec, nlohmann::json::parse(states.back()));
  for (const auto& [scenario, trials] : last)
    for (const auto& t : trials) {
      ASSERT_TRUE(t.has_value()) << scenario;
      EXPECT_TRUE(t->finished) << scenario;
    }
  EXPECT_THROW(read_fit_checkpoint(tiny_fit_spec(), nlohmann::json{{"scenarios", {{"scratch", {nullptr}}}}}),
               StateError);
}

TEST(FitStudy, TrialsAsUnitsGiveTheSameBitsAndResumeFromAnyCheckpoint) {
  FitSpec spec = tiny_fit_spec();
  spec.save_every = 5;
  std::vector<std::string> in_turn_states;
  FitCallbacks saving;
  saving.checkpoint = [&](const std::string& state) { in_turn_states.push_back(state); };
  const FitResult in_turn = fit_study(spec, saving);

  ThreadUnitExecutor units(run_study_unit, 2);
  std::vector<std::string> states, progress;
  FitCallbacks callbacks;
  callbacks.checkpoint = [&](const std::string& state) { states.push_back(state); };
  callbacks.progress = [&](const std::string& text) { progress.push_back(text); };
  const FitResult as_units = fit_study(spec, callbacks, &units);
  EXPECT_EQ(trials_without_timings(as_units), trials_without_timings(in_turn));
  EXPECT_EQ(as_units.trials_csv(), in_turn.trials_csv());
  ASSERT_EQ(states.size(), 6u);  // one per finished trial
  EXPECT_EQ(progress.back(), "fit: 6/6 trials");

  // From the units' checkpoint after 2 trials, and from one saved part-way through a trial run in turn: only the
  // trials not finished run again, those part-way from where they were.
  const auto part_way = std::find_if(in_turn_states.begin(), in_turn_states.end(), [&](const std::string& state) {
    for (const auto& [scenario, trials] : read_fit_checkpoint(spec, nlohmann::json::parse(state)))
      for (const auto& t : trials)
        if (t && !t->finished && t->current) return true;
    return false;
  });
  ASSERT_NE(part_way, in_turn_states.end());
  for (const std::string& state : {states[1], *part_way}) {
    FitSpec resumed = spec;
    resumed.resume = read_fit_checkpoint(spec, nlohmann::json::parse(state));
    std::size_t open = 0;
    for (const auto& [scenario, trials] : resumed.resume)
      for (const auto& t : trials) open += !(t && t->finished);
    progress.clear();
    const FitResult again = fit_study(resumed, callbacks, &units);
    EXPECT_EQ(trials_without_timings(again), trials_without_timings(in_turn));
    EXPECT_EQ(progress.size(), open);
  }
  EXPECT_EQ(progress.back(),
            "fit: " + std::to_string(progress.size()) + "/" + std::to_string(progress.size()) + " trials");
}

TEST(FitStudy, BadSpecsAreRefusedBeforeAnyWork) {
  auto refused = [](const FitSpec& spec, const std::string& field) {
    bool worked = false;
    FitCallbacks callbacks;
    callbacks.progress = [&](const std::string&) { worked = true; };
    callbacks.line = [&](const std::string&) { worked = true; };
    try {
      fit_study(spec, callbacks);
      ADD_FAILURE() << "accepted, expected an error on " << field;
    } catch (const ConfigError& e) {
      EXPECT_EQ(e.field(), field) << e.what();
    }
    EXPECT_FALSE(worked) << field;
  };
  FitSpec spec = tiny_fit_spec();
  spec.scenarios = {"scratch", "warm"};
  refused(spec, "scenarios");
  spec.scenarios = {"pretrained", "pretrained"};
  refused(spec, "scenarios");
  spec = tiny_fit_spec();
  spec.scenarios = {"scratch"};
  spec.baselines = 1;
  refused(spec, "baselines");  // the baselines compare with the pretrained controller
  spec = tiny_fit_spec();
  spec.baselines = 4;
  refused(spec, "baselines");  // more than the trials
  spec = tiny_fit_spec();
  spec.trials = 0;
  refused(spec, "trials");
  spec = tiny_fit_spec();
  spec.resume["pretrained"] = std::vector<std::optional<TrialState>>(2);
  refused(spec, "resume.pretrained");
}

TEST(FitStudy, BaselinesGiveAForgettingTablePerSeedAndTheFilesAreWritten) {
  FitSpec spec = tiny_fit_spec();
  spec.experiment.learner.max_epochs = 4;
  spec.trials = 2;
  spec.threads = 2;
  spec.scenarios = {"pretrained"};
  spec.baselines = 1;
  const FitResult result = fit_study(spec);
  ASSERT_EQ(result.forgetting.size(), 1u);
  EXPECT_EQ(result.forgetting[0].seed, 1u);
  const nlohmann::json forgetting = result.to_json()["forgetting"];
  ASSERT_EQ(forgetting.size(), 1u);
  std::vector<std::string> methods;
  for (const auto& row : forgetting[0]["rows"]) methods.push_back(row["method"]);
  EXPECT_EQ(methods, (std::vector<std::string>{"compositional", "sequential", "selector"}));
  EXPECT_EQ(forgetting[0]["tasks"].size(), 4u);

  const fs::path dir = fs::temp_directory_path() / ("compctl_fit_study_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  fs::create_directories(dir);
  write_fit_files(dir.string(), result);
  std::ifstream json_file(dir / "fit.json");
  const nlohmann::json written = nlohmann::json::parse(json_file);
  EXPECT_TRUE(written.contains("build"));
  EXPECT_EQ(written["forgetting"][0]["seed"], 1);
  std::stringstream csv;
  csv << std::ifstream(dir / "fit.csv").rdbuf();
  EXPECT_EQ(csv.str(), result.trials_csv());
  EXPECT_TRUE(fs::exists(dir / "summary.txt"));
  EXPECT_TRUE(fs::exists(dir / "forgetting.dat"));
  EXPECT_TRUE(fs::exists(dir / "fig6_gating.gp"));
  // Only the pretrained scenario ran: its epochs figure still renders (a NaN-only scratch column would not).
  if (gnuplot_available()) {
    EXPECT_FALSE(fs::exists(dir / "fig5_epochs.gp.log"));  // gnuplot's errors, removed when it succeeds
    EXPECT_GT(fs::file_size(dir / "fig5_epochs.png"), 0u);
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace compctl

namespace compctl {
namespace {

TEST(FitReading, TheDefaultIsCoarseAGivenReadingWinsAndCustomSamplesStay) {
  const auto reading_of = [](const nlohmann::json& experiment) {
    return FittingExperiment::from_json(experiment).to_json().at("reading").get<std::string>();
  };
  EXPECT_EQ(std::string(kDefaultReading), "coarse");
  EXPECT_EQ(reading_of(with_reading(nlohmann::json::object(), std::nullopt, "--reading")), "coarse");
  EXPECT_EQ(reading_of(with_reading(nlohmann::json::object(), "strict", "--reading")), "strict");
  const nlohmann::json custom = {{"samples", {{"steps", 30}}}};
  EXPECT_EQ(reading_of(with_reading(custom, std::nullopt, "--reading")), "custom");
  // A reading's own samples given beside its name are no conflict; to_json() writes both and reads back.
  const nlohmann::json written = FittingExperiment::from_json({{"reading", "control-rate"}}).to_json();
  EXPECT_EQ(written.at("samples").at("period"), 20);
  EXPECT_EQ(reading_of(with_reading(written, "control-rate", "--reading")), "control-rate");
  try {
    with_reading(custom, "coarse", "--reading");
    FAIL() << "no error for a reading against other samples";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--reading");
    EXPECT_EQ(e.value(), "'coarse'");
  }
  EXPECT_THROW(with_reading(nlohmann::json::object(), "fine", "--reading"), ConfigError);
  EXPECT_THROW(FittingExperiment::from_json({{"reading", "custom"}}), ConfigError);
}

}  // namespace
}  // namespace compctl
