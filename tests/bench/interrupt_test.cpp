// The output folder checked before the work, and SIGINT part-way, with real processes: an --out that cannot take
// files gives exit 2 naming the flag and the system's reason before any evaluation; SIGINT stops fit and compare
// at a generation boundary with exit 130, a final checkpoint (with --checkpoint) and status.json "interrupted",
// and the resume ends with the uninterrupted run's results.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <csignal>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <thread>
#include <vector>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using compctl_cli_test::Outcome;
using compctl_cli_test::read_json;
using compctl_cli_test::read_text;
using compctl_cli_test::run_compctl;
using compctl_cli_test::start_compctl;
using compctl_cli_test::without_timings;
using nlohmann::json;

fs::path fresh_interrupt_dir(const std::string& name) {
  return compctl_cli_test::fresh_dir("compctl_interrupt_cli", name);
}

// Names in dir that hold ".tmp" (write_file_atomically()'s temporaries) or the probe of prepare_output_folder().
std::vector<std::string> debris(const fs::path& dir) {
  std::vector<std::string> names;
  std::error_code ec;
  for (const auto& entry : fs::recursive_directory_iterator(dir, ec)) {
    const std::string name = entry.path().filename().string();
    if (name.find(".tmp") != std::string::npos || name.find("write-test") != std::string::npos) names.push_back(name);
  }
  return names;
}

// Waits for pid; its exit code, or -1 when a signal ended it.
int wait_exit(pid_t pid) {
  int status = 0;
  waitpid(pid, &status, 0);
  return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

// A fit and a compare of one to two seconds each (an idle 2-core machine; the signal comes 0.1 s in), with a checkpoint
// interval that no run reaches: a state of a run under way in the checkpoint can only come from the write at the
// interruption.
const std::string kFit =
    "fit --trials 2 --threads 2 --seed 4 --max-epochs 3000 --threshold 0.0001 --scenarios scratch "
    "--fitting '{\"basis\": [\"B1\"], \"targets\": [\"T1\"]}' --quiet";
const std::string kCompare =
    "compare --optimizers cma-es,rbm-es --task rastrigin --dim 12 --trials 3 --max-evals 60000 --threads 1 --quiet";

struct Interrupted {
  int exit_code;
  std::string output;
};

// Runs command into out (and ck when not empty), sends SIGINT once status.json says "running" and some work is
// done, and returns the exit code and the output.
Interrupted interrupt(const std::string& command, const fs::path& out, const fs::path& ck) {
  const fs::path log = out.string() + ".log";
  const std::string checkpoint = ck.empty() ? "" : " --checkpoint " + ck.string() + " --checkpoint-every 1000000";
  const pid_t pid = start_compctl(command + " --out " + out.string() + checkpoint, log.string());
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(20);
  while (!fs::exists(out / "status.json") && std::chrono::steady_clock::now() < deadline)
    std::this_thread::sleep_for(std::chrono::milliseconds(10));
  std::this_thread::sleep_for(std::chrono::milliseconds(100));
  kill(pid, SIGINT);
  const int code = wait_exit(pid);
  const std::string output = read_text(log);
  fs::remove(log);
  return {code, output};
}

std::string status_of(const fs::path& out) { return read_json(out / "status.json").at("status").get<std::string>(); }

void expect_interrupted_then_resumed_equal(const std::string& command, const std::string& verb,
                                           const std::vector<std::string>& results,
                                           const std::function<bool(const json& state)>& under_way) {
  const fs::path reference = fresh_interrupt_dir(verb + "_reference"), out = fresh_interrupt_dir(verb + "_out"),
                 ck = fresh_interrupt_dir(verb + "_ck");
  const Outcome plain = run_compctl(command + " --out " + reference.string());
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  EXPECT_EQ(status_of(reference), "complete");

  const Interrupted stopped = interrupt(command, out, ck);
  ASSERT_EQ(stopped.exit_code, 130) << stopped.output;
  EXPECT_NE(stopped.output.find("interrupted by SIGINT"), std::string::npos) << stopped.output;
  EXPECT_NE(stopped.output.find("resume with: compctl " + verb + " --resume " + ck.string()), std::string::npos)
      << stopped.output;
  EXPECT_EQ(status_of(out), "interrupted");
  EXPECT_FALSE(fs::exists(out / results.front())) << "a partial run wrote " << results.front();
  const json state = read_json(ck / "checkpoint.json").at("state");
  EXPECT_TRUE(under_way(state)) << "no run under way in the final checkpoint: " << state.dump().substr(0, 400);
  EXPECT_TRUE(debris(out).empty() && debris(ck).empty()) << debris(out).size() << " " << debris(ck).size();

  const Outcome resumed = run_compctl(verb + " --resume " + ck.string() + " --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_EQ(status_of(out), "complete");
  for (const std::string& file : results) {
    if (file.size() > 5 && file.substr(file.size() - 5) == ".json")
      EXPECT_EQ(without_timings(read_json(reference / file)).dump(), without_timings(read_json(out / file)).dump())
          << verb << ": " << file << " differs from the uninterrupted run's";
    else
      EXPECT_EQ(read_text(reference / file), read_text(out / file)) << verb << ": " << file << " differs";
  }
  EXPECT_TRUE(debris(out).empty() && debris(ck).empty());
  for (const auto& d : {reference, out, ck}) fs::remove_all(d);
}

TEST(InterruptCli, FitStoppedBySigintWithCheckpointResumesToTheUninterruptedResults) {
  expect_interrupted_then_resumed_equal(kFit, "fit", {"fit.json", "fit.csv"}, [](const json& s) {
    for (const auto& t : s.at("scenarios").at("scratch"))
      if (!t.is_null() && !t.at("current").is_null()) return true;
    return false;
  });
}

TEST(InterruptCli, CompareStoppedBySigintWithCheckpointResumesToTheUninterruptedResults) {
  expect_interrupted_then_resumed_equal(kCompare, "compare", {"compare.json", "compare_trials.dat"},
                                        [](const json& s) { return !s.at("current").is_null(); });
}

TEST(InterruptCli, SigintWithoutCheckpointExits130AndMarksTheFolderInterrupted) {
  for (const auto& [command, results] : {std::pair{kFit, "fit.json"}, std::pair{kCompare, "compare.json"}}) {
    const fs::path out = fresh_interrupt_dir("plain_out");
    const Interrupted stopped = interrupt(command, out, "");
    EXPECT_EQ(stopped.exit_code, 130) << stopped.output;
    EXPECT_NE(stopped.output.find("no checkpoint"), std::string::npos) << stopped.output;
    EXPECT_EQ(status_of(out), "interrupted");
    EXPECT_FALSE(fs::exists(out / results));
    EXPECT_TRUE(debris(out).empty());
    // The results so far: compare's finished runs (those before the one under way), each with its whole record;
    // fit's finished trials, each with every task.
    const json partial = read_json(out / "partial.json");
    EXPECT_EQ(partial.at("status"), "interrupted");
    if (command == kCompare)
      for (const auto& run : partial.at("finished_runs")) EXPECT_NE(run.at("result").at("stop_reason"), "none");
    else
      for (const auto& trial : partial.at("finished_trials")) {
        EXPECT_EQ(trial.at("scenario"), "scratch");
        EXPECT_FALSE(trial.at("tasks").empty());
      }
    fs::remove_all(out);
  }
}

// A path under a regular file (ENOTDIR, whatever the user; we run as root, where chmod does not stop writes) and a
// folder of /proc (no files can be made there, even by root): exit 2 before any evaluation, naming the flag, the
// path and the system's reason. The budgets would take minutes if the work began.
TEST(InterruptCli, UnwritableOutputIsRefusedBeforeTheWork) {
  const fs::path dir = fresh_interrupt_dir("unwritable");
  fs::create_directories(dir);
  const std::string file = (dir / "a_file").string();
  { std::ofstream(file) << "x"; }
  const std::string under_file = file + "/sub";
  const std::vector<std::string> commands = {"optimize --task sphere --dim 50 --max-evals 100000000 --quiet",
                                             "compare --task sphere --dim 50 --max-evals 100000000 --trials 50 --quiet",
                                             "fit --trials 50 --max-epochs 100000 --quiet",
                                             "snake --episodes 100000 --quiet",
                                             "paper --quiet",
                                             "bbob --functions 1-24 --dims 20 --instances 1-15 --quiet"};
  for (const std::string& command : commands) {
    const std::vector<std::pair<std::string, std::string>> cases = {
        {"--out " + under_file, "Not a directory"}, {"--out /proc/compctl_test_out", "/proc/compctl_test_out"}};
    for (const auto& [flag, reason] : cases) {
      const auto start = std::chrono::steady_clock::now();
      const Outcome o = run_compctl(command + " " + flag);
      const double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
      EXPECT_EQ(o.exit_code, 2) << command << " " << flag << "\n" << o.output;
      EXPECT_NE(o.output.find("--out"), std::string::npos) << o.output;
      EXPECT_NE(o.output.find(reason), std::string::npos) << o.output;
      EXPECT_LT(seconds, 5.0) << command << ": the check came after work";
    }
  }
  const Outcome ck = run_compctl("optimize --task sphere --dim 5 --max-evals 100000000 --quiet --out " +
                                 (dir / "out").string() + " --checkpoint " + under_file);
  EXPECT_EQ(ck.exit_code, 2) << ck.output;
  EXPECT_NE(ck.output.find("--checkpoint"), std::string::npos) << ck.output;
  EXPECT_NE(ck.output.find("Not a directory"), std::string::npos) << ck.output;
  const Outcome html = run_compctl("snake --episodes 100000 --quiet --out " + (dir / "snake").string() + " --html " +
                                   under_file + "/replay.html");
  EXPECT_EQ(html.exit_code, 2) << html.output;
  EXPECT_NE(html.output.find("--html"), std::string::npos) << html.output;
  EXPECT_NE(html.output.find("Not a directory"), std::string::npos) << html.output;
  fs::remove_all(dir);
}

// A finished run leaves its results, status.json "complete" and no temporary file.
TEST(InterruptCli, FinishedRunLeavesNoTemporaryFiles) {
  const fs::path out = fresh_interrupt_dir("finished"), ck = fresh_interrupt_dir("finished_ck");
  const Outcome o = run_compctl("optimize --task sphere --dim 3 --max-evals 300 --quiet --out " + out.string() +
                                " --checkpoint " + ck.string() + " --checkpoint-every 1");
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_EQ(status_of(out), "complete");
  EXPECT_TRUE(fs::exists(out / "run.json"));
  EXPECT_TRUE(debris(out).empty() && debris(ck).empty());
  fs::remove_all(out);
  fs::remove_all(ck);
}

}  // namespace
