// Checkpoint and resume of the compctl program, with real processes: a run is started with --checkpoint,
// killed with SIGKILL once its checkpoint has advanced, resumed with --resume, and its results file must equal
// an uninterrupted run's, bit for bit, but for wall times.
#include <gtest/gtest.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <compctl/core/checkpoint.hpp>
#include <csignal>
#include <cstdio>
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
using compctl_cli_test::kTinySnake;
using compctl_cli_test::Outcome;
using compctl_cli_test::read_json;
using compctl_cli_test::read_text;
using compctl_cli_test::run_compctl;
using compctl_cli_test::start_compctl;
using compctl_cli_test::without_timings;
using nlohmann::json;

fs::path fresh_checkpoint_dir(const std::string& name) {
  return compctl_cli_test::fresh_dir("compctl_checkpoint_cli", name);
}

struct KillCase {
  std::string command;  // "optimize --task ... " (everything but --out, --checkpoint, --quiet)
  std::string results;  // the results file in --out: "run.json"
  std::uint64_t every;  // --checkpoint-every
  std::function<bool(const json& state)> advanced;  // far enough to kill
  std::function<bool(const json& state)> finished;  // the whole command done
  // What the resumed process must say it went on from, given the killed checkpoint's state: proof that it
  // continued rather than started over (which would give the same results too).
  std::function<std::string(const json& state)> resumed_from;
  bool check_lock = false;                  // also try a second --resume while the first process runs
  std::vector<std::string> ignored = {};    // JSON pointers left out of the comparison (e.g. the output folder)
  std::vector<std::string> identical = {};  // further files in --out that must be equal byte for byte
};

// The test the issue asks for: kill part-way, resume, compare with an uninterrupted run.
void expect_resume_after_sigkill_equals_uninterrupted(const std::string& name, const KillCase& c) {
  const fs::path reference = fresh_checkpoint_dir(name + "_ref"), out = fresh_checkpoint_dir(name + "_out"),
                 ck = fresh_checkpoint_dir(name + "_ck");
  const auto started = std::chrono::steady_clock::now();
  const Outcome plain = run_compctl(c.command + " --quiet --out " + reference.string());
  ASSERT_EQ(plain.exit_code, 0) << plain.output;
  const double plain_seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - started).count();

  const pid_t pid = start_compctl(c.command + " --quiet --out " + out.string() + " --checkpoint " + ck.string() +
                                  " --checkpoint-every " + std::to_string(c.every));
  ASSERT_GT(pid, 0);
  // Poll the checkpoint (each version is complete: it is renamed into place) until it has advanced.
  const fs::path file = ck / "checkpoint.json";
  bool advanced = false, exited = false;
  std::uint64_t first_writes = 0;
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(30);
  while (!advanced && !exited && std::chrono::steady_clock::now() < deadline) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) {
      exited = true;
      break;
    }
    if (fs::exists(file)) {
      const json j = json::parse(read_text(file), nullptr, false);
      if (!j.is_discarded()) {
        if (first_writes == 0) first_writes = j["writes"].get<std::uint64_t>();
        advanced = j["writes"].get<std::uint64_t>() > first_writes && c.advanced(j["state"]);
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(2));
  }
  if (!exited && c.check_lock) {
    // A second process on the same checkpoint, while the first one runs, is refused and changes nothing.
    const Outcome second =
        run_compctl(c.command.substr(0, c.command.find(' ')) + " --resume " + ck.string() + " --quiet");
    EXPECT_EQ(second.exit_code, 2) << second.output;
    EXPECT_NE(second.output.find("in use by another compctl process"), std::string::npos) << second.output;
  }
  if (!exited) {
    kill(pid, SIGKILL);
    int status = 0;
    waitpid(pid, &status, 0);
    EXPECT_TRUE(WIFSIGNALED(status) && WTERMSIG(status) == SIGKILL);
  }
  ASSERT_FALSE(exited) << name << ": the run ended before it could be killed (the uninterrupted run took "
                       << plain_seconds << " s): give it a larger budget";
  ASSERT_TRUE(advanced) << name << ": the checkpoint did not advance within 30 s";
  const json killed = read_json(file);
  ASSERT_FALSE(c.finished(killed["state"])) << name << ": killed too late to test a resume part-way";
  EXPECT_FALSE(fs::exists(out / c.results));

  const std::string verb = c.command.substr(0, c.command.find(' '));
  const Outcome resumed = run_compctl(verb + " --resume " + ck.string() + " --quiet");
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find(c.resumed_from(killed["state"])), std::string::npos)
      << "expected '" << c.resumed_from(killed["state"]) << "' in\n"
      << resumed.output;
  EXPECT_TRUE(c.finished(read_json(file)["state"]));
  json a = without_timings(read_json(reference / c.results)), b = without_timings(read_json(out / c.results));
  for (const std::string& pointer : c.ignored)
    for (json* j : {&a, &b}) {
      const json::json_pointer p(pointer);
      ASSERT_TRUE(j->contains(p)) << pointer;
      (*j)[p.parent_pointer()].erase(p.back());
    }
  EXPECT_EQ(a.dump(), b.dump()) << name << ": the resumed results differ from the uninterrupted run's";
  for (const std::string& file : c.identical) {
    EXPECT_GT(read_text(reference / file).size(), 0u) << file;
    EXPECT_EQ(read_text(reference / file), read_text(out / file)) << name << ": " << file << " differs";
  }
  std::printf("[ %s ] uninterrupted %.2f s; killed after %llu checkpoint writes\n", name.c_str(), plain_seconds,
              static_cast<unsigned long long>(killed["writes"].get<std::uint64_t>()));
  fs::remove_all(reference);
  fs::remove_all(out);
  fs::remove_all(ck);
}

KillCase optimize_case(const std::string& arguments, std::uint64_t every) {
  return {"optimize " + arguments + " --threads 1",
          "run.json",
          every,
          [every](const json& s) { return s["run"]["generations"].get<std::uint64_t>() >= 2 * every; },
          [](const json& s) { return s["finished"].get<bool>(); },
          [](const json& s) { return "resumed      from generation " + s["run"]["generations"].dump() + "\n"; }};
}

TEST(CheckpointCli, OptimizeCmaEsResumedAfterSigkillEqualsUninterrupted) {
  KillCase c = optimize_case("--task rosenbrock --dim 40 --optimizer cma-es --seed 3 --max-evals 45000", 20);
  c.check_lock = true;
  expect_resume_after_sigkill_equals_uninterrupted("cmaes", c);
}

TEST(CheckpointCli, OptimizeNloptResumedAfterSigkillEqualsUninterrupted) {
  expect_resume_after_sigkill_equals_uninterrupted(
      "nlopt", optimize_case("--task rastrigin --dim 8 --optimizer nlopt:GN_CRS2_LM --seed 5 --max-evals 8000", 200));
}

// NLopt's replay (one entry per evaluation) goes to DIR/replay.jsonl, appended, not into every checkpoint write;
// the checkpoint counts its lines and their checksum, so a damaged log is refused and left as it is.
TEST(CheckpointCli, NloptReplayIsAnAppendOnlyLogBesideTheCheckpoint) {
  const fs::path ck = fresh_checkpoint_dir("nlopt_log_ck"), out = fresh_checkpoint_dir("nlopt_log_out");
  const Outcome o = run_compctl(
      "optimize --task sphere --dim 4 --optimizer nlopt:GN_CRS2_LM --max-evals 3000 --target null "
      "--quiet --checkpoint-every 10 --checkpoint " +
      ck.string() + " --out " + out.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const json state = read_json(ck / "checkpoint.json")["state"];
  EXPECT_EQ(state["replay"]["length"], 3000);
  EXPECT_FALSE(state["optimizer"]["state"].contains("fitness"));
  EXPECT_LT(read_text(ck / "checkpoint.json").size(), 4000u);  // its size does not grow with the evaluations
  const std::string log = read_text(ck / "replay.jsonl");
  EXPECT_EQ(std::count(log.begin(), log.end(), '\n'), 3000);

  std::string damaged = log;
  const std::size_t digit = damaged.find_first_of("123456789", damaged.size() / 2);
  damaged[digit] = damaged[digit] == '9' ? '8' : static_cast<char>(damaged[digit] + 1);
  std::ofstream(ck / "replay.jsonl", std::ios::binary | std::ios::trunc) << damaged;
  const Outcome refused = run_compctl("optimize --resume " + ck.string() + " --quiet");
  EXPECT_EQ(refused.exit_code, 2) << refused.output;
  EXPECT_NE(refused.output.find((ck / "replay.jsonl").string()), std::string::npos) << refused.output;
  EXPECT_NE(refused.output.find("checksum"), std::string::npos) << refused.output;
  EXPECT_EQ(read_text(ck / "replay.jsonl"), damaged);
  fs::remove_all(ck);
  fs::remove_all(out);
}

TEST(CheckpointCli, OptimizeRbmEsResumedAfterSigkillEqualsUninterrupted) {
  expect_resume_after_sigkill_equals_uninterrupted(
      "rbmes", optimize_case("--task rastrigin --dim 20 --optimizer rbm-es --seed 2 --max-evals 40000", 10));
}

TEST(CheckpointCli, CompareResumedAfterSigkillEqualsUninterrupted) {
  const std::size_t runs = 2 * 3;
  expect_resume_after_sigkill_equals_uninterrupted(
      "compare",
      {"compare --optimizers cma-es,rbm-es --task rastrigin --dim 12 --trials 3 --max-evals 12000 --threads 1",
       "compare.json", 20, [](const json& s) { return s["done"].size() >= 1 && !s["current"].is_null(); },
       [runs](const json& s) { return s["done"].size() == runs; },
       [](const json& s) {
         return "resumed after " + std::to_string(s["done"].size()) + " finished runs, at generation " +
                s["current"]["state"]["run"]["generations"].dump() + " of";
       }});
}

TEST(CheckpointCli, FitWithParallelTrialsResumedAfterSigkillEqualsUninterrupted) {
  // Both scenarios; killed in the second, so that the resume restores the first scenario's finished trials,
  // finished tasks of the second and the tasks under way in both worker threads.
  auto finished_trials = [](const json& trials) {
    std::size_t n = 0;
    for (const auto& t : trials) n += !t.is_null() && t["finished"].get<bool>();
    return n;
  };
  expect_resume_after_sigkill_equals_uninterrupted(
      "fit",
      {"fit --trials 2 --threads 2 --seed 4 --max-epochs 100 --threshold 0.05 --scenarios scratch,pretrained "
       "--fitting '{\"basis\": [\"B1\"], \"targets\": [\"T1\"]}'",
       "fit.json", 10,
       [finished_trials](const json& s) {
         std::size_t tasks = 0;
         for (const auto& t : s["scenarios"]["pretrained"])
           if (!t.is_null()) tasks += t["done"]["tasks"].size();
         return finished_trials(s["scenarios"]["scratch"]) == 2 && tasks >= 1;
       },
       [finished_trials](const json& s) {
         return finished_trials(s["scenarios"]["scratch"]) == 2 && finished_trials(s["scenarios"]["pretrained"]) == 2;
       },
       [](const json& s) {
         std::size_t tasks = 0;
         std::uint64_t epochs = 0;
         for (const auto& [scenario, trials] : s["scenarios"].items())
           for (const auto& t : trials) {
             if (t.is_null()) continue;
             tasks += t["done"]["tasks"].size();
             if (!t["current"].is_null()) epochs += t["current"]["run"]["generations"].get<std::uint64_t>();
           }
         return "resumed with " + std::to_string(tasks) + " finished tasks and " + std::to_string(epochs) + " epochs";
       }});
}

// Three styles of 36 episodes of 160 control steps each (4 generations of rbm-es per style), a checkpoint every
// generation: killed in the second or third style, once one style is finished and the next is under way.
const std::string kSnakeTraining =
    "snake --episodes 36 --seed 3 --threads 1 --snake '{\"episode\": {\"control_steps\": 160}}'";

TEST(CheckpointCli, SnakeResumedAfterSigkillEqualsUninterrupted) {
  KillCase c{kSnakeTraining,
             "snake.json",
             1,
             [](const json& s) { return s["training"]["done"].size() >= 1 && !s["training"]["current"].is_null(); },
             [](const json& s) { return s["training"]["finished"].get<bool>(); },
             [](const json& s) {
               const json& t = s["training"];
               const std::size_t n = t["done"].size();
               const char* styles[] = {"straight", "left", "right"};
               return "resumed with " + std::to_string(n) + " finished styles and " +
                      t["current"]["run"]["generations"].dump() + " generations of " + styles[n] + " under way\n";
             }};
  c.ignored = {"/settings/out"};  // the output folders differ
  c.identical = {"controller.json", "summary.txt"};
  expect_resume_after_sigkill_equals_uninterrupted("snake", c);
}

// A finished optimize checkpoint to break in the tests below.
fs::path finished_checkpoint(const std::string& name, const std::string& extra = "") {
  const fs::path ck = fresh_checkpoint_dir(name);
  const Outcome o =
      run_compctl("optimize --task sphere --dim 3 --optimizer cma-es --max-evals 300 --quiet --checkpoint " +
                  ck.string() + " --checkpoint-every 5 " + extra);
  EXPECT_EQ(o.exit_code, 0) << o.output;
  return ck;
}

TEST(CheckpointCli, CorruptCheckpointIsNamedExitsTwoAndIsLeftAsItIs) {
  const fs::path ck = finished_checkpoint("corrupt");
  const fs::path file = ck / "checkpoint.json";
  const std::string text = read_text(file);
  ASSERT_GT(text.size(), 100u);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text.substr(0, text.size() / 2);
  const std::string truncated = read_text(file);
  const Outcome o = run_compctl("optimize --resume " + ck.string() + " --quiet");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find(file.string()), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("corrupt"), std::string::npos) << o.output;
  EXPECT_EQ(o.output.find("terminate"), std::string::npos) << o.output;
  EXPECT_EQ(read_text(file), truncated);

  // A valid file whose state is broken: named, exit 2, untouched.
  json j = json::parse(text);
  j["state"]["optimizer"]["state"] = "garbage";
  std::ofstream(file, std::ios::binary | std::ios::trunc) << compctl::Checkpoint::seal(j);
  const Outcome broken = run_compctl("optimize --resume " + ck.string() + " --quiet");
  EXPECT_EQ(broken.exit_code, 2) << broken.output;
  EXPECT_NE(broken.output.find(file.string()), std::string::npos) << broken.output;
  EXPECT_EQ(read_text(file), compctl::Checkpoint::seal(j));

  // The history log that the checkpoint counts on is gone: named, exit 2.
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
  fs::remove(ck / "history.jsonl");
  const Outcome no_history = run_compctl("optimize --resume " + ck.string() + " --quiet");
  EXPECT_EQ(no_history.exit_code, 2) << no_history.output;
  EXPECT_NE(no_history.output.find((ck / "history.jsonl").string()), std::string::npos) << no_history.output;
  EXPECT_EQ(read_text(file), text);

  // No checkpoint at all.
  const Outcome missing = run_compctl("optimize --resume " + (ck / "nowhere").string() + " --quiet");
  EXPECT_EQ(missing.exit_code, 2) << missing.output;
  EXPECT_NE(missing.output.find("holds no checkpoint"), std::string::npos) << missing.output;
  fs::remove_all(ck);
}

// Every single-bit flip, wherever it falls (in a value, a key, a brace, the checksum, the final newline), is
// refused before any work with exit 2 naming the file, and leaves the file as it was: the checksum covers
// every byte, whitespace too, so no flip is accepted silently.
TEST(CheckpointCli, SingleBitFlipsAreAllRefusedAndLeftAsTheyAre) {
  const fs::path ck = finished_checkpoint("bit_flips");
  const fs::path file = ck / "checkpoint.json";
  const std::string good = read_text(file);
  ASSERT_GT(good.size(), 1000u);
  constexpr int kFlips = 20;
  int refused = 0;
  for (int k = 0; k < kFlips; ++k) {
    std::string damaged = good;
    const std::size_t at = k == kFlips - 1 ? good.size() - 1 : static_cast<std::size_t>(k) * good.size() / kFlips + 7;
    damaged[at] = static_cast<char>(damaged[at] ^ (1 << (k % 8)));
    std::ofstream(file, std::ios::binary | std::ios::trunc) << damaged;
    const Outcome o = run_compctl("optimize --resume " + ck.string() + " --quiet");
    EXPECT_EQ(o.exit_code, 2) << "flip of bit " << k % 8 << " at byte " << at << "\n" << o.output;
    EXPECT_NE(o.output.find(file.string()), std::string::npos) << o.output;
    EXPECT_EQ(read_text(file), damaged);
    refused += o.exit_code == 2;
  }
  EXPECT_EQ(refused, kFlips);
  std::ofstream(file, std::ios::binary | std::ios::trunc) << good;
  const Outcome intact = run_compctl("optimize --resume " + ck.string() + " --quiet");
  EXPECT_EQ(intact.exit_code, 0) << intact.output;
}

TEST(CheckpointCli, MismatchedSettingsOnResumeAreNamedAndExitTwo) {
  const fs::path ck = finished_checkpoint("mismatch");
  const std::string before = read_text(ck / "checkpoint.json");
  struct Case {
    std::string flags, expected;
  };
  for (const Case& c : std::vector<Case>{{"--max-evals 400", "'--max-evals' = 400"},
                                         {"--dim 4", "'--dim' = 4"},
                                         {"--optimizer rbm-es", "'--optimizer' = \"rbm-es\""},
                                         {"--seed 2", "'--seed' = 2"},
                                         {"--optimizer-params '{\"popsize\": 8}'", "'--optimizer-params'"}}) {
    const Outcome o = run_compctl("optimize --resume " + ck.string() + " " + c.flags + " --quiet");
    EXPECT_EQ(o.exit_code, 2) << c.flags << "\n" << o.output;
    EXPECT_NE(o.output.find(c.expected), std::string::npos) << c.flags << "\n" << o.output;
    EXPECT_NE(o.output.find("differs from the checkpoint"), std::string::npos) << o.output;
    EXPECT_EQ(read_text(ck / "checkpoint.json"), before);
  }
  // The same values, a default given explicitly, and settings that do not change results are accepted.
  const fs::path out = fresh_checkpoint_dir("mismatch_out");
  const Outcome same = run_compctl("optimize --resume " + ck.string() +
                                   " --dim 3 --seed 1 --max-evals 300 --threads 1 "
                                   "--quiet --out " +
                                   out.string());
  EXPECT_EQ(same.exit_code, 0) << same.output;
  EXPECT_TRUE(fs::exists(out / "run.json"));
  // Another command's checkpoint.
  const Outcome other = run_compctl("compare --resume " + ck.string() + " --quiet");
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("compctl optimize"), std::string::npos) << other.output;
  fs::remove_all(ck);
  fs::remove_all(out);
}

TEST(CheckpointCli, NewRunOntoAnExistingCheckpointIsRefused) {
  const fs::path ck = finished_checkpoint("exists");
  const std::string before = read_text(ck / "checkpoint.json");
  for (const std::string command : {"optimize --task sphere --dim 3", "compare --optimizers cma-es --trials 1",
                                    "fit --trials 1 --max-epochs 3", "snake --episodes 9"}) {
    const Outcome o = run_compctl(command + " --quiet --checkpoint " + ck.string());
    EXPECT_EQ(o.exit_code, 2) << command << "\n" << o.output;
    EXPECT_NE(o.output.find("already holds a checkpoint"), std::string::npos) << o.output;
    EXPECT_NE(o.output.find("--resume"), std::string::npos) << o.output;
    EXPECT_EQ(read_text(ck / "checkpoint.json"), before);
  }
  const Outcome every = run_compctl("optimize --task sphere --dim 3 --checkpoint-every 5 --quiet");
  EXPECT_EQ(every.exit_code, 2) << every.output;
  EXPECT_NE(every.output.find("--checkpoint-every"), std::string::npos) << every.output;
  fs::remove_all(ck);
}

TEST(CheckpointCli, ResumingAFinishedRunRewritesItsResults) {
  const fs::path out = fresh_checkpoint_dir("finished_out"), again = fresh_checkpoint_dir("finished_again");
  const fs::path ck = finished_checkpoint("finished", "--out " + out.string());
  const Outcome o = run_compctl("optimize --resume " + ck.string() + " --quiet --out " + again.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  EXPECT_EQ(without_timings(read_json(out / "run.json")).dump(), without_timings(read_json(again / "run.json")).dump());
  // The checkpoint remembers the new output folder.
  EXPECT_EQ(read_json(ck / "checkpoint.json")["settings"]["out"], again.string());
  fs::remove_all(ck);
  fs::remove_all(out);
  fs::remove_all(again);
}

// A finished snake checkpoint (kTinySnake: 18 episodes of 20 control steps per style).

fs::path finished_snake_checkpoint(const std::string& name, const fs::path& out) {
  const fs::path ck = fresh_checkpoint_dir(name);
  const Outcome o =
      run_compctl(kTinySnake + " --checkpoint-every 1 --checkpoint " + ck.string() + " --out " + out.string());
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("checkpoint " + (ck / "checkpoint.json").string()), std::string::npos) << o.output;
  return ck;
}

TEST(CheckpointCli, SnakeMismatchedCorruptAndExistingCheckpointsAreRefusedAndLeftAsTheyAre) {
  const fs::path out = fresh_checkpoint_dir("snake_out"), again = fresh_checkpoint_dir("snake_again");
  const fs::path ck = finished_snake_checkpoint("snake_refused", out);
  const fs::path file = ck / "checkpoint.json";
  const std::string text = read_text(file);
  const json saved = json::parse(text);
  ASSERT_TRUE(saved["state"]["training"]["finished"].get<bool>());
  ASSERT_EQ(saved["state"]["training"]["done"].size(), 3u);

  // Settings that decide the results must be the checkpoint's.
  struct Case {
    std::string flags, expected;
  };
  for (const Case& c : std::vector<Case>{{"--episodes 27", "'--episodes' = 27"},
                                         {"--seed 6", "'--seed' = 6"},
                                         {"--styles straight,left", "'--styles'"},
                                         {"--reward-mode forward", "'--reward-mode'"},
                                         {"--optimizer cma-es", "'--optimizer'"},
                                         {"--snake '{\"episode\": {\"control_steps\": 21}}'", "'--snake'"}}) {
    const Outcome o = run_compctl("snake --resume " + ck.string() + " " + c.flags + " --quiet");
    EXPECT_EQ(o.exit_code, 2) << c.flags << "\n" << o.output;
    EXPECT_NE(o.output.find(c.expected), std::string::npos) << c.flags << "\n" << o.output;
    EXPECT_NE(o.output.find("differs from the checkpoint"), std::string::npos) << o.output;
    EXPECT_EQ(read_text(file), text);
  }

  // A new run into the folder, and --play with a checkpoint flag.
  const Outcome exists = run_compctl(kTinySnake + " --checkpoint " + ck.string());
  EXPECT_EQ(exists.exit_code, 2) << exists.output;
  EXPECT_NE(exists.output.find("already holds a checkpoint"), std::string::npos) << exists.output;
  EXPECT_EQ(read_text(file), text);
  for (const std::string flag : {"--checkpoint", "--resume", "--checkpoint-every"}) {
    const std::string value = flag == "--checkpoint-every" ? "3" : ck.string();
    const Outcome play = run_compctl("snake --play " + (out / "controller.json").string() + " --style left " + flag +
                                     " " + value + " --quiet --out " + again.string());
    EXPECT_EQ(play.exit_code, 2) << play.output;
    EXPECT_NE(play.output.find("'" + flag + "'"), std::string::npos) << play.output;
    EXPECT_NE(play.output.find("--play replays without training"), std::string::npos) << play.output;
    EXPECT_EQ(read_text(file), text);
  }

  // The same settings, with the free ones changed, go on (here: the finished run's results, written again).
  const Outcome same = run_compctl("snake --resume " + ck.string() +
                                   " --episodes 18 --seed 5 --threads 1 --quiet --out " + again.string());
  ASSERT_EQ(same.exit_code, 0) << same.output;
  EXPECT_NE(same.output.find("resumed with 3 finished styles\n"), std::string::npos) << same.output;
  EXPECT_EQ(read_text(out / "controller.json"), read_text(again / "controller.json"));
  json a = without_timings(read_json(out / "snake.json")), b = without_timings(read_json(again / "snake.json"));
  EXPECT_EQ(b["settings"]["threads"], 1);
  for (json* j : {&a, &b})
    for (const char* free : {"out", "threads", "evaluator"}) (*j)["settings"].erase(free);
  EXPECT_EQ(a.dump(), b.dump());
  EXPECT_EQ(read_json(file)["settings"]["out"], again.string());

  // Corrupt: truncated, and a valid file whose state is another training's or malformed.
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text.substr(0, text.size() / 2);
  const std::string truncated = read_text(file);
  const Outcome o = run_compctl("snake --resume " + file.parent_path().string() + " --quiet");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find(file.string()), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("corrupt"), std::string::npos) << o.output;
  EXPECT_EQ(read_text(file), truncated);
  struct Broken {
    std::string pointer;
    json value;
    std::string expected;
  };
  for (const Broken& c : std::vector<Broken>{{"/state/training/seed", "6", "seed 6"},
                                             {"/state/training/done/1/name", "right", "is not left"},
                                             {"/state/training/done/0/error", "much", "error"},
                                             {"/state/training", json::object(), "'seed'"}}) {
    json j = saved;
    j[json::json_pointer(c.pointer)] = c.value;
    std::ofstream(file, std::ios::binary | std::ios::trunc) << compctl::Checkpoint::seal(j);
    const Outcome broken = run_compctl("snake --resume " + ck.string() + " --quiet");
    EXPECT_EQ(broken.exit_code, 2) << c.pointer << "\n" << broken.output;
    EXPECT_NE(broken.output.find(file.string()), std::string::npos) << broken.output;
    EXPECT_NE(broken.output.find("is not a usable checkpoint"), std::string::npos) << broken.output;
    EXPECT_NE(broken.output.find(c.expected), std::string::npos) << c.pointer << "\n" << broken.output;
    EXPECT_EQ(read_text(file), compctl::Checkpoint::seal(j));
  }
  // Another command's checkpoint.
  std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
  const Outcome other = run_compctl("optimize --resume " + ck.string() + " --quiet");
  EXPECT_EQ(other.exit_code, 2) << other.output;
  EXPECT_NE(other.output.find("compctl snake"), std::string::npos) << other.output;
  EXPECT_EQ(read_text(file), text);
  fs::remove_all(ck);
  fs::remove_all(out);
  fs::remove_all(again);
}

}  // namespace
