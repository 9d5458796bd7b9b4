// compctl compare on the compositional tasks fit:<NAME> and snake:<style>: real processes, real files.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <thread>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;

using compctl_cli_test::Outcome;
using compctl_cli_test::read_json;
using compctl_cli_test::read_text;
using compctl_cli_test::run_compctl;
using compctl_cli_test::runs_without_timings;
using compctl_cli_test::start_compctl;

fs::path fresh_compare_dir(const std::string& name) {
  return compctl_cli_test::fresh_dir("compctl_compare_test", name);
}

// The flags of a tiny fit:T4 (compare_test.cpp's kTinyFit as the program takes it).
const std::string kTinyFitFlags =
    "--task fit:T4 --task-settings '{\"samples\":{\"steps\":10,\"period\":5},\"basis_learner\":{\"max_epochs\":4}}'";

// The logic is tested as a library call (compare_test.cpp); here the program's side: progress, files, basis files.
TEST(CompareCompositional, FitWritesResultsBasisFilesAndProgress) {
  const fs::path a = fresh_compare_dir("fit1");
  const Outcome oa =
      run_compctl("compare " + kTinyFitFlags + " --optimizers cma-es,nlopt:GN_CRS2_LM --trials 2 --max-evals 300 " +
                  "--threads 1 --out " + a.string());
  ASSERT_EQ(oa.exit_code, 0) << oa.output;
  EXPECT_NE(oa.output.find("basis for seed 2: B1"), std::string::npos) << oa.output;
  EXPECT_NE(oa.output.find("measure: error"), std::string::npos) << oa.output;
  EXPECT_NE(oa.output.find("epochs q1"), std::string::npos) << oa.output;
  EXPECT_NE(oa.output.find("basis tasks reached their threshold"), std::string::npos) << oa.output;
  const auto ja = read_json(a / "compare.json");
  EXPECT_EQ(ja["command"], "compare");
  EXPECT_TRUE(ja["build"].contains("compctl"));
  ASSERT_EQ(ja["runs"].size(), 4u);
  for (std::uint64_t seed = 1; seed <= 2; ++seed) {
    const fs::path basis = a / "basis" / ("seed-" + std::to_string(seed) + ".json");
    ASSERT_TRUE(fs::exists(basis)) << basis;
    EXPECT_EQ(read_json(basis)["basis"]["seed"], seed);
  }
  ASSERT_EQ(ja["bases"].size(), 2u);
  for (const auto& basis : ja["bases"]) EXPECT_TRUE(fs::exists(a / basis["file"].get<std::string>()));
  const std::string trials_csv = read_text(a / "trials.csv");
  EXPECT_EQ(std::count(trials_csv.begin(), trials_csv.end(), '\n'), 5);  // the header and one line per run
  EXPECT_NE(read_text(a / "compare.csv").find("epochs_median"), std::string::npos);
  EXPECT_TRUE(fs::exists(a / "compare_trials.dat"));
  EXPECT_TRUE(fs::exists(a / "compare.gp"));
  fs::remove_all(a);
}

// With no trial at the threshold the two "to threshold" panels are empty: the figure is still drawn (gnuplot
// refused the empty panel's range on the log axis once, and the figure was missing).
TEST(CompareCompositional, FigureIsDrawnWhenNoTrialReachesTheThreshold) {
  const fs::path dir = fresh_compare_dir("unreached");
  const Outcome o = run_compctl("compare " + kTinyFitFlags +
                                " --optimizers cma-es --trials 2 --max-evals 40 --target 1e-300 "
                                "--quiet --out " +
                                dir.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_EQ(read_json(dir / "compare.json")["summary"][0]["successes"], 0);
  EXPECT_TRUE(fs::exists(dir / "compare.png")) << read_text(dir / "compare.gp.log");
  EXPECT_NE(o.output.find("trials.csv, compare.png, basis/"), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("gnuplot failed"), std::string::npos) << o.output;
  fs::remove_all(dir);
}

TEST(CompareCompositional, BadInputExitsWithTwoAndWritesNothing) {
  struct Case {
    std::string arguments;
    std::string expected;
  };
  const std::vector<Case> cases = {
      {"--task snake:up", "'task' = 'snake:up'"},
      {"--task fit:T9", "'task' = 'fit:T9'"},
      {"--task fit:T4 --task-settings '{\"basis_learner\":{\"optimizer\":\"nope\"}}'",
       "'fit:T4.basis_learner.optimizer' = 'nope'"},
      {"--task fit:T4 --task-settings '{\"colour\":1}'", "fit:T4.colour"},
      {"--task snake:left --task-settings '{\"episode\":{\"control_steps\":-2}}'", "episode.control_steps"},
      {"--task snake:left --evaluator mpi", "'mpi'"},
  };
  for (const auto& c : cases) {
    const fs::path dir = fresh_compare_dir("bad");
    const Outcome o = run_compctl("compare " + c.arguments + " --trials 1 --quiet --out " + dir.string());
    EXPECT_EQ(o.exit_code, 2) << c.arguments << "\n" << o.output;
    EXPECT_NE(o.output.find(c.expected), std::string::npos) << c.arguments << "\n" << o.output;
    EXPECT_FALSE(fs::exists(dir)) << c.arguments;
  }
}

TEST(CompareCompositional, ResumingAFinishedCheckpointGivesTheSameRuns) {
  const fs::path dir = fresh_compare_dir("ck_out"), ck = fresh_compare_dir("ck");
  const std::string args =
      "compare " + kTinyFitFlags + " --optimizers cma-es,rbm-es --trials 2 --max-evals 300 --quiet";
  const Outcome first =
      run_compctl(args + " --checkpoint " + ck.string() + " --checkpoint-every 3 --out " + dir.string());
  ASSERT_EQ(first.exit_code, 0) << first.output;
  const auto before = read_json(dir / "compare.json");
  fs::remove_all(dir);
  const Outcome again = run_compctl("compare --resume " + ck.string() + " --quiet --out " + dir.string());
  ASSERT_EQ(again.exit_code, 0) << again.output;
  EXPECT_EQ(runs_without_timings(read_json(dir / "compare.json")).dump(), runs_without_timings(before).dump());
  // Another basis learner is another problem: the checkpoint refuses it.
  const Outcome other = run_compctl(
      "compare --resume " + ck.string() +
      " --task-settings '{\"samples\":{\"steps\":10,\"period\":5},\"basis_learner\":{\"max_epochs\":5}}' --quiet");
  EXPECT_EQ(other.exit_code, 2) << other.output;
  fs::remove_all(dir);
  fs::remove_all(ck);
}

// Killed part-way through a run on the compositional problem: the resumed comparison trains the bases again and
// ends with the uninterrupted one's runs, bit for bit.
TEST(CompareCompositional, ResumedAfterSigkillEqualsUninterrupted) {
  const fs::path reference = fresh_compare_dir("kill_ref"), out = fresh_compare_dir("kill_out"),
                 ck = fresh_compare_dir("kill_ck");
  // --target 0: no run stops early, so there is a run under way to kill.
  const std::string args = "compare " + kTinyFitFlags +
                           " --optimizers cma-es,rbm-es --trials 2 --max-evals 8000 --target 0 --threads 1 --quiet";
  const Outcome plain = run_compctl(args + " --out " + reference.string());
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const pid_t pid =
      start_compctl(args + " --out " + out.string() + " --checkpoint " + ck.string() + " --checkpoint-every 20");
  ASSERT_GT(pid, 0);
  const fs::path file = ck / "checkpoint.json";
  bool advanced = false, exited = false;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(60);
  while (!advanced && std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    if (fs::exists(file)) {
      const nlohmann::json j = nlohmann::json::parse(read_text(file), nullptr, false);
      advanced = !j.is_discarded() && j["state"]["done"].size() >= 1 && !j["state"]["current"].is_null();
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (!exited) {
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
  }
  ASSERT_FALSE(exited) << "the run ended before it could be killed";
  ASSERT_TRUE(advanced) << "the checkpoint did not advance within 60 s";
  const nlohmann::json killed = nlohmann::json::parse(read_text(file));
  const Outcome resumed = run_compctl("compare --resume " + ck.string() + " --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed after " + std::to_string(killed["state"]["done"].size()) + " finished runs"),
            std::string::npos)
      << resumed.output;
  EXPECT_EQ(runs_without_timings(read_json(out / "compare.json")).dump(),
            runs_without_timings(read_json(reference / "compare.json")).dump());
  EXPECT_EQ(read_text(out / "basis" / "seed-2.json"), read_text(reference / "basis" / "seed-2.json"));
  fs::remove_all(reference);
  fs::remove_all(out);
  fs::remove_all(ck);
}

}  // namespace
