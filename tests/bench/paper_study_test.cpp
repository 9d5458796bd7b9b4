// paper_study() as a library call (bench/studies/paper.hpp): both experiments at a tiny size (1 fit trial of at
// most 200 epochs per task, 2 snake seeds of 20 episodes of 20 control steps, CMA-ES), without the program.
#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <compctl/core/error.hpp>
#include <compctl/core/units.hpp>
#include <compctl/studies/output.hpp>
#include <compctl/studies/paper.hpp>
#include <compctl/studies/paper_report.hpp>
#include <compctl/studies/units.hpp>
#include <compctl/tasks/fitting_reading.hpp>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace compctl {
namespace {

namespace fs = std::filesystem;
using compctl_cli_test::without_timings;  // of a snake.json: the training's and each generation's wall times

PaperSpec tiny_paper_spec(int threads) {
  PaperSpec spec;
  spec.fit.learner.optimizer = "cma-es";
  spec.fit.learner.max_epochs = 200;
  spec.snake = SnakeExperiment::from_json(
      {{"episode", {{"control_steps", 20}}}, {"learner", {{"optimizer", "cma-es"}, {"max_evaluations", 20}}}});
  spec.fit_trials = 1;
  spec.snake_seeds = 2;
  spec.sensitivity_trials = 1;
  spec.sensitivity_epochs = 20;
  spec.first_seed = 4;
  spec.threads = threads;
  return spec;
}

// paper.json without wall times and the thread count (recorded, not deciding the results).
nlohmann::json results_of(const PaperResult& result) {
  nlohmann::json j = result.to_json();
  j.erase("seconds");
  j["settings"].erase("threads");
  return j;
}

// One run on one thread, shared by the tests.
class PaperStudy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    lines_ = new std::vector<std::string>;
    hooks_ = new std::vector<std::string>;
    PaperCallbacks callbacks;
    callbacks.line = [](const std::string& text) { lines_->push_back(text); };
    // The checkpoint's hooks, as called: "before_fit fit", "after_snake snake-random-search 5", ...
    callbacks.before_fit = [](const std::string& folder, FitSpec&, FitCallbacks&) {
      hooks_->push_back("before_fit " + folder);
    };
    callbacks.after_fit = [](const std::string& folder, const FitResult&) { hooks_->push_back("after_fit " + folder); };
    callbacks.before_snake = [](const std::string& folder, SnakeStudySpec& s, SnakeStudyCallbacks&) {
      hooks_->push_back("before_snake " + folder + " " + std::to_string(s.seed));
      return std::optional<nlohmann::json>();
    };
    callbacks.after_snake = [](const std::string& folder, const SnakeStudyResult& r) {
      hooks_->push_back("after_snake " + folder + " " + std::to_string(r.seed));
    };
    result_ = new PaperResult(paper_study(tiny_paper_spec(1), callbacks));
  }
  static void TearDownTestSuite() {
    delete result_;
    delete lines_;
    delete hooks_;
  }
  static PaperResult* result_;
  static std::vector<std::string>* lines_;
  static std::vector<std::string>* hooks_;
};
PaperResult* PaperStudy::result_ = nullptr;
std::vector<std::string>* PaperStudy::lines_ = nullptr;
std::vector<std::string>* PaperStudy::hooks_ = nullptr;

// Every run beside the main ones goes through the checkpoint's hooks as they do, named by its folder, so that a
// resume takes it from the checkpoint instead of running it again.
TEST_F(PaperStudy, CallsTheCheckpointHooksForTheRunsBesideToo) {
  EXPECT_EQ(*hooks_,
            (std::vector<std::string>{"before_fit fit", "after_fit fit", "before_fit fit-random-search",
                                      "after_fit fit-random-search", "before_snake snake 4", "after_snake snake 4",
                                      "before_snake snake 5", "after_snake snake 5",
                                      "before_snake snake-random-search 4", "after_snake snake-random-search 4",
                                      "before_snake snake-random-search 5", "after_snake snake-random-search 5"}));
  EXPECT_EQ(result_->snake_random[0].result->out, (fs::path("snake-random-search") / "seed-4").string());
}

TEST_F(PaperStudy, SameBitsForOneAndTwoThreads) {
  const PaperResult two = paper_study(tiny_paper_spec(2));
  EXPECT_EQ(results_of(*result_), results_of(two));
  EXPECT_EQ(result_->fit.trials_csv(), two.fit.trials_csv());
  ASSERT_EQ(two.snake.size(), 2u);
  EXPECT_EQ(two.snake[1].seed, 5u);
  EXPECT_EQ(result_->snake[1].result->controller_json(), two.snake[1].result->controller_json());
}

TEST_F(PaperStudy, SnakeSeedsAsUnitsGiveTheSameBits) {
  ThreadUnitExecutor units(run_study_unit, 2);
  std::vector<std::string> asked, trained;  // "folder seed"
  PaperCallbacks callbacks;
  callbacks.kept_snake = [&](const std::string& folder, const SnakeStudySpec& s) {
    asked.push_back(folder + " " + std::to_string(s.seed));
    return std::optional<nlohmann::json>();
  };
  callbacks.after_snake = [&](const std::string& folder, const SnakeStudyResult& r) {
    trained.push_back(folder + " " + std::to_string(r.seed));
  };
  const PaperResult as_units = paper_study(tiny_paper_spec(1), callbacks, &units);
  EXPECT_EQ(results_of(as_units), results_of(*result_));
  ASSERT_EQ(as_units.snake.size(), 2u);
  ASSERT_EQ(as_units.snake_random.size(), 2u);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(as_units.snake[i].seed, result_->snake[i].seed);
    EXPECT_EQ(without_timings(as_units.snake[i].json), without_timings(result_->snake[i].json)) << i;
    EXPECT_EQ(without_timings(as_units.snake_random[i].json), without_timings(result_->snake_random[i].json)) << i;
    EXPECT_EQ(as_units.snake[i].result->controller_json(), result_->snake[i].result->controller_json());
    EXPECT_GT(as_units.snake[i].result->seconds, 0.0);  // the training's, where it ran
  }
  const std::vector<std::string> every = {"snake 4", "snake 5", "snake-random-search 4", "snake-random-search 5"};
  EXPECT_EQ(asked, every);
  std::sort(trained.begin(), trained.end());
  EXPECT_EQ(trained, every);

  // A seed kept from before an interruption is taken, not trained again: the paper's optimiser's and random search's.
  trained.clear();
  callbacks.kept_snake = [&](const std::string& folder, const SnakeStudySpec& s) {
    if (s.seed != 5) return std::optional<nlohmann::json>();
    return std::optional<nlohmann::json>(folder == kSnakeFolder ? result_->snake[1].json
                                                                : result_->snake_random[1].json);
  };
  const PaperResult resumed = paper_study(tiny_paper_spec(2), callbacks, &units);
  std::sort(trained.begin(), trained.end());
  EXPECT_EQ(trained, (std::vector<std::string>{"snake 4", "snake-random-search 4"}));
  EXPECT_FALSE(resumed.snake[1].result.has_value());
  EXPECT_FALSE(resumed.snake_random[1].result.has_value());
  EXPECT_EQ(results_of(resumed), results_of(*result_));
}

TEST_F(PaperStudy, RecordsBothExperimentsAndWhatIsReduced) {
  const nlohmann::json j = result_->to_json();
  EXPECT_FALSE(j.contains("build"));
  EXPECT_FALSE(j.contains("command_line"));
  EXPECT_EQ(j["seeds"]["fit"], "4 .. 4");
  EXPECT_EQ(j["seeds"]["snake"], "4 .. 5");
  EXPECT_EQ(j["fit"]["experiment"]["learner"]["max_epochs"], 200);
  EXPECT_EQ(j["snake"]["runs"], nlohmann::json({"snake/seed-4", "snake/seed-5"}));
  std::vector<std::string> reduced;
  for (const auto& d : j["reduced"]) reduced.push_back(d["setting"]);
  // The reading is always named: the paper does not give it.
  EXPECT_EQ(reduced,
            (std::vector<std::string>{"fit_trials", "reading", "max_epochs", "snake_trials", "episodes", "optimizer"}));
  EXPECT_EQ(result_->to_json(nlohmann::json{{"version", "x"}}, "compctl paper")["command_line"], "compctl paper");
  ASSERT_GE(lines_->size(), 3u);
  EXPECT_EQ(lines_->front(), "paper: experiment 1 (fit), 1 trials per scenario");
  EXPECT_NE(std::find(lines_->begin(), lines_->end(), "paper: experiment 2 (snake), seed 5 (2/2)"), lines_->end());
}

TEST_F(PaperStudy, RunsRandomSearchBesideOnTheSameSeedsAndBudget) {
  // The tiny spec's reading is strict already: no second strict run, random search with a generation's evaluations.
  ASSERT_EQ(result_->fit_beside.size(), 1u);
  const PaperFitBeside& random = result_->fit_beside[0];
  EXPECT_EQ(random.label, "random-search");
  EXPECT_EQ(random.result.spec.experiment.learner.optimizer, "random-search");
  EXPECT_EQ(random.result.spec.experiment.learner.optimizer_parameters, nlohmann::json({{"batch", 9}}));
  EXPECT_EQ(random.result.spec.experiment.learner.max_epochs, 200u);
  EXPECT_EQ(random.result.spec.first_seed, 4u);
  EXPECT_EQ(random.result.trials.size(), result_->fit.trials.size());
  ASSERT_EQ(result_->snake_random.size(), result_->snake.size());
  EXPECT_EQ(result_->snake_random[1].seed, 5u);
  EXPECT_EQ(result_->snake_random[1].json.at("experiment").at("learner").at("optimizer"), "random-search");
  EXPECT_EQ(result_->snake_random[1].json.at("experiment").at("learner").at("max_evaluations"), 20);
}

TEST_F(PaperStudy, ComputesTheSensitivityTableOnThePapersSeeds) {
  const SensitivityResult& table = result_->sensitivity;
  EXPECT_EQ(table.spec.trials, 1);
  EXPECT_EQ(table.spec.first_seed, 4u);
  EXPECT_EQ(table.spec.max_epochs, 20u);
  EXPECT_EQ(table.cells.size(), 3u * 4u * 5u);  // readings x (3 sigma2 + CMA-ES) x (B1, T1-T4)
  const nlohmann::json j = result_->to_json();
  EXPECT_EQ(j.at("sensitivity"), table.to_json());
  EXPECT_TRUE(j.at("seconds").contains("sensitivity"));
  // At most the experiment's own limit.
  PaperSpec spec = tiny_paper_spec(1);
  spec.sensitivity_epochs = 1000;
  EXPECT_EQ(spec.sensitivity_spec().max_epochs, 200u);
  const SensitivitySpec defaults = PaperSpec().sensitivity_spec();
  EXPECT_EQ(defaults.max_epochs, kSensitivityEpochs);
  EXPECT_EQ(defaults.trials, kReducedSensitivityTrials);
}

TEST(PaperStudySpec, AnotherReadingThanStrictAlsoRunsUnderStrict) {
  PaperSpec spec;
  spec.fit.samples = fitting_reading("coarse");
  const auto beside = spec.fit_beside_specs();
  ASSERT_EQ(beside.size(), 2u);
  EXPECT_EQ(beside[0].first, "strict");
  EXPECT_EQ(reading_name(beside[0].second.experiment.samples), "strict");
  EXPECT_EQ(beside[0].second.experiment.learner.optimizer, spec.fit.learner.optimizer);
  EXPECT_EQ(spec.fit.learner.max_epochs, 20000u);
  EXPECT_EQ(beside[0].second.experiment.learner.max_epochs, kStrictBesideEpochs);  // at most, at both sizes
  EXPECT_EQ(beside[1].first, "random-search");
  EXPECT_EQ(beside[1].second.experiment.learner.max_epochs, 20000u);
  EXPECT_EQ(reading_name(beside[1].second.experiment.samples), "coarse");
}

TEST_F(PaperStudy, WritesEveryFileAndTheReportsSections) {
  const fs::path dir = fs::temp_directory_path() / ("compctl_paper_study_test_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  write_paper_files(dir.string(), *result_, "compctl paper --tiny");
  for (const char* file :
       {"paper.json", "report.md", "fit/fit.json", "fit/fit.csv", "snake/summary.json", "snake/summary.csv",
        "snake/seed-4/snake.json", "snake/seed-5/controller.json", "fit-random-search/fit.json", "sensitivity.json"})
    EXPECT_TRUE(fs::is_regular_file(dir / file)) << file;
  std::ifstream in(dir / "report.md");
  std::stringstream report;
  report << in.rdbuf();
  for (const char* section :
       {"## How this was made", "## Settings and seeds", "## Experiment 1: incremental learning of periodic functions",
        "### Gating table (Fig. 6)", "## Experiment 2: locomotion styles of a planar snake", "## Does it reproduce?",
        "- Command: `compctl paper --tiny`", "### Random search beside cma-es (experiment 1)",
        "### Statistics: does pre-training speed up each target?", "| strict | T4 |", "- Reward per style",
        "### Random search beside cma-es (experiment 2)", "- Does the paper's optimiser learn experiment 2",
        "### Sensitivity to the reading and to RBM-ES's sigma2", "**epoch limit 20** per function",
        "| control-rate | rbm-es, sigma2 = 0.01 |", "| coarse | cma-es, defaults |",
        " s with its runs beside and the sensitivity table's ", "`sensitivity.json` (the sensitivity table)"})
    EXPECT_NE(report.str().find(section), std::string::npos) << section;
  fs::remove_all(dir);
}

// A ratio of median epochs far below 1 keeps its significant digits ("0.0015", never "0.00").
TEST_F(PaperStudy, ReportGivesSmallRatiosInSignificantDigits) {
  nlohmann::json paper = result_->to_json(build_info(), "compctl paper --tiny");
  for (auto& row : paper.at("fit").at("table")) {
    if (row.at("function") != "T1") continue;
    const bool scratch = row.at("scenario") == "scratch";
    const double epochs = scratch ? 3 : 2000;
    row["epochs"] = {{"median", epochs}, {"q1", epochs}, {"q3", epochs}};
    row["epochs_all"] = {epochs};
    row["reached_all"] = {scratch};
    row["reached"] = scratch ? 1 : 0;
  }
  const std::string report = paper_report_markdown(paper, fs::temp_directory_path().string());
  const std::size_t row = report.find("| strict | T1 | 1/1 vs 0/1 |");
  ASSERT_NE(row, std::string::npos) << report;
  const std::string line = report.substr(row, report.find('\n', row) - row);
  EXPECT_NE(line.find("| 0.0015 [0.0015, 0.0015] |"), std::string::npos) << line;
  EXPECT_EQ(report.find("0.00 ["), std::string::npos);
  EXPECT_EQ(report.find("| 0.00 |"), std::string::npos);
}

// At the paper's sizes only our choices differ (the reading): the report lists them and does not point to --full.
TEST_F(PaperStudy, AFullSizeReportDoesNotPointToFull) {
  nlohmann::json paper = result_->to_json(build_info(), "compctl paper --tiny");
  const std::string reduced = paper_report_markdown(paper, fs::temp_directory_path().string());
  EXPECT_NE(reduced.find("`compctl paper --full` runs the paper's sizes"), std::string::npos);
  // What a --full run records: the full flag, and only the reading among the differences.
  paper["settings"]["full"] = true;
  nlohmann::json reading_only = nlohmann::json::array();
  for (const auto& d : paper.at("reduced"))
    if (d.at("setting") == "reading") reading_only.push_back(d);
  ASSERT_EQ(reading_only.size(), 1u);
  paper["reduced"] = reading_only;
  const std::string full = paper_report_markdown(paper, fs::temp_directory_path().string());
  EXPECT_EQ(full.find("--full"), std::string::npos) << full;
  EXPECT_NE(full.find("This run has the paper's sizes; where it differs from the paper is listed above."),
            std::string::npos);
  EXPECT_NE(full.find("**Reduced or changed relative to the paper**:"), std::string::npos);
}

// The per-reading verdict on "pre-training speeds up every target" from its targets' verdicts: every target
// undecided is "cannot be decided at this n", none reached in either scenario "does not hold", all faster "holds".
TEST_F(PaperStudy, ReportsTheClaimPerReadingFromItsTargetsVerdicts) {
  const auto verdict_with = [&](const std::function<void(nlohmann::json & row, bool scratch)>& set) {
    nlohmann::json paper = result_->to_json(build_info(), "compctl paper --tiny");
    for (auto& row : paper.at("fit").at("table"))
      if (row.at("function").get<std::string>().front() == 'T') set(row, row.at("scenario") == "scratch");
    const std::string report = paper_report_markdown(paper, fs::temp_directory_path().string());
    // "- Pre-training speeds up every target (the paper), reading strict: **VERDICT**. ..." -> VERDICT
    const std::string head = "reading strict: **";
    const std::size_t at = report.find(head);
    if (at == std::string::npos) return report;
    const std::size_t from = at + head.size();
    return report.substr(from, report.find("**", from) - from);
  };
  const auto trials = [](nlohmann::json& row, const std::vector<double>& epochs, bool reached) {
    row["epochs_all"] = epochs;
    row["reached_all"] = std::vector<bool>(epochs.size(), reached);
  };
  EXPECT_EQ(verdict_with([&](nlohmann::json& row, bool) { trials(row, {5}, true); }), "cannot be decided at this n");
  EXPECT_EQ(verdict_with([&](nlohmann::json& row, bool) { trials(row, {200}, false); }), "does not hold");
  EXPECT_EQ(verdict_with([&](nlohmann::json& row, bool scratch) {
              trials(row, scratch ? std::vector<double>(8, 150) : std::vector<double>(8, 3), true);
            }),
            "holds");
}

TEST(PaperStudySpec, BadOptimiserIsAConfigErrorNamingTheSettingBeforeAnyWork) {
  PaperSpec spec = tiny_paper_spec(1);
  spec.fit.learner.optimizer = "no-such-optimizer";
  spec.snake.learner.optimizer = "no-such-optimizer";
  bool worked = false;
  PaperCallbacks callbacks;
  callbacks.line = [&](const std::string&) { worked = true; };
  callbacks.before_fit = [&](const std::string&, FitSpec&, FitCallbacks&) { worked = true; };
  try {
    paper_study(spec, callbacks);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "optimizer");
    EXPECT_NE(e.value().find("no-such-optimizer"), std::string::npos) << e.value();
  }
  EXPECT_FALSE(worked);

  spec = tiny_paper_spec(1);
  spec.snake.learner.optimizer_parameters = {{"no_such_parameter", 1}};
  spec.names = [](const std::string& key) { return key == "snake" ? std::string("--snake") : std::string(); };
  try {
    paper_study(spec, callbacks);
    ADD_FAILURE() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--snake");
  }
  EXPECT_FALSE(worked);
}

}  // namespace
}  // namespace compctl
