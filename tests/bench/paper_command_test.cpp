// Tests of `compctl paper`: the real program at a tiny size (2 fit trials of 40 epochs, 2 snake seeds of 18
// episodes of 20 control steps, CMA-ES), its report, its numbers against the files of both experiments,
// reproducibility, the report without gnuplot, bad input and resume.
#include <gtest/gtest.h>
#include <unistd.h>

#include <compctl/core/checkpoint.hpp>
#include <compctl/core/statistics.hpp>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;

using compctl_cli_test::Outcome;
using compctl_cli_test::read_json;
using compctl_cli_test::read_text;
using compctl_cli_test::run_compctl;

fs::path fresh_paper_dir(const std::string& name) { return compctl_cli_test::fresh_dir("compctl_paper_test", name); }

const std::string kTinyPaper =
    "paper --fit-trials 2 --max-epochs 40 --snake-trials 2 --episodes 18 --optimizer cma-es --snake '{\"episode\": "
    "{\"control_steps\": 20}}' --seed 3 --threads 2 --quiet";

// The program is given by its full path; gnuplot is not on this PATH.
const std::string kNoGnuplot = "PATH=/nonexistent";

// What may differ between two runs of the same settings: wall times, the folders and the command line.
void strip_run_specifics(nlohmann::json& j) {
  if (j.is_object()) {
    for (const char* key : {"seconds", "out", "command_line", "checkpoint"}) j.erase(key);
    for (auto& [key, value] : j.items()) strip_run_specifics(value);
  } else if (j.is_array()) {
    for (auto& value : j) strip_run_specifics(value);
  }
}

nlohmann::json stripped(const fs::path& file) {
  nlohmann::json j = read_json(file);
  strip_run_specifics(j);
  return j;
}

// Two runs with the same seed, shared by the tests that read their files.
class PaperCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    a_ = new fs::path(fresh_paper_dir("a"));
    b_ = new fs::path(fresh_paper_dir("b"));
    const Outcome oa = run_compctl(kTinyPaper + " --out " + a_->string());
    const Outcome ob = run_compctl(kTinyPaper + " --out " + b_->string(), kNoGnuplot);
    output_ = new std::string(oa.output + "\n---\n" + ob.output);
    exit_a_ = oa.exit_code;
    exit_b_ = ob.exit_code;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*a_);
    fs::remove_all(*b_);
    delete a_;
    delete b_;
    delete output_;
  }
  void SetUp() override {
    ASSERT_EQ(exit_a_, 0) << *output_;
    ASSERT_EQ(exit_b_, 0) << *output_;
  }
  static fs::path* a_;
  static fs::path* b_;
  static std::string* output_;
  static int exit_a_;
  static int exit_b_;
};
fs::path* PaperCommand::a_ = nullptr;
fs::path* PaperCommand::b_ = nullptr;
std::string* PaperCommand::output_ = nullptr;
int PaperCommand::exit_a_ = -1;
int PaperCommand::exit_b_ = -1;

TEST_F(PaperCommand, WritesOneFolderWithBothExperiments) {
  for (const char* file :
       {"paper.json", "report.md", "fit/fit.json", "fit/fit.csv", "fit/summary.txt", "snake/summary.json",
        "snake/summary.csv", "snake/seed-3/snake.json", "snake/seed-3/controller.json", "snake/seed-4/snake.json"})
    EXPECT_TRUE(fs::is_regular_file(*a_ / file)) << file;
  EXPECT_FALSE(fs::exists(*a_ / "snake/seed-5")) << "two seeds asked for";
  const nlohmann::json fit = read_json(*a_ / "fit/fit.json");
  EXPECT_EQ(fit["settings"]["trials"], 2);
  EXPECT_EQ(fit["settings"]["first_seed"], 3);
  EXPECT_EQ(fit["experiment"]["learner"]["max_epochs"], 40);
  EXPECT_EQ(fit["experiment"]["learner"]["optimizer"], "cma-es");
  const nlohmann::json snake = read_json(*a_ / "snake/seed-4/snake.json");
  EXPECT_EQ(snake["settings"]["seed"], 4);
  EXPECT_EQ(snake["experiment"]["learner"]["max_evaluations"], 18);
  EXPECT_EQ(snake["experiment"]["learner"]["optimizer"], "cma-es");
}

// Every folder paper.json names is written: the runs of experiment 1 beside the main one, and random search's
// snake seeds with their summary, as the paper's optimiser's.
TEST_F(PaperCommand, EveryFolderPaperJsonNamesExists) {
  const nlohmann::json paper = read_json(*a_ / "paper.json");
  std::vector<std::string> folders = {paper["fit"]["folder"], paper["snake"]["folder"]};
  for (const auto& b : paper["fit_beside"]) folders.push_back(b["folder"]);
  ASSERT_TRUE(paper.contains("snake_random_search"));
  const nlohmann::json& random = paper["snake_random_search"];
  folders.push_back(random["folder"]);
  for (const auto* runs : {&paper["snake"]["runs"], &random["runs"]})
    for (const auto& f : *runs) folders.push_back(f);
  EXPECT_EQ(folders.size(), 2u + 2u + 1u + 2u + 2u) << "fit, snake, fit-strict, fit-random-search, 2 + 2 seeds";
  for (const auto& folder : folders) EXPECT_TRUE(fs::is_directory(*a_ / folder)) << folder;
  EXPECT_EQ(random["folder"], "snake-random-search");
  EXPECT_EQ(random["runs"], nlohmann::json({"snake-random-search/seed-3", "snake-random-search/seed-4"}));
  // The same files as the paper's optimiser's seeds, and the summary the report's table is computed from.
  EXPECT_EQ(read_json(*a_ / "snake-random-search/summary.json"), random["summary"]);
  for (const char* file : {"snake-random-search/summary.csv", "snake-random-search/seed-3/controller.json",
                           "snake-random-search/seed-4/summary.txt"})
    EXPECT_TRUE(fs::is_regular_file(*a_ / file)) << file;
  const nlohmann::json seed4 = read_json(*a_ / "snake-random-search/seed-4/snake.json");
  EXPECT_EQ(seed4["settings"]["seed"], 4);
  EXPECT_EQ(seed4["experiment"]["learner"]["optimizer"], "random-search");
  EXPECT_EQ(seed4["experiment"]["learner"]["max_evaluations"], 18);
  for (const char* folder : {"fit-strict", "fit-random-search"})
    EXPECT_TRUE(fs::is_regular_file(*a_ / folder / "fit.json")) << folder;
}

TEST_F(PaperCommand, ReportNamesEverySettingAndTheSeed) {
  const std::string report = read_text(*a_ / "report.md");
  const nlohmann::json paper = read_json(*a_ / "paper.json");
  ASSERT_FALSE(paper["settings"].empty());
  for (const auto& [key, value] : paper["settings"].items()) {
    const std::string text = value.is_string() ? value.get<std::string>() : value.dump();
    EXPECT_NE(report.find("| `" + key + "` | " + text + " |"), std::string::npos) << key << " = " << text;
  }
  EXPECT_EQ(paper["settings"]["seed"], 3);
  EXPECT_NE(report.find("seed 3 + i - 1"), std::string::npos);
  EXPECT_NE(report.find("--seed 3"), std::string::npos) << "the command line";
  // What is smaller than the paper is said, with the paper's value.
  EXPECT_NE(report.find("`fit_trials`: 2 instead of 25"), std::string::npos);
  EXPECT_NE(report.find("`episodes`: 18 instead of 600"), std::string::npos);
  EXPECT_NE(report.find("## Does it reproduce?"), std::string::npos);
}

TEST_F(PaperCommand, EmbeddedFiguresExistOnDisk) {
  const std::string report = read_text(*a_ / "report.md");
  const std::regex image(R"(!\[[^\]]*\]\(([^)]+)\))");
  int embedded = 0;
  for (std::sregex_iterator it(report.begin(), report.end(), image), end; it != end; ++it) {
    const std::string path = (*it)[1];
    EXPECT_FALSE(fs::path(path).is_absolute()) << path;
    EXPECT_TRUE(fs::is_regular_file(*a_ / path)) << path;
    ++embedded;
  }
  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
    EXPECT_GE(embedded, 7) << "fig4-6, the rewards and the first seed's three figures";
  } else {
    EXPECT_EQ(embedded, 0);
    EXPECT_NE(report.find("Figure not rendered"), std::string::npos);
  }
}

TEST_F(PaperCommand, WithoutGnuplotTheReportNamesEveryMissingFigure) {
  const std::string report = read_text(*b_ / "report.md");
  EXPECT_EQ(report.find("!["), std::string::npos) << "nothing embedded that does not exist";
  for (const char* figure :
       {"fit/fig4_learned_vs_target.png", "fit/fig5_epochs.png", "fit/fig6_gating.png", "snake/rewards.png",
        "snake/seed-3/fig8_trajectories.png", "snake/seed-3/fig9_gating.png", "snake/seed-3/learning_curves.png"}) {
    EXPECT_NE(report.find(std::string("`") + figure + "` is missing"), std::string::npos) << figure;
    EXPECT_FALSE(fs::exists(*b_ / figure)) << figure;
  }
  EXPECT_TRUE(fs::is_regular_file(*b_ / "fit/fig5_epochs.gp")) << "the scripts are written";
  EXPECT_NE(report.find("Figures missing"), std::string::npos);
}

TEST_F(PaperCommand, PaperJsonHoldsTheNumbersOfBothExperiments) {
  const nlohmann::json paper = read_json(*a_ / "paper.json");
  const nlohmann::json fit = read_json(*a_ / "fit/fit.json");
  EXPECT_EQ(paper["fit"]["summary"], fit["summary"]);
  EXPECT_EQ(paper["fit"]["experiment"], fit["experiment"]);
  // The table's medians are fitting_summary()'s, computed separately.
  int rows = 0;
  for (const auto& row : paper["fit"]["table"]) {
    const auto& s = fit["summary"][row["scenario"].get<std::string>()]["functions"][row["function"].get<std::string>()];
    EXPECT_EQ(row["epochs"]["median"].get<double>(), s["epochs"]["median"].get<double>()) << row.dump();
    EXPECT_EQ(row["reached"], s["reached"]);
    EXPECT_EQ(row["trials"], 2);
    ++rows;
  }
  EXPECT_EQ(rows, 4 + 7) << "scratch T1-T4, pretrained B1-B3 and T1-T4";

  const nlohmann::json summary = read_json(*a_ / "snake/summary.json");
  EXPECT_EQ(paper["snake"]["summary"], summary);
  // Against the two runs' own files.
  const nlohmann::json s3 = read_json(*a_ / "snake/seed-3/snake.json");
  const nlohmann::json s4 = read_json(*a_ / "snake/seed-4/snake.json");
  int left_positive = 0, right_negative = 0;
  for (std::size_t k = 0; k < s3["styles"].size(); ++k) {
    const std::string style = s3["styles"][k]["style"];
    const auto& p = summary["per_style"][style];
    for (const char* field : {"reward", "distance", "side", "heading_degrees"}) {
      const double a = s3["styles"][k][field].get<double>(), b = s4["styles"][k][field].get<double>();
      EXPECT_EQ(p[field]["median"].get<double>(), compctl::median({a, b})) << style << " " << field;
      EXPECT_EQ(p[field]["all"], nlohmann::json({a, b}));
    }
    for (const auto* run : {&s3, &s4}) {
      const double side = (*run)["styles"][k]["side"].get<double>();
      if (style == "left" && side > 0) ++left_positive;
      if (style == "right" && side < 0) ++right_negative;
    }
  }
  EXPECT_EQ(summary["left_turns"], 2);
  EXPECT_EQ(summary["left_turns_with_s_positive"], left_positive);
  EXPECT_EQ(summary["right_turns_with_s_negative"], right_negative);
  EXPECT_EQ(summary["seeds"], nlohmann::json({3, 4}));
}

TEST_F(PaperCommand, SameSeedGivesTheSameResults) {
  for (const char* file :
       {"paper.json", "fit/fit.json", "snake/summary.json", "snake/seed-3/snake.json", "snake/seed-4/snake.json",
        "snake/seed-4/controller.json", "snake-random-search/summary.json", "snake-random-search/seed-4/snake.json"})
    EXPECT_EQ(stripped(*a_ / file), stripped(*b_ / file)) << file;
  EXPECT_EQ(read_text(*a_ / "fit/fit.csv"), read_text(*b_ / "fit/fit.csv"));
  EXPECT_EQ(read_text(*a_ / "snake/summary.csv"), read_text(*b_ / "snake/summary.csv"));
}

TEST(PaperCommandInput, BadValueExits2NamingItAndLeavesTheFolderAlone) {
  const fs::path dir = fresh_paper_dir("bad");
  fs::create_directories(dir);
  { std::ofstream(dir / "paper.json") << "earlier results\n"; }
  for (const std::string& bad :
       {std::string("--episodes 0"), std::string("--seed -3"), std::string("--optimizer no-such-optimizer"),
        std::string("--fit-trials 2.5"), std::string("--optimizer-params '{\"no_such_parameter\": 1}'")}) {
    const Outcome o = run_compctl("paper --quiet --out " + dir.string() + " " + bad);
    EXPECT_EQ(o.exit_code, 2) << bad << ": " << o.output;
    EXPECT_NE(o.output.find(bad.substr(0, bad.find(' '))), std::string::npos) << bad << ": " << o.output;
    EXPECT_EQ(read_text(dir / "paper.json"), "earlier results\n") << bad;
    EXPECT_FALSE(fs::exists(dir / "fit")) << bad;
    EXPECT_FALSE(fs::exists(dir / "snake")) << bad;
  }
  // A bad value inside the snake's settings is found before the fit runs, and nothing is created.
  const fs::path fresh = fresh_paper_dir("bad_fresh");
  const Outcome o =
      run_compctl("paper --quiet --out " + fresh.string() + " --snake '{\"episode\": {\"control_steps\": -1}}'");
  EXPECT_EQ(o.exit_code, 2) << o.output;
  EXPECT_NE(o.output.find("control_steps"), std::string::npos) << o.output;
  EXPECT_FALSE(fs::exists(fresh));
  fs::remove_all(dir);
}

// The files of a paper run that a resume must give again, apart from timings and folders.
const std::vector<std::string> kResultJson = {"paper.json",
                                              "sensitivity.json",
                                              "fit/fit.json",
                                              "fit-strict/fit.json",
                                              "fit-random-search/fit.json",
                                              "snake/summary.json",
                                              "snake/seed-7/snake.json",
                                              "snake/seed-8/snake.json",
                                              "snake-random-search/summary.json",
                                              "snake-random-search/seed-7/snake.json",
                                              "snake-random-search/seed-8/snake.json",
                                              "snake-random-search/seed-8/controller.json"};
const std::vector<std::string> kResultText = {"fit/fit.csv",
                                              "fit-strict/fit.csv",
                                              "fit-random-search/fit.csv",
                                              "snake/summary.csv",
                                              "snake-random-search/summary.csv",
                                              "snake-random-search/seed-7/summary.txt"};

TEST(PaperCommandCheckpoint, ResumeGivesTheSameResultsAndRerunsAMissingSnakeSeed) {
  const fs::path ck = fresh_paper_dir("ck"), out = fresh_paper_dir("ck_out");
  const std::string tiny =
      "paper --fit-trials 1 --max-epochs 30 --snake-trials 2 --episodes 9 --optimizer cma-es "
      "--snake '{\"episode\": {\"control_steps\": 10}}' --seed 7 --sensitivity-trials 2 --quiet";
  const Outcome first = run_compctl(tiny + " --out " + out.string() + " --checkpoint " + ck.string(), kNoGnuplot);
  ASSERT_EQ(first.exit_code, 0) << first.output;
  EXPECT_TRUE(fs::is_regular_file(ck / "checkpoint.json"));
  EXPECT_TRUE(fs::is_regular_file(ck / "fit" / "checkpoint.json"));
  // Each run beside the main one has its checkpoint, as the main one.
  EXPECT_TRUE(fs::is_regular_file(ck / "fit-strict" / "checkpoint.json"));
  EXPECT_TRUE(fs::is_regular_file(ck / "fit-random-search" / "checkpoint.json"));
  EXPECT_TRUE(fs::is_regular_file(ck / "snake-random-search-seed-8" / "checkpoint.json"));
  const nlohmann::json before = stripped(out / "paper.json");
  std::map<std::string, nlohmann::json> json_before;
  std::map<std::string, std::string> text_before;
  for (const auto& file : kResultJson) json_before[file] = stripped(out / file);
  for (const auto& file : kResultText) text_before[file] = read_text(out / file);
  // A checkpoint folder is never started over.
  const Outcome again = run_compctl(tiny + " --out " + out.string() + " --checkpoint " + ck.string());
  EXPECT_EQ(again.exit_code, 2) << again.output;
  const nlohmann::json sensitivity_before = stripped(out / "sensitivity.json");
  EXPECT_EQ(read_json(out / "sensitivity.json").at("settings").at("trials"), 2);
  // The sensitivity table's units (12 rows x 2 trials) are in the checkpoint; 18 of them forgotten, as if
  // interrupted.
  nlohmann::json checkpoint = read_json(ck / "checkpoint.json");
  nlohmann::json& units = checkpoint.at("state").at("sensitivity").at("units");
  ASSERT_EQ(units.size(), 24u);
  for (const auto& unit : units) EXPECT_FALSE(unit.is_null());
  for (std::size_t k = 6; k < units.size(); ++k) units[k] = nullptr;
  std::ofstream(ck / "checkpoint.json", std::ios::binary) << compctl::Checkpoint::seal(checkpoint);
  // Seed 8's results gone: the resume runs it again, reads seed 7 back, and ends with the same numbers. Beside the
  // main runs: the strict run of experiment 1 finished before the interruption and is read back; random search's
  // was interrupted before it began (no checkpoint) and runs again; of random search's snake seeds, 7 lost its
  // results and runs again, 8 is read back.
  fs::remove(out / "snake" / "seed-8" / "snake.json");
  fs::remove_all(ck / "fit-random-search");
  fs::remove(out / "snake-random-search" / "seed-7" / "snake.json");
  const Outcome resumed = run_compctl("paper --resume " + ck.string(), kNoGnuplot);
  ASSERT_EQ(resumed.exit_code, 0) << resumed.output;
  EXPECT_NE(resumed.output.find("sensitivity table, 6 of 24 trials done before"), std::string::npos) << resumed.output;
  const auto said = [&](const std::string& text) { return resumed.output.find(text) != std::string::npos; };
  EXPECT_TRUE(said("paper: fit, 2 of 2 trials done before, read from " + (ck / "fit/checkpoint.json").string()))
      << resumed.output;
  EXPECT_TRUE(said("paper: fit-strict, 2 of 2 trials done before")) << resumed.output;
  EXPECT_FALSE(said("paper: fit-random-search, ")) << "its checkpoint was removed: " << resumed.output;
  EXPECT_TRUE(said("paper: snake seed 7 done before")) << resumed.output;
  EXPECT_TRUE(said("paper: experiment 2 (snake), seed 8 (2/2)")) << resumed.output;
  EXPECT_FALSE(said("paper: experiment 2 (snake), seed 7")) << resumed.output;
  EXPECT_TRUE(said("paper: snake-random-search seed 8 done before")) << resumed.output;
  EXPECT_TRUE(said("paper: experiment 2 with random search, seed 7 (1/2)")) << resumed.output;
  EXPECT_FALSE(said("paper: experiment 2 with random search, seed 8")) << resumed.output;
  EXPECT_EQ(stripped(out / "paper.json"), before);
  EXPECT_EQ(stripped(out / "sensitivity.json"), sensitivity_before);
  for (const auto& file : kResultJson) EXPECT_EQ(stripped(out / file), json_before[file]) << file;
  for (const auto& file : kResultText) EXPECT_EQ(read_text(out / file), text_before[file]) << file;
  // Named, not a temporary: a range-for over a member of a temporary reads freed memory (ASan found it).
  const nlohmann::json resumed_checkpoint = read_json(ck / "checkpoint.json");
  for (const auto& unit : resumed_checkpoint.at("state").at("sensitivity").at("units")) EXPECT_FALSE(unit.is_null());
  EXPECT_TRUE(fs::is_regular_file(out / "snake" / "seed-8" / "snake.json"));
  // A resume with a setting that decides the results changed is refused.
  const Outcome changed = run_compctl("paper --quiet --resume " + ck.string() + " --episodes 10");
  EXPECT_EQ(changed.exit_code, 2) << changed.output;
  EXPECT_NE(changed.output.find("--episodes"), std::string::npos) << changed.output;
  const Outcome more = run_compctl("paper --quiet --resume " + ck.string() + " --sensitivity-trials 3");
  EXPECT_EQ(more.exit_code, 2) << more.output;
  EXPECT_NE(more.output.find("--sensitivity-trials"), std::string::npos) << more.output;
  // A checkpoint of an older compctl, made before the sensitivity table: refused before any work, naming the file,
  // the setting it lacks, and what to do.
  nlohmann::json old = read_json(ck / "checkpoint.json");
  for (const char* key : {"sensitivity_epochs", "sensitivity_trials"}) old.at("identity").erase(key);
  old.at("state").erase("sensitivity");
  std::ofstream(ck / "checkpoint.json", std::ios::binary) << compctl::Checkpoint::seal(old);
  const Outcome older = run_compctl("paper --resume " + ck.string());
  EXPECT_EQ(older.exit_code, 2) << older.output;
  for (const std::string& expected : {(ck / "checkpoint.json").string(), std::string("older compctl"),
                                      std::string("'sensitivity_epochs'"), std::string("another folder")})
    EXPECT_NE(older.output.find(expected), std::string::npos) << expected << ": " << older.output;
  fs::remove_all(ck);
  fs::remove_all(out);
}

}  // namespace
