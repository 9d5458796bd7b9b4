// Tests of the snake study as library calls (bench/studies/snake.hpp): a tiny training (18 episodes of 20
// control steps per style), its summary, checkpoint hooks, and the replays of its controller.
#include <gtest/gtest.h>

#include <algorithm>
#include <compctl/core/error.hpp>
#include <compctl/studies/snake.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <vector>

namespace {

namespace fs = std::filesystem;
using compctl::ConfigError;
using compctl::SnakePlayResult;
using compctl::SnakePlaySpec;
using compctl::SnakeStudyCallbacks;
using compctl::SnakeStudyResult;
using compctl::SnakeStudySpec;
using compctl::SnakeTrainingState;

SnakeStudySpec tiny_snake_spec(int threads) {
  SnakeStudySpec spec;
  spec.experiment = {{"episode", {{"control_steps", 20}}}};
  spec.episodes = 18;
  spec.styles = {"straight", "left"};
  spec.seed = 5;
  spec.threads = threads;
  return spec;
}

// snake.json without wall times and the run's own thread count and evaluator.
nlohmann::json results_of(const SnakeStudyResult& result) {
  nlohmann::json j = result.to_json();
  std::vector<nlohmann::json*> stack{&j};
  while (!stack.empty()) {
    nlohmann::json* node = stack.back();
    stack.pop_back();
    if (node->is_object()) node->erase("seconds");
    for (auto& child : *node)
      if (child.is_structured()) stack.push_back(&child);
  }
  j.erase("settings");
  return j;
}

// Names as the program's flags: "goal_radius" -> "--goal-radius".
std::string flag_of(const std::string& key) {
  std::string flag = "--" + key;
  std::replace(flag.begin(), flag.end(), '_', '-');
  return flag;
}

// One tiny training on two threads, shared by the tests.
class SnakeStudy : public ::testing::Test {
 protected:
  static void SetUpTestSuite() { result_ = new SnakeStudyResult(compctl::snake_study(tiny_snake_spec(2))); }
  static void TearDownTestSuite() { delete result_; }
  static SnakeStudyResult* result_;
};
SnakeStudyResult* SnakeStudy::result_ = nullptr;

TEST_F(SnakeStudy, SameBitsForOneAndTwoThreads) {
  const SnakeStudyResult one = compctl::snake_study(tiny_snake_spec(1));
  EXPECT_EQ(one.to_json()["settings"]["threads"], 1);
  EXPECT_EQ(result_->to_json()["settings"]["threads"], 2);
  EXPECT_EQ(results_of(one).dump(), results_of(*result_).dump());
  EXPECT_EQ(one.table(), result_->table());
}

TEST_F(SnakeStudy, SummaryHasAHeaderAndOneRowPerStyleInTrainingOrder) {
  std::istringstream table(result_->table());
  std::vector<std::string> lines;
  for (std::string line; std::getline(table, line);) lines.push_back(line);
  ASSERT_EQ(lines.size(), 3u) << result_->table();
  EXPECT_EQ(lines[0].rfind("style", 0), 0u);
  ASSERT_EQ(result_->training.styles.size(), 2u);
  for (std::size_t k = 0; k < 2; ++k) {
    const auto& s = result_->training.styles[k];
    std::istringstream row(lines[k + 1]);
    std::string style, reward, distance, side, heading;
    unsigned long long episodes = 0;
    row >> style >> reward >> distance >> side >> heading >> episodes;
    EXPECT_EQ(style, k == 0 ? "straight" : "left");
    EXPECT_EQ(episodes, s.training.evaluations);
    EXPECT_GE(episodes, 18u);
    char expected[40];
    std::snprintf(expected, sizeof expected, "%.2f", s.episode.reward);
    EXPECT_EQ(reward, expected);
    // Row k of the gating table has k + 1 weights.
    double w = 0;
    int weights = 0;
    while (row >> w) ++weights;
    EXPECT_EQ(weights, static_cast<int>(k) + 1) << lines[k + 1];
  }
}

TEST(SnakeStudySpec, BadStyleIsAConfigErrorNamingTheFieldBeforeAnyWork) {
  SnakeStudySpec spec = tiny_snake_spec(1);
  spec.styles = {"left", "up"};
  spec.names = flag_of;
  int generations = 0;
  SnakeStudyCallbacks callbacks;
  callbacks.progress = [&](const std::string&) { ++generations; };
  try {
    compctl::snake_study(spec, callbacks);
    FAIL() << "a style 'up' was trained";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--styles");
    EXPECT_NE(std::string(e.what()).find("up"), std::string::npos) << e.what();
  }
  EXPECT_EQ(generations, 0);
  for (auto bad : {std::function<void(SnakeStudySpec&)>([](SnakeStudySpec& s) { s.reward_mode = "sideways"; }),
                   std::function<void(SnakeStudySpec&)>([](SnakeStudySpec& s) { s.threads = 0; }),
                   std::function<void(SnakeStudySpec&)>([](SnakeStudySpec& s) { s.episodes = 0; })}) {
    SnakeStudySpec wrong = tiny_snake_spec(1);
    bad(wrong);
    EXPECT_THROW(compctl::plan_snake_study(wrong), ConfigError);
    EXPECT_THROW(compctl::snake_study(wrong, callbacks), ConfigError);
  }
  EXPECT_EQ(generations, 0);
}

TEST_F(SnakeStudy, SavesAfterEveryStyleAndAResumeEndsWithTheSameBits) {
  std::vector<SnakeTrainingState> saved;
  SnakeStudyCallbacks callbacks;
  callbacks.save = [&](const SnakeTrainingState& s) { saved.push_back(s); };
  const SnakeStudyResult whole = compctl::snake_study(tiny_snake_spec(1), callbacks);
  ASSERT_EQ(saved.size(), 2u);  // save_every 0: after each of the two styles
  EXPECT_EQ(saved[0].done.size(), 1u);
  EXPECT_TRUE(saved[1].finished);
  EXPECT_EQ(results_of(whole).dump(), results_of(*result_).dump());

  // Every generation saved too; a resume from one part-way through a style ends with the same bits.
  std::vector<SnakeTrainingState> often;
  callbacks.save = [&](const SnakeTrainingState& s) { often.push_back(s); };
  callbacks.save_every = 1;
  compctl::snake_study(tiny_snake_spec(1), callbacks);
  ASSERT_GT(often.size(), saved.size());
  const SnakeTrainingState* part_way = nullptr;
  for (const auto& s : often)
    if (s.current && !s.done.empty() && !part_way) part_way = &s;
  ASSERT_NE(part_way, nullptr);
  SnakeStudySpec resumed = tiny_snake_spec(2);
  resumed.resume = *part_way;
  EXPECT_EQ(results_of(compctl::snake_study(resumed)).dump(), results_of(whole).dump());
}

TEST_F(SnakeStudy, PlayReplaysTheTrainedEpisodesBitForBitAndSchedulesAsTheStyle) {
  const fs::path dir = fs::path(testing::TempDir()) / "snake_study_test";
  fs::create_directories(dir);
  const std::string file = (dir / "controller.json").string();
  std::ofstream(file) << result_->controller_json().dump();
  for (const auto& s : result_->training.styles) {
    SnakePlaySpec spec;
    spec.controller = file;
    spec.style = compctl::to_string(s.style);
    const SnakePlayResult play = compctl::play_snake(spec);
    ASSERT_TRUE(play.episode.has_value());
    EXPECT_EQ(play.stem, "play");
    EXPECT_TRUE(play.stored);
    EXPECT_EQ(play.episode->reward, s.episode.reward);
    EXPECT_EQ(play.report["episode"]["head_trajectory"].size(), s.episode.head_trajectory.size());
    spec.style.reset();
    spec.schedule = compctl::to_string(s.style) + ":1";
    spec.replays = true;
    const SnakePlayResult schedule = compctl::play_snake(spec);
    ASSERT_TRUE(schedule.run.has_value());
    EXPECT_EQ(schedule.stem, "schedule");
    EXPECT_EQ(schedule.replays.size(), 1u);
    EXPECT_TRUE(schedule.run->switches.empty());
  }
  fs::remove_all(dir);
}

TEST(SnakePlaySpec, ModeErrorsComeBeforeTheControllerFileIsRead) {
  SnakePlaySpec spec;
  spec.controller = "/nonexistent/controller.json";
  spec.names = flag_of;
  try {
    compctl::play_snake(spec);
    FAIL() << "no mode given, yet it played";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--style");
  }
  spec.style = "left";
  spec.goal = "1,1";
  EXPECT_THROW(compctl::play_snake(spec), ConfigError);
  spec.style.reset();
  spec.goal_radius = 0;  // a bad goal is named before the file is read
  try {
    compctl::play_snake(spec);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--goal-radius");
  }
  spec.goal_radius.reset();
  try {  // and only then the file
    compctl::play_snake(spec);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "--play");
    EXPECT_NE(std::string(e.what()).find("/nonexistent/controller.json"), std::string::npos);
  }
}

}  // namespace
