// Tests of the compctl program itself: real processes, real files.
#include <gtest/gtest.h>

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;

using compctl_cli_test::Outcome;
using compctl_cli_test::read_json;
using compctl_cli_test::run_compctl;
using compctl_cli_test::without_timings_and_evaluator;  // the thread count is the point

fs::path fresh_cli_dir(const std::string& name) { return compctl_cli_test::fresh_dir("compctl_cli_test", name); }

void expect_same_run_for_1_and_2_threads(const std::string& arguments) {
  const fs::path a = fresh_cli_dir("t1"), b = fresh_cli_dir("t2");
  ASSERT_EQ(run_compctl("optimize " + arguments + " --threads 1 --quiet --out " + a.string()).exit_code, 0);
  ASSERT_EQ(run_compctl("optimize " + arguments + " --threads 2 --quiet --out " + b.string()).exit_code, 0);
  const auto ja = read_json(a / "run.json"), jb = read_json(b / "run.json");
  EXPECT_EQ(ja["settings"]["evaluator"]["threads"], 1);
  EXPECT_EQ(jb["settings"]["evaluator"]["threads"], 2);
  EXPECT_GT(ja["history"].size(), 3u);
  EXPECT_EQ(without_timings_and_evaluator(ja).dump(), without_timings_and_evaluator(jb).dump());
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(CompctlCli, ListNamesOptimizersAndTasks) {
  const Outcome o = run_compctl("list");
  EXPECT_EQ(o.exit_code, 0);
  EXPECT_NE(o.output.find("random-search"), std::string::npos);
  EXPECT_NE(o.output.find("rosenbrock"), std::string::npos);
}

TEST(CompctlCli, OptimizeWritesTheRecordTheIssueAsksFor) {
  const fs::path dir = fresh_cli_dir("record");
  const Outcome o = run_compctl(
      "optimize --task rosenbrock --dim 3 --optimizer random-search --seed 4 --max-evals 500 --quiet --out " +
      dir.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const auto j = read_json(dir / "run.json");
  EXPECT_EQ(j["settings"]["task"]["name"], "rosenbrock");
  EXPECT_EQ(j["settings"]["task"]["dimension"], 3);
  EXPECT_EQ(j["settings"]["optimizer"], "random-search");
  EXPECT_EQ(j["settings"]["seed"], 4);
  EXPECT_EQ(j["settings"]["budget"]["max_evaluations"], 500);
  EXPECT_EQ(j["best"]["genotype"].size(), 3u);
  EXPECT_EQ(j["stop_reason"], "max_evaluations");
  EXPECT_EQ(j["evaluations"], 512);
  EXPECT_EQ(j["generations"], 32);
  EXPECT_EQ(j["history"].size(), 32u);
  EXPECT_EQ(j["history"].back()["best_fitness"], j["best"]["fitness"]);
  fs::remove_all(dir);
}

TEST(CompctlCli, SameSeedSameRunJsonForOneAndTwoThreads) {
  expect_same_run_for_1_and_2_threads("--task rastrigin --dim 4 --optimizer random-search --seed 9 --max-evals 800");
}

TEST(CompctlCli, SameSeedSameRunJsonForOneAndTwoThreadsCmaEs) {
  expect_same_run_for_1_and_2_threads("--task rosenbrock --dim 8 --optimizer cma-es --seed 3 --max-evals 3000");
}

TEST(CompctlCli, SameSeedSameRunJsonForOneAndTwoThreadsNloptStochastic) {
  expect_same_run_for_1_and_2_threads("--task rastrigin --dim 3 --optimizer nlopt:GN_CRS2_LM --seed 5 --max-evals 600");
}

TEST(CompctlCli, ConfigFileSettingsAndFlagOverride) {
  const fs::path dir = fresh_cli_dir("config");
  fs::create_directories(dir);
  std::ofstream(dir / "settings.json")
      << R"({"task": "sphere", "dim": 2, "optimizer": "random-search", "max_evals": 64, "seed": 3})";
  const Outcome o = run_compctl("optimize --config " + (dir / "settings.json").string() + " --dim 5 --quiet --out " +
                                (dir / "out").string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const auto j = read_json(dir / "out" / "run.json");
  EXPECT_EQ(j["settings"]["task"]["dimension"], 5);  // the flag wins
  EXPECT_EQ(j["settings"]["seed"], 3);               // the file counts
  EXPECT_EQ(j["evaluations"], 64);
  fs::remove_all(dir);
}

TEST(CompctlCli, BadInputNamesFieldAndValueExitsTwoAndKeepsEarlierResults) {
  const fs::path dir = fresh_cli_dir("bad");
  ASSERT_EQ(
      run_compctl("optimize --optimizer random-search --dim 2 --max-evals 64 --quiet --out " + dir.string()).exit_code,
      0);
  const std::string before = read_json(dir / "run.json").dump();

  struct Case {
    std::string arguments, expected;
  };
  fs::create_directories(dir / "cfg");
  std::ofstream(dir / "cfg" / "broken.json") << "{\"task\": \"sphere\",";
  std::ofstream(dir / "cfg" / "unknown.json") << R"({"max_evalz": 5})";
  const std::vector<Case> cases = {
      {"--optimizer simulated-annealing", "'optimizer' = 'simulated-annealing'"},
      {"--task levy", "'task' = 'levy'"},
      {"--optimizer random-search --max-evals -5", "'--max-evals' = -5"},
      {"--optimizer random-search --optimizer-params '{\"batch\":0}'", "'random-search.batch' = 0"},
      {"--optimizer random-search --dim 0", "'--dim' = 0"},
      {"--optimizer random-search --task-settings '{\"init_lower\":9}'", "'sphere.init_lower' = 9"},
      {"--optimizer random-search --threads 0", "'--threads' = 0"},
      {"--optimizer random-search --config " + (dir / "cfg" / "broken.json").string(), "broken.json"},
      {"--optimizer random-search --config " + (dir / "cfg" / "unknown.json").string(), "unknown.json: max_evalz"},
      {"--optimizer random-search --config /nonexistent/settings.json", "/nonexistent/settings.json"},
  };
  for (const auto& c : cases) {
    const Outcome o = run_compctl("optimize " + c.arguments + " --quiet --out " + dir.string());
    EXPECT_EQ(o.exit_code, 2) << c.arguments << "\n" << o.output;
    EXPECT_NE(o.output.find(c.expected), std::string::npos) << c.arguments << "\n" << o.output;
    EXPECT_EQ(o.output.find("terminate"), std::string::npos) << o.output;
  }
  EXPECT_EQ(read_json(dir / "run.json").dump(), before);
  fs::remove_all(dir);
}

TEST(CompctlCli, CompareWritesTablesForEveryOptimizer) {
  const fs::path dir = fresh_cli_dir("compare");
  const Outcome o = run_compctl(
      "compare --optimizers random-search --task sphere --dim 2 --trials 4 --max-evals 3000 --target 1e-2 --quiet "
      "--out " +
      dir.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("random-search"), std::string::npos);
  const auto j = read_json(dir / "compare.json");
  ASSERT_EQ(j["summary"].size(), 1u);
  EXPECT_EQ(j["summary"][0]["trials"], 4);
  EXPECT_EQ(j["runs"].size(), 4u);
  int successes = 0;
  for (const auto& run : j["runs"]) successes += run["success"].get<bool>();
  EXPECT_EQ(j["summary"][0]["successes"], successes);
  EXPECT_TRUE(fs::exists(dir / "compare.csv"));
  EXPECT_TRUE(fs::exists(dir / "trials.csv"));
  fs::remove_all(dir);
}

}  // namespace

namespace {

TEST(CompctlCli, FitWithTinyBudgetWritesBothScenariosAndFigureData) {
  const fs::path dir = fresh_cli_dir("fit");
  const Outcome o =
      run_compctl("fit --optimizer rbm-es --trials 2 --max-epochs 25 --threads 2 --quiet --out " + dir.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("T4"), std::string::npos);
  const auto j = read_json(dir / "fit.json");
  EXPECT_EQ(j["experiment"]["learner"]["optimizer"], "rbm-es");
  EXPECT_EQ(j["experiment"]["learner"]["max_epochs"], 25);
  ASSERT_EQ(j["trials"].size(), 4u);  // 2 trials x 2 scenarios
  std::size_t tasks = 0;
  for (const auto& trial : j["trials"]) {
    for (const auto& task : trial["tasks"]) {
      EXPECT_LE(task["epochs"].get<int>(), 25);
      EXPECT_GT(task["epochs"].get<int>(), 0);
      ++tasks;
    }
  }
  EXPECT_EQ(tasks, 2u * 4u + 2u * 7u);  // scratch: T1-T4; pretrained: B1-B3, T1-T4
  EXPECT_TRUE(j["summary"]["pretrained"].contains("gating"));
  std::ifstream csv(dir / "fit.csv");
  std::size_t lines = 0;
  for (std::string line; std::getline(csv, line);) ++lines;
  EXPECT_EQ(lines, 1 + tasks);
  EXPECT_TRUE(fs::exists(dir / "fig5_epochs.dat"));
  EXPECT_TRUE(fs::exists(dir / "fig6_gating.gp"));
  fs::remove_all(dir);
}

TEST(CompctlCli, FitRejectsBadSettings) {
  const fs::path dir = fresh_cli_dir("fitbad");
  EXPECT_EQ(run_compctl("fit --scenarios scratch,warm --out " + dir.string()).exit_code, 2);
  // A name given twice would run (and count) its trials twice.
  for (const std::string command :
       {"fit --scenarios scratch,scratch", "compare --optimizers cma-es,random-search,cma-es",
        "snake --styles straight,left,straight"}) {
    const Outcome twice = run_compctl(command + " --out " + dir.string());
    EXPECT_EQ(twice.exit_code, 2) << command;
    EXPECT_NE(twice.output.find("twice"), std::string::npos) << twice.output;
    EXPECT_FALSE(fs::exists(dir)) << command;
  }
  const Outcome o = run_compctl("fit --fitting '{\"tau\": \"hot\"}' --out " + dir.string());
  EXPECT_EQ(o.exit_code, 2);
  EXPECT_NE(o.output.find("tau"), std::string::npos) << o.output;
  fs::remove_all(dir);
}

}  // namespace

// A text flag takes any text, even one that reads as JSON; --help shows each flag's type.
TEST(CompctlCli, TextFlagsTakeAnyTextAndHelpShowsTypes) {
  const fs::path parent = fresh_cli_dir("text");
  fs::create_directories(parent);
  const fs::path dir = parent / "2024";
  const Outcome o = run_compctl(
      "optimize --task sphere --dim 2 --optimizer random-search --max-evals 64 --quiet --out " + dir.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_TRUE(fs::exists(dir / "run.json"));
  const Outcome t =
      run_compctl("optimize --task sphere --dim 2 --max-evals 64 --quiet --out true", "cd " + parent.string() + " &&");
  ASSERT_EQ(t.exit_code, 0) << t.output;
  EXPECT_TRUE(fs::exists(parent / "true" / "run.json"));
  const Outcome help = run_compctl("optimize --help");
  EXPECT_NE(help.output.find("--max-evals INT"), std::string::npos) << help.output;
  EXPECT_NE(help.output.find("--target FLOAT"), std::string::npos) << help.output;
  EXPECT_NE(help.output.find("--out TEXT"), std::string::npos) << help.output;
  EXPECT_NE(help.output.find("--task-settings JSON"), std::string::npos) << help.output;
  const Outcome bad = run_compctl("optimize --max-evals many --quiet");
  EXPECT_EQ(bad.exit_code, 2) << bad.output;
  EXPECT_NE(bad.output.find("--max-evals"), std::string::npos) << bad.output;
  fs::remove_all(parent);
}

// Like fit, snake and paper: a default folder without --out; like compare: the known optimum + 1e-8 as target.
TEST(CompctlCli, OptimizeDefaultsToAResultsFolderAndTheKnownOptimumAsTarget) {
  const fs::path dir = fresh_cli_dir("defaults");
  fs::create_directories(dir);
  const Outcome o =
      run_compctl("optimize --task sphere --dim 3 --optimizer cma-es --quiet", "cd " + dir.string() + " &&");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const auto j = read_json(dir / "results" / "optimize" / "run.json");
  EXPECT_EQ(j["settings"]["budget"]["target"], 1e-8);
  EXPECT_EQ(j["stop_reason"], "target_reached");
  EXPECT_LE(j["best"]["fitness"].get<double>(), 1e-8);
  const Outcome none = run_compctl("optimize --task sphere --dim 3 --max-evals 300 --target null --quiet --out " +
                                   (dir / "none").string());
  ASSERT_EQ(none.exit_code, 0) << none.output;
  EXPECT_TRUE(read_json(dir / "none" / "run.json")["settings"]["budget"]["target"].is_null());
  fs::remove_all(dir);
}
