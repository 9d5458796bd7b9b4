// The compctl program under mpiexec: --evaluator mpi gives the serial run's record, bit for bit; asking for
// MPI where there is none is a clear error; a failure on rank 0 ends every rank with a non-zero exit code;
// a killed or hung worker ends the job within a bounded time with a message naming its rank. Every job
// runs as 3 ranks on whatever cores there are, under a deadline: a hang fails the test, it never blocks.
#include <fcntl.h>
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <thread>
#include <utility>
#include <vector>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
using compctl_cli_test::read_json;
using compctl_cli_test::read_text;
using compctl_cli_test::without_timings_and_evaluator;

fs::path fresh_mpi_dir(const std::string& name) { return compctl_cli_test::fresh_dir("compctl_mpi_test", name); }

// What a finished (or killed) Job gave.
struct JobOutcome {
  bool finished = false;  // false: the deadline passed and the job was killed
  int exit_code = -1;     // -signal when killed by one
  double seconds = 0.0;
  std::string output;  // stdout and stderr
};

// A shell command in a process group of its own, its output in a file, so that a test can act on the job
// while it runs and kill whatever is left of it.
class Job {
 public:
  explicit Job(const std::string& command) : log_(fresh_mpi_dir("log_" + std::to_string(++count_))) {
    const std::string path = log_.string();
    start_ = Clock::now();
    pid_ = ::fork();
    if (pid_ == 0) {
      ::setpgid(0, 0);
      const int fd = ::open(path.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
      if (fd < 0) ::_exit(127);
      ::dup2(fd, STDOUT_FILENO);
      ::dup2(fd, STDERR_FILENO);
      ::execl("/bin/sh", "sh", "-c", command.c_str(), static_cast<char*>(nullptr));
      ::_exit(127);
    }
  }
  ~Job() {
    if (!done_) finish(0.0);
    fs::remove(log_);
  }

  /// Waits up to deadline seconds; past it, kills the process group and reports finished = false.
  JobOutcome finish(double deadline) {
    JobOutcome o;
    int status = 0;
    for (;;) {
      if (::waitpid(pid_, &status, WNOHANG) == pid_) {
        o.finished = true;
        break;
      }
      if (std::chrono::duration<double>(Clock::now() - start_).count() > deadline) {
        ::kill(-pid_, SIGKILL);
        ::waitpid(pid_, &status, 0);
        break;
      }
      std::this_thread::sleep_for(std::chrono::milliseconds(20));
    }
    done_ = true;
    o.seconds = std::chrono::duration<double>(Clock::now() - start_).count();
    o.exit_code = WIFEXITED(status) ? WEXITSTATUS(status) : -WTERMSIG(status);
    o.output = read_text(log_);
    return o;
  }
  std::string output_so_far() const { return read_text(log_); }
  double elapsed() const { return std::chrono::duration<double>(Clock::now() - start_).count(); }

 private:
  static inline int count_ = 0;
  fs::path log_;
  Clock::time_point start_;
  pid_t pid_ = -1;
  bool done_ = false;
};

JobOutcome run(const std::string& command, double deadline = 120.0) { return Job(command).finish(deadline); }

// compctl with gnuplot off its PATH (through env: mpiexec puts its own folder first on a rank's PATH): the figures'
// data and scripts are written, the images, which no test compares, are not drawn (seconds a run).
std::string compctl_command(const std::string& arguments) {
  return std::string("env PATH=/nonexistent ") + COMPCTL_BINARY + " " + arguments;
}

#ifdef COMPCTL_HAVE_MPI

// Every job is tagged through its environment, so that the tests find their own processes and no others.
std::string tag() { return "compctl-mpi-test-" + std::to_string(::getpid()); }

std::string mpiexec(int ranks) {
  // Root in CI containers; no single-copy shared memory there either (tests/CMakeLists.txt says why).
  std::string command = "OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1 ";
  command += "OMPI_MCA_btl_vader_single_copy_mechanism=none COMPCTL_TEST_TAG=";
  command += tag();
  command += " ";
  command += COMPCTL_MPIEXEC;
  command += " ";
  command += std::to_string(ranks);
  command += " ";
  return command;
}

std::string compctl_under_mpi(int ranks, const std::string& arguments) {
  return mpiexec(ranks) + compctl_command(arguments);
}

void expect_mpi_run_as_serial(const std::string& arguments, const std::string& mpi_threads) {
  const fs::path a = fresh_mpi_dir("serial"), b = fresh_mpi_dir("mpi");
  const JobOutcome s =
      run(compctl_command("optimize " + arguments + " --evaluator serial --quiet --out " + a.string()));
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const JobOutcome m = run(compctl_under_mpi(
      3, "optimize " + arguments + " --evaluator mpi " + mpi_threads + " --quiet --out " + b.string()));
  ASSERT_TRUE(m.finished) << m.output;
  ASSERT_EQ(m.exit_code, 0) << m.output;
  const auto ja = read_json(a / "run.json"), jb = read_json(b / "run.json");
  EXPECT_EQ(ja["settings"]["evaluator"]["name"], "serial");
  EXPECT_EQ(jb["settings"]["evaluator"]["name"], "mpi");
  EXPECT_EQ(jb["settings"]["evaluator"]["ranks"], 3);
  EXPECT_EQ(jb["settings"]["evaluator"]["workers"], 2);
  EXPECT_GT(ja["history"].size(), 2u);
  EXPECT_EQ(without_timings_and_evaluator(ja).dump(), without_timings_and_evaluator(jb).dump());
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(CompctlMpi, TestFunctionRunsAreTheSerialRuns) {
  expect_mpi_run_as_serial("--task rastrigin --dim 6 --optimizer cma-es --seed 3 --max-evals 2000", "");
  expect_mpi_run_as_serial("--task rosenbrock --dim 4 --optimizer random-search --seed 5 --max-evals 1000",
                           "--threads 2");
}

TEST(CompctlMpi, FunctionFittingRunIsTheSerialRun) {
  expect_mpi_run_as_serial("--task fit:T4 --optimizer cma-es --seed 2 --max-evals 300", "--threads 2");
}

TEST(CompctlMpi, SnakeRunIsTheSerialRun) {
  expect_mpi_run_as_serial("--task snake-table:left --optimizer cma-es --seed 1 --max-evals 60", "");
}

TEST(CompctlMpi, CompareRunsEveryTrialOnTheSameWorkers) {
  const fs::path a = fresh_mpi_dir("compare_serial"), b = fresh_mpi_dir("compare_mpi");
  const std::string arguments =
      "compare --optimizers random-search,cma-es --task sphere --dim 3 --trials 3 "
      "--max-evals 600 --target 1e-3 --quiet --out ";
  ASSERT_EQ(run(compctl_command(arguments + a.string() + " --evaluator serial")).exit_code, 0);
  const JobOutcome m = run(compctl_under_mpi(3, arguments + b.string() + " --evaluator mpi"));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  nlohmann::json ja = read_json(a / "compare.json"), jb = read_json(b / "compare.json");
  ASSERT_EQ(jb["runs"].size(), 6u);
  EXPECT_EQ(jb["settings"]["evaluator"]["workers"], 2);
  EXPECT_EQ(jb["settings"]["evaluator"]["unit_threads"], 1);  // each trial's runs serially on its rank
  for (auto* j : {&ja, &jb}) {
    (*j)["settings"].erase("evaluator");
    for (auto& r : (*j)["runs"]) r.erase("seconds");
    for (auto& s : (*j)["summary"]) s.erase("seconds_median");
  }
  EXPECT_EQ(ja.dump(), jb.dump());
  fs::remove_all(a);
  fs::remove_all(b);
}

// Every result file of two bbob runs, byte for byte (report.md without its wall time; the figures' data and
// scripts, not the images).
void expect_same_bbob_files(const fs::path& a, const fs::path& b) {
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file() || entry.path().extension() == ".png") continue;
    const fs::path relative = fs::relative(entry.path(), a);
    std::string x = read_text(entry.path()), y = read_text(b / relative);
    if (relative == "report.md") {
      const std::regex wall("Wall time [0-9.e+-]+ s");
      x = std::regex_replace(x, wall, "");
      y = std::regex_replace(std::regex_replace(y, wall, ""), std::regex(b.string()), a.string());
    }
    EXPECT_EQ(x, y) << relative;
    ++files;
  }
  EXPECT_GT(files, 20);
}

TEST(CompctlMpi, BbobProblemsOverRanksAreTheSerialFilesAndResumeWithAnotherRankCount) {
  const fs::path a = fresh_mpi_dir("bbob_serial"), b = fresh_mpi_dir("bbob_mpi");
  const std::string arguments =
      "bbob --optimizers cma-es,nlopt:LN_BOBYQA --functions 1,8,15 --dims 2,3 --instances 1-3 "
      "--budget-multiplier 300 --quiet --out ";
  const JobOutcome s = run(compctl_command(arguments + a.string() + " --threads 1"));
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const JobOutcome m = run(compctl_under_mpi(3, arguments + b.string() + " --evaluator mpi"));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  expect_same_bbob_files(a, b);
  // Resume on 2 ranks after losing some finished problems: only they run again, and the files are the same.
  for (const char* part : {"cma-es/.parts/f8_d3_i2.json", "nlopt_LN_BOBYQA/.parts/f1_d2_i1.json"})
    ASSERT_TRUE(fs::remove(b / "coco" / part)) << part;
  const JobOutcome r = run(compctl_under_mpi(2, arguments + b.string() + " --evaluator mpi --resume"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("34 taken from the previous run"), std::string::npos) << r.output;
  expect_same_bbob_files(a, b);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(CompctlMpi, OneRankIsAClearError) {
  const JobOutcome o = run(compctl_under_mpi(1, "optimize --evaluator mpi --max-evals 10 --quiet"));
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("needs at least 2 MPI ranks"), std::string::npos) << o.output;
}

TEST(CompctlMpi, NoLauncherIsAClearError) {
  for (const char* command : {"optimize --evaluator mpi --max-evals 10 --quiet", "snake --evaluator mpi --quiet"}) {
    const fs::path out = fresh_mpi_dir("no_launcher");
    const JobOutcome o = run(compctl_command(std::string(command) + " --out " + out.string()));
    EXPECT_EQ(o.exit_code, 2) << command << o.output;
    EXPECT_NE(o.output.find("'--evaluator' = 'mpi': needs an MPI launch"), std::string::npos) << o.output;
    EXPECT_FALSE(fs::exists(out)) << command;  // refused before any work or output
  }
}

TEST(CompctlMpi, IdleRanksAreNoted) {
  const JobOutcome o = run(compctl_under_mpi(2, "optimize --evaluator serial --dim 2 --max-evals 20 --quiet"));
  EXPECT_EQ(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("nothing used --evaluator mpi: ranks 1..1 stayed idle"), std::string::npos) << o.output;
}

// Every result file of two paper, fit or snake runs (b's folder named as a's), byte for byte apart from wall times,
// the command line and the layout: JSON without "seconds", "command_line", "checkpoint", "evaluator" and "threads"
// (the tests check those of the MPI run themselves), report.md without its Command, Wall time and checkpoint lines;
// the figures' data and scripts, not the images.
void expect_same_result_files(const fs::path& a, const fs::path& b, int at_least) {
  int files = 0;
  for (const auto& entry : fs::recursive_directory_iterator(a)) {
    if (!entry.is_regular_file() || entry.path().extension() == ".png" || entry.path().filename() == "status.json")
      continue;
    const fs::path relative = fs::relative(entry.path(), a);
    std::string x = read_text(entry.path());
    std::string y = std::regex_replace(read_text(b / relative), std::regex(b.string()), a.string());
    if (entry.path().extension() == ".json") {
      const auto strip = [](std::string text) {
        nlohmann::json j = nlohmann::json::parse(text);
        std::vector<nlohmann::json*> todo = {&j};
        while (!todo.empty()) {
          nlohmann::json* v = todo.back();
          todo.pop_back();
          if (v->is_object()) {
            v->erase("seconds");
            v->erase("command_line");
            v->erase("checkpoint");
            v->erase("evaluator");
            v->erase("threads");
          }
          if (v->is_structured())
            for (auto& child : *v) todo.push_back(&child);
        }
        return j.dump(1);
      };
      x = strip(x);
      y = strip(y);
    }
    if (relative == "report.md") {
      const std::regex specific("- (Command|Wall time): [^\n]*\n|[|] `checkpoint` [|][^\n]*\n");
      x = std::regex_replace(x, specific, "");
      y = std::regex_replace(y, specific, "");
    }
    EXPECT_EQ(x, y) << relative;
    ++files;
  }
  EXPECT_GE(files, at_least);
}

TEST(CompctlMpi, PaperSpreadsItsUnitsOverRanksWritesTheSerialFilesAndResumesWithAnotherRankCount) {
  const fs::path a = fresh_mpi_dir("paper_serial"), b = fresh_mpi_dir("paper_mpi");
  const std::string arguments =
      "paper --fit-trials 1 --max-epochs 20 --snake-trials 2 --episodes 18 --optimizer cma-es --snake "
      "'{\"episode\": {\"control_steps\": 20}}' --seed 3 --quiet --out ";
  const JobOutcome s = run(compctl_command(arguments + a.string() + " --threads 2"));
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const fs::path ck = fresh_mpi_dir("paper_mpi_checkpoint");
  const JobOutcome m =
      run(compctl_under_mpi(3, arguments + b.string() + " --threads 2 --evaluator mpi --checkpoint " + ck.string()));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  EXPECT_EQ(m.output.find("stayed idle"), std::string::npos) << m.output;
  expect_same_result_files(a, b, 25);
  // Resume on 2 ranks after losing seed 4's files: seed 3, the fit trials and random search's seeds are taken, seed 4
  // trains again (the only unit).
  fs::remove_all(b / "snake" / "seed-4");
  const JobOutcome r = run(compctl_under_mpi(2, "paper --resume " + ck.string() + " --evaluator mpi"));
  ASSERT_EQ(r.exit_code, 0) << r.output;
  EXPECT_NE(r.output.find("snake seed 3 done before"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("snake seed 4 done (1/1)"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("snake-random-search seed 4 done before"), std::string::npos) << r.output;
  expect_same_result_files(a, b, 25);
  fs::remove_all(ck);
  fs::remove_all(a);
  fs::remove_all(b);
}

// snake is one training (each style starts from the rows before it): each generation's episodes go to the ranks.
TEST(CompctlMpi, SnakeEpisodesOverRanksAreTheSerialFiles) {
  const fs::path a = fresh_mpi_dir("snake_serial"), b = fresh_mpi_dir("snake_mpi");
  const std::string arguments =
      "snake --episodes 30 --optimizer cma-es --snake '{\"episode\": {\"control_steps\": 20}}' --quiet --out ";
  const JobOutcome s = run(compctl_command(arguments + a.string()));
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const JobOutcome m = run(compctl_under_mpi(3, arguments + b.string() + " --evaluator mpi"));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  EXPECT_EQ(m.output.find("stayed idle"), std::string::npos) << m.output;
  expect_same_result_files(a, b, 4);
  const nlohmann::json serial = read_json(a / "snake.json")["settings"], mpi = read_json(b / "snake.json")["settings"];
  EXPECT_EQ(serial["evaluator"], (nlohmann::json{{"name", "openmp"}, {"threads", 2}}));
  EXPECT_EQ(serial["threads"], 2);
  // What ran: 2 worker ranks of 1 thread each (the default under mpi), not the 2 threads of a run without MPI.
  EXPECT_EQ(mpi["evaluator"]["name"], "mpi");
  EXPECT_EQ(mpi["evaluator"]["ranks"], 3);
  EXPECT_EQ(mpi["evaluator"]["workers"], 2);
  EXPECT_EQ(mpi["evaluator"]["threads"], 1);
  EXPECT_EQ(mpi["threads"], 1);
  EXPECT_EQ(read_json(b / "snake.json")["styles"].size(), 3u);
  fs::remove_all(a);
  fs::remove_all(b);
}

TEST(CompctlMpi, FitTrialsOverRanksAreTheSerialFiles) {
  const fs::path a = fresh_mpi_dir("fit_serial"), b = fresh_mpi_dir("fit_mpi");
  const std::string arguments = "fit --trials 2 --max-epochs 30 --optimizer cma-es --quiet --out ";
  const JobOutcome s = run(compctl_command(arguments + a.string()));
  ASSERT_EQ(s.exit_code, 0) << s.output;
  const JobOutcome m = run(compctl_under_mpi(3, arguments + b.string() + " --evaluator mpi"));
  ASSERT_EQ(m.exit_code, 0) << m.output;
  expect_same_result_files(a, b, 4);
  EXPECT_EQ(read_json(b / "fit.json")["trials"].size(), 4u);  // 2 per scenario
  // The trials ran as units on 2 worker ranks, one thread each; a run without MPI records no evaluator, as before.
  EXPECT_FALSE(read_json(a / "fit.json")["settings"].contains("evaluator"));
  const nlohmann::json units = read_json(b / "fit.json")["settings"]["evaluator"];
  EXPECT_EQ(units["name"], "mpi");
  EXPECT_EQ(units["ranks"], 3);
  EXPECT_EQ(units["unit_threads"], 1);
  fs::remove_all(a);
  fs::remove_all(b);
}

// Each rank's own exit code, printed by a shell around it that then exits 0 (mpiexec would otherwise
// end the job at the first non-zero exit and the others could not report).
std::vector<std::string> exit_lines(const std::string& output) {
  std::vector<std::string> lines;
  const std::regex line("rank [0-9]+ exits with [0-9]+");
  for (auto it = std::sregex_iterator(output.begin(), output.end(), line); it != std::sregex_iterator(); ++it)
    lines.push_back(it->str());
  std::sort(lines.begin(), lines.end());
  return lines;
}

std::string each_rank_reports(const std::string& program) {
  return mpiexec(3) + "sh -c '" + program +
         "; code=$?; echo \"rank ${OMPI_COMM_WORLD_RANK:-$PMI_RANK} exits with $code\"'";
}

// A replay is one episode in one process: with --evaluator mpi it is refused before any work, on every rank.
TEST(CompctlMpi, SnakeReplayRefusesTheMpiEvaluator) {
  const fs::path trained = fresh_mpi_dir("play_trained"), out = fresh_mpi_dir("play_mpi");
  const JobOutcome t = run(compctl_command(
      "snake --episodes 6 --optimizer cma-es --snake '{\"episode\": {\"control_steps\": 10}}' --quiet --out " +
      trained.string()));
  ASSERT_EQ(t.exit_code, 0) << t.output;
  const std::string play = "snake --play " + (trained / "controller.json").string() + " --style left --out ";
  ASSERT_EQ(run(compctl_command(play + out.string())).exit_code, 0);  // the replay itself works
  fs::remove_all(out);
  const JobOutcome o = run(each_rank_reports(compctl_command(play + out.string() + " --evaluator mpi")));
  ASSERT_TRUE(o.finished) << o.output;
  EXPECT_NE(o.output.find("'--evaluator' = \"mpi\": --play replays one episode"), std::string::npos) << o.output;
  EXPECT_EQ(exit_lines(o.output),
            (std::vector<std::string>{"rank 0 exits with 2", "rank 1 exits with 2", "rank 2 exits with 2"}))
      << o.output;
  EXPECT_FALSE(fs::exists(out));
  fs::remove_all(trained);
}

TEST(CompctlMpi, ErrorOnRankZeroEndsEveryRankNonZero) {
  const JobOutcome o = run(each_rank_reports(std::string(COMPCTL_BINARY) +
                                             " optimize --evaluator mpi --optimizer no-such --max-evals 10 --quiet"));
  ASSERT_TRUE(o.finished) << o.output;
  EXPECT_NE(o.output.find("'optimizer' = 'no-such'"), std::string::npos) << o.output;
  EXPECT_EQ(exit_lines(o.output),
            (std::vector<std::string>{"rank 0 exits with 2", "rank 1 exits with 2", "rank 2 exits with 2"}))
      << o.output;
  // Without the shell around it, mpiexec itself fails.
  const JobOutcome plain =
      run(compctl_under_mpi(3, "optimize --evaluator mpi --optimizer no-such --max-evals 10 --quiet"));
  EXPECT_TRUE(plain.finished);
  EXPECT_NE(plain.exit_code, 0) << plain.output;
}

TEST(CompctlMpi, ThrowingTaskEndsTheRunWithItsIndexAndEveryRankNonZero) {
  const JobOutcome o = run(each_rank_reports(std::string(COMPCTL_MPI_TEST_PROGRAM) + " --throwing-run"));
  ASSERT_TRUE(o.finished) << o.output;
  EXPECT_NE(o.output.find("error: evaluation of candidate 5 failed: test:throws: candidate 5"), std::string::npos)
      << o.output;
  EXPECT_EQ(exit_lines(o.output),
            (std::vector<std::string>{"rank 0 exits with 1", "rank 1 exits with 1", "rank 2 exits with 1"}))
      << o.output;
}

// A long snake run (minutes serially) that the tests interrupt. It checkpoints every generation, so that a test
// can tell when rank 0 is past MPI_Init and sending work. (A rank's CPU time does not tell: under AddressSanitizer
// on a loaded machine a rank can spend the 0.5 s these tests once waited for inside MPI_Init, and a rank stopped
// there hangs the whole job inside MPI_Init, before compctl's timeout can start.)
std::string long_snake_run(const fs::path& checkpoint) {
  return "optimize --task snake-table:left --optimizer cma-es --max-evals 100000 --evaluator mpi --quiet "
         "--checkpoint-every 1 --checkpoint " +
         checkpoint.string();
}

// The pid of rank `rank` of this test's compctl job once the job has written its first checkpoint, or -1 after
// `wait` seconds.
pid_t serving_rank(int rank, const fs::path& checkpoint, double wait) {
  const std::string tag_entry = "COMPCTL_TEST_TAG=" + tag();
  const std::string ompi = "OMPI_COMM_WORLD_RANK=" + std::to_string(rank), pmi = "PMI_RANK=" + std::to_string(rank);
  const auto start = Clock::now();
  while (std::chrono::duration<double>(Clock::now() - start).count() < wait) {
    if (!fs::exists(checkpoint / "checkpoint.json")) {
      std::this_thread::sleep_for(std::chrono::milliseconds(50));
      continue;
    }
    for (const auto& entry : fs::directory_iterator("/proc")) {
      const std::string name = entry.path().filename();
      if (name.find_first_not_of("0123456789") != std::string::npos) continue;
      if (read_text(entry.path() / "comm") != "compctl\n") continue;
      std::string environment = read_text(entry.path() / "environ");
      std::vector<std::string> vars;
      std::stringstream split(environment);
      for (std::string v; std::getline(split, v, '\0');) vars.push_back(v);
      auto has = [&](const std::string& v) { return std::find(vars.begin(), vars.end(), v) != vars.end(); };
      if (has(tag_entry) && (has(ompi) || has(pmi))) return static_cast<pid_t>(std::stol(name));
    }
    return -1;  // the job has checkpointed, so its ranks exist: not finding one is a failure
  }
  return -1;
}

// Polls condition every 5 ms until it holds or `seconds` pass; whether it held at the end.
bool wait_until(const std::function<bool()>& condition, double seconds) {
  const auto start = Clock::now();
  while (!condition() && std::chrono::duration<double>(Clock::now() - start).count() < seconds)
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  return condition();
}

// Kills rank 0 of the job by SIGKILL (the case: the launcher then ends the other ranks) and waits up to 60 s
// for the job to end, which must then have failed. Fatal failures: use it under ASSERT_NO_FATAL_FAILURE.
void kill_rank_zero(Job& job, const fs::path& checkpoint) {
  const pid_t rank0 = serving_rank(0, checkpoint, 10.0);
  ASSERT_GT(rank0, 0) << job.output_so_far();
  ::kill(rank0, SIGKILL);
  const JobOutcome killed = job.finish(job.elapsed() + 60.0);
  ASSERT_TRUE(killed.finished) << killed.output;
  EXPECT_NE(killed.exit_code, 0) << killed.output;
}

// compare.json's runs and bases, without wall times and the evaluator.
std::string compare_results(const fs::path& dir) {
  nlohmann::json j = read_json(dir / "compare.json");
  for (auto& r : j["runs"]) r.erase("seconds");
  return nlohmann::json{{"runs", j["runs"]}, {"bases", j["bases"]}}.dump();
}

// The trial seeds of a comparison on a compositional task are units that ranks run whole, their bases trained
// there; killed (rank 0, by SIGKILL) after some trials, the comparison resumes on 2 ranks and ends with the
// serial run's results.
TEST(CompctlMpi, CompareOnACompositionalTaskSpreadsTrialsAndResumesAfterRankZeroIsKilled) {
  const fs::path serial = fresh_mpi_dir("cfit_serial"), out = fresh_mpi_dir("cfit_mpi"), ck = fresh_mpi_dir("cfit_ck");
  const std::string arguments =
      "compare --task fit:T4 --task-settings "
      "'{\"samples\":{\"steps\":10,\"period\":5},\"basis_learner\":{\"max_epochs\":4}}' "
      "--optimizers cma-es,rbm-es --trials 4 --max-evals 6000 --target 0 --quiet";
  const JobOutcome s = run(compctl_command(arguments + " --threads 1 --out " + serial.string()));
  ASSERT_EQ(s.exit_code, 0) << s.output;

  Job job(compctl_under_mpi(3, arguments + " --evaluator mpi --out " + out.string() + " --checkpoint " + ck.string()));
  // Kill rank 0 once the first trial's runs are checkpointed and before the last trial's.
  const auto done = [&] {
    const nlohmann::json j = nlohmann::json::parse(read_text(ck / "checkpoint.json"), nullptr, false);
    return j.is_discarded() ? std::size_t{0} : j["state"]["done"].size();
  };
  ASSERT_TRUE(wait_until([&] { return done() >= 2; }, 120.0)) << job.output_so_far();
  ASSERT_NO_FATAL_FAILURE(kill_rank_zero(job, ck));
  const std::size_t saved = read_json(ck / "checkpoint.json")["state"]["done"].size();
  ASSERT_LT(saved, 8u) << "the comparison ended before rank 0 was killed";

  const JobOutcome resumed = run(compctl_under_mpi(2, "compare --resume " + ck.string() + " --evaluator mpi --quiet"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed after " + std::to_string(saved) + " finished runs"), std::string::npos)
      << resumed.output;
  EXPECT_EQ(compare_results(out), compare_results(serial));
  EXPECT_EQ(read_text(out / "basis" / "seed-3.json"), read_text(serial / "basis" / "seed-3.json"));
  fs::remove_all(serial);
  fs::remove_all(out);
  fs::remove_all(ck);
}

// The finished trials in a fit checkpoint and their tasks, or {0, 0} while there is none (or it is being written).
std::pair<std::size_t, std::size_t> finished_fit_trials(const fs::path& checkpoint) {
  const nlohmann::json j = nlohmann::json::parse(read_text(checkpoint / "checkpoint.json"), nullptr, false);
  std::size_t trials = 0, tasks = 0;
  if (j.is_discarded() || !j.contains("state")) return {0, 0};
  for (const auto& [scenario, states] : j["state"]["scenarios"].items())
    for (const auto& s : states)
      if (s.is_object() && s["finished"] == true) {
        ++trials;
        tasks += s["done"]["tasks"].size();
      }
  return {trials, tasks};
}

// fit's trials are units; rank 0 killed by SIGKILL (the case: the launcher then ends the job) once one is
// checkpointed, the study resumes on 2 ranks, runs only the unfinished trials and writes the serial run's files.
TEST(CompctlMpi, FitResumesOnAnotherRankCountAfterRankZeroIsKilled) {
  const fs::path serial = fresh_mpi_dir("kfit_serial"), out = fresh_mpi_dir("kfit_mpi"), ck = fresh_mpi_dir("kfit_ck");
  const std::string arguments = "fit --trials 2 --max-epochs 40 --optimizer cma-es --quiet --out ";
  const JobOutcome s = run(compctl_command(arguments + serial.string()));
  ASSERT_EQ(s.exit_code, 0) << s.output;

  Job job(compctl_under_mpi(3, arguments + out.string() + " --evaluator mpi --checkpoint " + ck.string()));
  ASSERT_TRUE(wait_until([&] { return finished_fit_trials(ck).first >= 1; }, 120.0)) << job.output_so_far();
  ASSERT_NO_FATAL_FAILURE(kill_rank_zero(job, ck));
  const auto [trials, tasks] = finished_fit_trials(ck);
  ASSERT_LT(trials, 4u) << "fit ended before rank 0 was killed";

  const JobOutcome resumed = run(compctl_under_mpi(2, "fit --resume " + ck.string() + " --evaluator mpi --quiet"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("resumed with " + std::to_string(tasks) + " finished tasks"), std::string::npos)
      << resumed.output;
  expect_same_result_files(serial, out, 4);
  fs::remove_all(serial);
  fs::remove_all(out);
  fs::remove_all(ck);
}

// The snake seeds a paper checkpoint records as done: none while there is no checkpoint (or it is being written).
std::vector<std::uint64_t> paper_snake_seeds_done(const fs::path& checkpoint) {
  const nlohmann::json j = nlohmann::json::parse(read_text(checkpoint / "checkpoint.json"), nullptr, false);
  if (j.is_discarded() || !j.contains("state")) return {};
  return j["state"].value("snake_done", std::vector<std::uint64_t>{});
}

// paper's units over 3 ranks (fit trials, table trials, then 3 snake seeds and random search's 3), rank 0 killed by
// SIGKILL once a snake seed is checkpointed: resumed in one process without MPI, the paper takes the finished units
// (the fit's trials, the table's, the seeds done) and writes the uninterrupted run's files.
TEST(CompctlMpi, PaperResumesWithoutMpiAfterRankZeroIsKilled) {
  const fs::path serial = fresh_mpi_dir("kpaper_serial"), out = fresh_mpi_dir("kpaper_mpi"),
                 ck = fresh_mpi_dir("kpaper_ck");
  const std::string arguments =
      "paper --fit-trials 1 --max-epochs 20 --snake-trials 3 --episodes 60 --optimizer cma-es --snake "
      "'{\"episode\": {\"control_steps\": 20}}' --seed 3 --threads 2 --quiet --out ";
  const JobOutcome s = run(compctl_command(arguments + serial.string()));
  ASSERT_EQ(s.exit_code, 0) << s.output;

  Job job(compctl_under_mpi(3, arguments + out.string() + " --evaluator mpi --checkpoint " + ck.string()));
  ASSERT_TRUE(wait_until([&] { return !paper_snake_seeds_done(ck).empty(); }, 120.0)) << job.output_so_far();
  ASSERT_NO_FATAL_FAILURE(kill_rank_zero(job, ck));
  ASSERT_FALSE(fs::exists(out / "paper.json")) << "the paper ended before rank 0 was killed";
  const std::vector<std::uint64_t> done = paper_snake_seeds_done(ck);
  ASSERT_FALSE(done.empty());
  ASSERT_LT(done.size(), 3u) << "every snake seed was done before rank 0 was killed";

  const JobOutcome resumed = run(compctl_command("paper --resume " + ck.string() + " --evaluator openmp"));
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("paper: sensitivity table, "), std::string::npos) << resumed.output;  // taken
  for (const std::uint64_t seed : done)
    EXPECT_NE(resumed.output.find("paper: snake seed " + std::to_string(seed) + " done before"), std::string::npos)
        << resumed.output;
  EXPECT_EQ(resumed.output.find("paper: experiment 2 (snake), seed " + std::to_string(done.front())),
            std::string::npos)
      << resumed.output;  // not trained again
  expect_same_result_files(serial, out, 30);
  fs::remove_all(serial);
  fs::remove_all(out);
  fs::remove_all(ck);
}

TEST(CompctlMpi, KilledWorkerEndsTheJobWithinSeconds) {
  const fs::path checkpoint = fresh_mpi_dir("killed_worker");
  Job job(compctl_under_mpi(3, long_snake_run(checkpoint)));
  const pid_t worker = serving_rank(2, checkpoint, 60.0);
  ASSERT_GT(worker, 0) << "rank 2 never served: " << job.output_so_far();
  ::kill(worker, SIGKILL);
  const auto killed = Clock::now();
  const JobOutcome o = job.finish(120.0);
  const double after_kill = std::chrono::duration<double>(Clock::now() - killed).count();
  ASSERT_TRUE(o.finished) << o.output;
  EXPECT_LT(after_kill, 20.0);
  EXPECT_NE(o.exit_code, 0) << o.output;
  // Open MPI's mpiexec names the rank and the signal.
  EXPECT_TRUE(std::regex_search(o.output, std::regex("rank 2 .*signal 9"))) << o.output;
  fs::remove_all(checkpoint);
}

TEST(CompctlMpi, HungWorkerEndsTheRunAfterTheTimeout) {
  const fs::path checkpoint = fresh_mpi_dir("hung_worker");
  Job job("COMPCTL_MPI_TIMEOUT=2 " + compctl_under_mpi(3, long_snake_run(checkpoint)));
  const pid_t worker = serving_rank(1, checkpoint, 60.0);
  ASSERT_GT(worker, 0) << "rank 1 never served: " << job.output_so_far();
  ::kill(worker, SIGSTOP);
  const auto stopped = Clock::now();
  const JobOutcome o = job.finish(120.0);
  const double after_stop = std::chrono::duration<double>(Clock::now() - stopped).count();
  ::kill(worker, SIGKILL);  // in case the launcher left it stopped
  ASSERT_TRUE(o.finished) << o.output;
  EXPECT_LT(after_stop, 30.0);
  EXPECT_NE(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("compctl: error: MPI rank 1 sent no result for"), std::string::npos) << o.output;
  EXPECT_NE(o.output.find("(timeout 2 s)"), std::string::npos) << o.output;
  fs::remove_all(checkpoint);
}

TEST(CompctlMpi, BadTimeoutIsAClearError) {
  const JobOutcome o =
      run("COMPCTL_MPI_TIMEOUT=soon " + compctl_under_mpi(2, "optimize --evaluator mpi --max-evals 10 --quiet"));
  EXPECT_NE(o.exit_code, 0) << o.output;
  EXPECT_NE(o.output.find("'COMPCTL_MPI_TIMEOUT' = 'soon': must be a number of seconds > 0"), std::string::npos)
      << o.output;
}

#else

TEST(CompctlMpi, WithoutMpiTheEvaluatorIsAClearError) {
  const JobOutcome o = run(compctl_command("optimize --evaluator mpi --max-evals 10 --quiet"));
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("built without MPI"), std::string::npos) << o.output;
}

#endif

}  // namespace
