// Tests of `compctl snake`: the real program, real files, a tiny training budget (kTinySnake: 18 episodes of 20
// control steps per style).
#include <gtest/gtest.h>

#include <compctl/core/json.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;
using compctl_cli_test::kTinySnake;
using compctl_cli_test::Outcome;
using compctl_cli_test::read_json;
using compctl_cli_test::run_compctl;
using compctl_cli_test::without_timings;

fs::path fresh_snake_dir(const std::string& name) { return compctl_cli_test::fresh_dir("compctl_snake_test", name); }

// One tiny training shared by the tests that read its files.
class SnakeCommand : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(fresh_snake_dir("train"));
    const Outcome o = run_compctl(kTinySnake + " --threads 2 --out " + dir_->string());
    output_ = new std::string(o.output);
    exit_code_ = o.exit_code;
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete output_;
  }
  static fs::path* dir_;
  static std::string* output_;
  static int exit_code_;
};
fs::path* SnakeCommand::dir_ = nullptr;
std::string* SnakeCommand::output_ = nullptr;
int SnakeCommand::exit_code_ = -1;

TEST_F(SnakeCommand, TrainsThreeStylesAndWritesResultsAndController) {
  ASSERT_EQ(exit_code_, 0) << *output_;
  for (const char* column : {"style", "reward", "heading", "episodes", "gating row", "straight", "left", "right"})
    EXPECT_NE(output_->find(column), std::string::npos) << column << "\n" << *output_;
  const auto j = read_json(*dir_ / "snake.json");
  EXPECT_EQ(j["command"], "snake");
  EXPECT_TRUE(j["build"].contains("compiler"));
  EXPECT_EQ(j["experiment"]["learner"]["max_evaluations"], 18);
  EXPECT_EQ(j["experiment"]["learner"]["optimizer"], "rbm-es");
  EXPECT_EQ(j["experiment"]["episode"]["control_steps"], 20);
  EXPECT_EQ(j["settings"]["seed"], 5);
  ASSERT_EQ(j["styles"].size(), 3u);
  const char* names[] = {"straight", "left", "right"};
  for (std::size_t k = 0; k < 3; ++k) {
    const auto& s = j["styles"][k];
    EXPECT_EQ(s["style"], names[k]);
    EXPECT_EQ(s["episodes"], 18);
    EXPECT_EQ(s["gating_weights"].size(), k + 1);
    EXPECT_EQ(s["head_trajectory"].size(), s["steps"].get<std::size_t>() + 1);
    // No forgetting: the style re-evaluated after the later ones were trained, the same bits.
    EXPECT_EQ(s["reward_after_all"].get<double>(), s["reward"].get<double>());
    EXPECT_EQ(s["reward"].get<double>(), -s["training"]["error"].get<double>());
  }
  ASSERT_EQ(j["gating_table"].size(), 3u);
  EXPECT_EQ(j["gating_table"][0][1].get<double>(), 0.0);  // sub-controller 2 did not exist for task 1

  const compctl::CompositionalController c =
      compctl::CompositionalController::load((*dir_ / "controller.json").string());
  ASSERT_EQ(c.task_count(), 3u);
  EXPECT_EQ(c.task_name(1), "left");
  EXPECT_EQ(c.output_size(), 16);
  EXPECT_EQ(c.input_size(), 0);
  EXPECT_TRUE(fs::exists(*dir_ / "summary.txt"));
  if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
    EXPECT_TRUE(fs::exists(*dir_ / "fig8_trajectories.png"));
    EXPECT_TRUE(fs::exists(*dir_ / "fig9_gating.png"));
  }
}

TEST_F(SnakeCommand, PlayReproducesEveryTrainedStyleBitForBit) {
  ASSERT_EQ(exit_code_, 0) << *output_;
  const auto trained = read_json(*dir_ / "snake.json");
  for (std::size_t k = 0; k < 3; ++k) {
    const std::string style = trained["styles"][k]["style"];
    const fs::path out = *dir_ / ("play_" + style);
    const Outcome o = run_compctl("snake --play " + (*dir_ / "controller.json").string() + " --style " + style +
                                  " --out " + out.string());
    ASSERT_EQ(o.exit_code, 0) << o.output;
    const auto p = read_json(out / "play.json");
    EXPECT_EQ(p["row"], k);
    EXPECT_EQ(p["episode"]["reward"].get<double>(), trained["styles"][k]["reward"].get<double>()) << style;
    EXPECT_EQ(p["episode"]["head_trajectory"], trained["styles"][k]["head_trajectory"]) << style;
    EXPECT_EQ(p["snake_locomotion"]["episode"]["control_steps"], 20);  // the settings came with the controller
    if (std::system("command -v gnuplot > /dev/null 2>&1") == 0) {
      EXPECT_TRUE(fs::exists(out / "play.png"));
    }
  }
}

TEST_F(SnakeCommand, SameSeedSameResultsForOneThread) {
  ASSERT_EQ(exit_code_, 0) << *output_;
  const fs::path one = fresh_snake_dir("one");
  const Outcome o = run_compctl(kTinySnake + " --threads 1 --out " + one.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  nlohmann::json a = read_json(*dir_ / "snake.json"), b = read_json(one / "snake.json");
  EXPECT_EQ(b["settings"]["threads"], 1);
  for (auto* j : {&a, &b}) {
    *j = without_timings(*j);
    (*j).erase("settings");
  }
  EXPECT_EQ(a.dump(), b.dump());
  fs::remove_all(one);
}

TEST_F(SnakeCommand, BadInputExitsTwoNamingTheFileOrField) {
  ASSERT_EQ(exit_code_, 0) << *output_;
  const fs::path dir = fresh_snake_dir("bad");
  fs::create_directories(dir);
  std::ofstream(dir / "broken.json") << "{\"format\": \"compctl.compositional_controller\",";
  nlohmann::json missing_tasks = read_json(*dir_ / "controller.json");
  missing_tasks["tasks"][1].erase("gating_coefficients");
  std::ofstream(dir / "malformed.json") << missing_tasks.dump();
  nlohmann::json bad_settings = read_json(*dir_ / "controller.json");
  bad_settings["snake_locomotion"]["episode"]["control_steps"] = -4;
  std::ofstream(dir / "bad_settings.json") << bad_settings.dump();
  compctl::CompositionalController fitting(4.0);
  fitting.add_task(std::make_unique<compctl::RecurrentNetwork>(), Eigen::VectorXd::Zero(1), "B1");
  fitting.save((dir / "fitting.json").string());
  const std::string controller = (*dir_ / "controller.json").string();

  struct Case {
    std::string arguments, expected;
  };
  const std::vector<Case> cases = {
      {"--play " + (dir / "nonexistent.json").string() + " --style left", "nonexistent.json"},
      {"--play " + (dir / "broken.json").string() + " --style left", "broken.json"},
      {"--play " + (dir / "malformed.json").string() + " --style left", "tasks[1].gating_coefficients"},
      {"--play " + (dir / "bad_settings.json").string() + " --style left", "episode.control_steps"},
      {"--play " + (dir / "fitting.json").string() + " --style left", "tasks[0].sub_controller"},
      {"--play " + controller + " --style up", "'--style' = 'up'"},
      {"--play " + controller, "'--style'"},
      {"--play " + controller + " --style left --episodes 5", "'--episodes'"},
      {"--play " + controller + " --style left --evaluator mpi", "'--evaluator' = \"mpi\": --play replays one episode"},
      {"--styles left,up --episodes 9", "'--styles' = 'up'"},
      {"--reward-mode sideways --episodes 9", "'--reward-mode' = 'sideways'"},
      {"--snake '{\"episode\": {\"control_steps\": -1}}'", "'episode.control_steps' = -1"},
      {"--snake '{\"episode\": {\"control_steps\": 10}'", "'--snake'"},
      {"--snake '{\"learner\": {\"max_evaluations\": \"many\"}}'", "'learner.max_evaluations'"},
      {"--episodes 0", "'--episodes' = 0"},
      {"--optimizer simulated-annealing --episodes 9", "'optimizer' = 'simulated-annealing'"},
      {"--style left --episodes 9", "'--style'"},
  };
  for (const auto& c : cases) {
    const Outcome o = run_compctl("snake " + c.arguments + " --quiet --out " + (dir / "out").string());
    EXPECT_EQ(o.exit_code, 2) << c.arguments << "\n" << o.output;
    EXPECT_NE(o.output.find(c.expected), std::string::npos) << c.arguments << "\n" << o.output;
    EXPECT_EQ(o.output.find("terminate"), std::string::npos) << o.output;
  }
  // The malformed files name themselves too.
  for (const char* file : {"malformed.json", "bad_settings.json", "fitting.json"}) {
    const Outcome o = run_compctl("snake --play " + (dir / file).string() + " --style left --quiet");
    EXPECT_NE(o.output.find(file), std::string::npos) << o.output;
  }
  fs::remove_all(dir);
}

}  // namespace
