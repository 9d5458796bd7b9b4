// Tests of `compctl snake --play` with --schedule, --goto and --html: the real program on a hand-built
// three-style controller (no training, so these are fast), and one tiny training for its page.
#include <gtest/gtest.h>

#include <compctl/tasks/controllers/table_sub_controller.hpp>
#include <compctl/tasks/experiments/snake_controller_file.hpp>
#include <compctl/tasks/snake_locomotion_settings.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "cli_test_support.hpp"

namespace compctl {
namespace {

namespace fs = std::filesystem;
using compctl_cli_test::Outcome;
using compctl_cli_test::read_json;
using compctl_cli_test::read_text;
using compctl_cli_test::run_compctl;

// The JSON block of a replay page, parsed.
nlohmann::json page_data(const fs::path& page) {
  const std::string html = read_text(page);
  const std::string open = "<script type=\"application/json\" id=\"episode-data\">";
  const std::size_t begin = html.find(open);
  EXPECT_NE(begin, std::string::npos);
  const std::size_t from = begin + open.size();
  const std::size_t end = html.find("</script>", from);
  EXPECT_NE(end, std::string::npos);
  return nlohmann::json::parse(html.substr(from, end - from));
}

std::unique_ptr<SubController> gait(const SnakeLocomotionSettings& s, double offset_gene) {
  auto sub = std::make_unique<TableSubController>(s.prototype());
  Eigen::VectorXd genes(16);
  genes.head(8).setConstant(0.5);
  genes.tail(8).setConstant(offset_gene);  // positive offsets turn left
  sub->set_parameters(genes);
  return sub;
}

class SnakeSteer : public ::testing::Test {
 protected:
  static void SetUpTestSuite() {
    dir_ = new fs::path(compctl_cli_test::fresh_dir("compctl_steer", "test"));
    fs::create_directories(*dir_);
    SnakeLocomotionSettings s;
    s.episode.control_steps = 40;
    CompositionalController c(4.0);
    c.add_task(gait(s, 0.0), Eigen::VectorXd::Constant(1, 0.0), "straight");
    c.add_task(gait(s, 0.8), Eigen::Vector2d(-0.3, 0.4), "left");
    c.add_task(gait(s, -0.8), Eigen::Vector3d(-0.3, -0.4, 0.5), "right");
    std::ofstream(*dir_ / "controller.json") << snake_controller_json(c, s).dump(1);
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
  }
  static std::string controller() { return (*dir_ / "controller.json").string(); }
  static fs::path* dir_;
};
fs::path* SnakeSteer::dir_ = nullptr;

TEST_F(SnakeSteer, SingleStyleScheduleIsTheStyleReplayBitForBit) {
  const fs::path a = *dir_ / "style", b = *dir_ / "one";
  const Outcome o1 = run_compctl("snake --play " + controller() + " --style straight --out " + a.string());
  ASSERT_EQ(o1.exit_code, 0) << o1.output;
  const Outcome o2 = run_compctl("snake --play " + controller() + " --schedule straight:2 --out " + b.string());
  ASSERT_EQ(o2.exit_code, 0) << o2.output;
  const nlohmann::json episode = read_json(a / "play.json")["episode"];
  const nlohmann::json run = read_json(b / "schedule.json")["run"];
  ASSERT_EQ(run["steps"], 40);
  ASSERT_EQ(episode["steps"], 40);
  ASSERT_EQ(run["records"].size(), 41u);
  for (std::size_t i = 0; i <= 40; ++i) {
    EXPECT_EQ(run["records"][i]["head"], episode["head_trajectory"][i]) << i;
    EXPECT_EQ(run["records"][i]["com"], episode["centre_of_mass_trajectory"][i]) << i;
  }
  EXPECT_TRUE(run["switches"].empty());
  EXPECT_TRUE(fs::exists(b / "schedule.dat"));
}

TEST_F(SnakeSteer, ScheduleSwitchesAndTheHtmlPageHoldsEveryFrame) {
  const fs::path out = *dir_ / "schedule", page = *dir_ / "schedule.html";
  const Outcome o =
      run_compctl("snake --play " + controller() + " --schedule straight:1,left:1.5,right:1 --blend 0.5 " + "--html " +
                  page.string() + " --out " + out.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const nlohmann::json run = read_json(out / "schedule.json")["run"];
  ASSERT_EQ(run["steps"], 70);
  ASSERT_EQ(run["switches"].size(), 2u);
  EXPECT_EQ(run["switches"][0]["step"], 21);
  EXPECT_EQ(run["switches"][0]["to"], "left");
  EXPECT_EQ(run["switches"][1]["step"], 51);
  EXPECT_EQ(run["switches"][1]["to"], "right");
  const nlohmann::json data = page_data(page);
  ASSERT_EQ(data["runs"].size(), 1u);
  const nlohmann::json& frames = data["runs"][0]["frames"];
  ASSERT_EQ(frames.size(), 71u);
  for (const nlohmann::json& f : frames) {
    ASSERT_EQ(f["segments"].size(), 9u);
    ASSERT_EQ(f["weights"].size(), 3u);
  }
  EXPECT_EQ(frames[70]["style"], "right");
  EXPECT_EQ(data["runs"][0]["switches"].size(), 2u);
  // Self-contained: no external scripts or resources.
  const std::string html = read_text(page);
  EXPECT_EQ(html.find("src="), std::string::npos);
  EXPECT_EQ(html.find("http"), std::string::npos);
}

TEST_F(SnakeSteer, GotoTurnsLeftFirstForAGoalOnTheLeft) {
  const fs::path out = *dir_ / "goal", page = *dir_ / "goal.html";
  const Outcome o = run_compctl("snake --play " + controller() + " --goto 0.5,2 --time-limit 6 --blend 0.25 --html " +
                                page.string() + " --out " + out.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const nlohmann::json report = read_json(out / "goal.json");
  const nlohmann::json& run = report["run"];
  ASSERT_GT(run["records"].size(), 1u);
  EXPECT_EQ(run["records"][1]["style"], "left");  // the rule's first choice
  EXPECT_TRUE(run.contains("arrived"));
  EXPECT_EQ(run["records"].size(), run["steps"].get<std::size_t>() + 1);
  const nlohmann::json data = page_data(page);
  EXPECT_EQ(data["runs"][0]["frames"].size(), run["steps"].get<std::size_t>() + 1);
  EXPECT_EQ(data["runs"][0]["goal"]["x"], 0.5);
}

TEST_F(SnakeSteer, TrainingAndStyleReplayWriteAPage) {
  const fs::path train = *dir_ / "train", page = *dir_ / "train.html";
  const Outcome o =
      run_compctl("snake --episodes 9 --snake '{\"episode\": {\"control_steps\": 20}}' --seed 3 --quiet --html " +
                  page.string() + " --out " + train.string());
  ASSERT_EQ(o.exit_code, 0) << o.output;
  const nlohmann::json data = page_data(page);
  const nlohmann::json trained = read_json(train / "snake.json");
  ASSERT_EQ(data["runs"].size(), 3u);
  for (std::size_t i = 0; i < 3; ++i)
    EXPECT_EQ(data["runs"][i]["frames"].size(), trained["styles"][i]["steps"].get<std::size_t>() + 1) << i;
  const fs::path style_page = *dir_ / "left.html";
  const Outcome p = run_compctl("snake --play " + controller() + " --style left --html " + style_page.string() +
                                " --out " + (*dir_ / "left").string());
  ASSERT_EQ(p.exit_code, 0) << p.output;
  const nlohmann::json left = read_json(*dir_ / "left" / "play.json")["episode"];
  EXPECT_EQ(page_data(style_page)["runs"][0]["frames"].size(), left["steps"].get<std::size_t>() + 1);
}

TEST_F(SnakeSteer, BadInputExitsTwoNamingTheFlag) {
  struct Case {
    std::string arguments, names;
  };
  const std::string play = "snake --play " + controller() + " --out " + (*dir_ / "bad").string();
  for (const Case& c :
       {Case{play + " --schedule up:2", "--schedule"}, Case{play + " --schedule left:0", "--schedule"},
        Case{play + " --style left --schedule left:1", "--play"}, Case{play + " --goto 1", "--goto"},
        Case{play + " --goto 1,x", "--goto"}, Case{play + " --goto 1,1 --goal-radius 0", "--goal-radius"},
        Case{play + " --goto 1,1 --turn-on 5 --turn-off 10", "--turn-off"},
        Case{play + " --schedule left:1 --blend -1", "--blend"}, Case{play + " --style left --blend 1", "--blend"},
        Case{play + " --schedule left:1 --time-limit 3", "--time-limit"},
        Case{"snake --episodes 9 --schedule left:1", "--schedule"}}) {
    const Outcome o = run_compctl(c.arguments);
    EXPECT_EQ(o.exit_code, 2) << c.arguments << "\n" << o.output;
    EXPECT_NE(o.output.find(c.names), std::string::npos) << c.arguments << "\n" << o.output;
  }
}

}  // namespace
}  // namespace compctl
