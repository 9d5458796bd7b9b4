#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <compctl/core/checkpoint.hpp>
#include <compctl/core/error.hpp>
#include <compctl/core/run.hpp>
#include <compctl/optimizers/random_search.hpp>
#include <compctl/tasks/test_functions.hpp>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <thread>

namespace compctl {
namespace {

namespace fs = std::filesystem;

fs::path fresh_dir(const std::string& name) {
  const fs::path dir =
      fs::temp_directory_path() / ("compctl_checkpoint_test_" + name + "_" + std::to_string(::getpid()));
  fs::remove_all(dir);
  return dir;
}

std::string read_text(const fs::path& path) {
  std::ifstream in(path, std::ios::binary);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

std::string error_of(const std::function<void()>& f) {
  try {
    f();
  } catch (const ConfigError& e) {
    return e.what();
  }
  return "(no ConfigError)";
}

const nlohmann::json kSettings = {{"task", "sphere"}, {"dim", 3}};
const nlohmann::json kIdentity = {{"task", {{"name", "sphere"}, {"dimension", 3}}},
                                  {"budget", {{"max_evaluations", 500}}}};

// Writes one checkpoint and lets go of the folder (and its lock), as a process that ended would.
void write_once(const fs::path& dir, const std::string& command, const nlohmann::json& state) {
  Checkpoint c = Checkpoint::start(dir.string(), command, kSettings, kIdentity, 1);
  c.write(state);
}

TEST(Checkpoint, WritesAndOpensTheWholeEnvelope) {
  const fs::path dir = fresh_dir("roundtrip");
  {
    Checkpoint c = Checkpoint::start(dir.string(), "optimize", kSettings, kIdentity, 7);
    EXPECT_FALSE(Checkpoint::exists(dir.string()));  // nothing is written before the first write
    c.write({{"generation", 1}});
    c.write({{"generation", 2}, {"x", 0.1}});
  }
  ASSERT_TRUE(Checkpoint::exists(dir.string()));

  const Checkpoint r = Checkpoint::open(dir.string(), "optimize");
  EXPECT_EQ(r.settings(), kSettings);
  EXPECT_EQ(r.identity(), kIdentity);
  EXPECT_EQ(r.every(), 7u);
  EXPECT_EQ(r.state()["generation"], 2);
  EXPECT_EQ(r.state()["x"].get<double>(), 0.1);
  const nlohmann::json raw = nlohmann::json::parse(read_text(dir / "checkpoint.json"));
  EXPECT_EQ(raw["format"], "compctl.checkpoint");
  EXPECT_EQ(raw["version"], Checkpoint::kVersion);
  // The checksum comes first and covers the rest.
  EXPECT_EQ(read_text(dir / "checkpoint.json").rfind("{\"checksum\":\"fnv1a64:", 0), 0u);
  EXPECT_EQ(raw["command"], "optimize");
  EXPECT_EQ(raw["writes"], 2);
  // No temporary file is left next to it: only the checkpoint and its lock file.
  std::vector<std::string> files;
  for (const auto& entry : fs::directory_iterator(dir)) files.push_back(entry.path().filename().string());
  std::sort(files.begin(), files.end());
  EXPECT_EQ(files, (std::vector<std::string>{"checkpoint.json", "checkpoint.lock"}));
  fs::remove_all(dir);
}

TEST(Checkpoint, RemovesOnlyTheTemporariesOfInterruptedWrites) {
  const fs::path dir = fresh_dir("stale");
  write_once(dir, "optimize", {{"generation", 1}});
  std::ofstream(dir / "checkpoint.json.tmp.12345") << "{\"half";
  std::ofstream(dir / "run.json.tmp.12345") << "{}";
  Checkpoint::open(dir.string(), "optimize").remove_stale_temporaries();
  EXPECT_FALSE(fs::exists(dir / "checkpoint.json.tmp.12345"));
  EXPECT_TRUE(fs::exists(dir / "run.json.tmp.12345"));
  EXPECT_EQ(Checkpoint::open(dir.string(), "optimize").state()["generation"], 1);
  fs::remove_all(dir);
}

TEST(Checkpoint, OneProcessAtATimeHoldsAFolder) {
  const fs::path dir = fresh_dir("lock");
  {
    Checkpoint c = Checkpoint::start(dir.string(), "optimize", kSettings, kIdentity, 1);
    c.write({{"generation", 1}});
    // flock conflicts between open file descriptions even within one process, which stands in for another one.
    const std::string message = error_of([&] { Checkpoint::open(dir.string(), "optimize"); });
    EXPECT_NE(message.find("in use by another compctl process"), std::string::npos) << message;
  }
  EXPECT_NO_THROW(Checkpoint::open(dir.string(), "optimize"));  // released with the object
  fs::remove_all(dir);
}

TEST(Checkpoint, StateGivenAsTextReadsBackAsTheSameJson) {
  const fs::path dir = fresh_dir("text");
  const nlohmann::json state = {{"trials", {nullptr, {{"x", 0.1}, {"y", "inf"}}}}};
  {
    Checkpoint c = Checkpoint::start(dir.string(), "fit", kSettings, kIdentity, 1);
    c.write_text(state.dump());
  }
  const Checkpoint r = Checkpoint::open(dir.string(), "fit");
  EXPECT_EQ(r.state(), state);
  EXPECT_EQ(r.settings(), kSettings);
  fs::remove_all(dir);
}

TEST(Checkpoint, DueEveryNUnits) {
  const fs::path dir = fresh_dir("due");
  Checkpoint c = Checkpoint::start(dir.string(), "optimize", kSettings, kIdentity, 3);
  EXPECT_FALSE(c.due(0));
  EXPECT_FALSE(c.due(2));
  EXPECT_TRUE(c.due(3));
  EXPECT_TRUE(c.due(6));
  EXPECT_FALSE(c.due(7));
  EXPECT_THROW(c.set_every(0), ConfigError);
  EXPECT_THROW(Checkpoint::start(fresh_dir("due0").string(), "optimize", kSettings, kIdentity, 0), ConfigError);
  fs::remove_all(dir);
}

TEST(Checkpoint, NeverStartsOverAnExistingCheckpoint) {
  const fs::path dir = fresh_dir("exists");
  Checkpoint c = Checkpoint::start(dir.string(), "optimize", kSettings, kIdentity, 1);
  c.write({{"generation", 1}});
  const std::string before = read_text(dir / "checkpoint.json");
  const std::string message = error_of([&] { Checkpoint::start(dir.string(), "optimize", kSettings, kIdentity, 1); });
  EXPECT_EQ(read_text(dir / "checkpoint.json"), before);
  EXPECT_NE(message.find("already holds a checkpoint"), std::string::npos) << message;
  EXPECT_NE(message.find("--resume"), std::string::npos) << message;
  // Even a corrupt file counts: it is not overwritten by a fresh start either.
  std::ofstream(dir / "checkpoint.json") << "{\"format\": \"compctl.chec";
  EXPECT_THROW(Checkpoint::start(dir.string(), "optimize", kSettings, kIdentity, 1), ConfigError);
  EXPECT_EQ(read_text(dir / "checkpoint.json"), "{\"format\": \"compctl.chec");
  fs::remove_all(dir);
}

TEST(Checkpoint, CorruptMissingOrForeignFilesAreNamedAndLeftAlone) {
  const fs::path dir = fresh_dir("corrupt");
  const std::string file = (dir / "checkpoint.json").string();
  EXPECT_NE(error_of([&] { Checkpoint::open(dir.string(), "optimize"); }).find("holds no checkpoint"),
            std::string::npos);

  write_once(dir, "optimize", {{"generation", 1}});
  const std::string good = read_text(file);
  // Changed on purpose and sealed again (Checkpoint::seal), so that the checks behind the checksum are reached.
  auto patched = [&](const char* key, const nlohmann::json& value) {
    nlohmann::json j = nlohmann::json::parse(good);
    j[key] = value;
    return Checkpoint::seal(j);
  };
  std::string unsealed = good, one_space = good, no_checksum = good;
  unsealed.replace(unsealed.find("\"generation\":1"), 14, "\"generation\":2");
  one_space.insert(one_space.find("\"state\""), " ");
  no_checksum.erase(1, no_checksum.find("\"command\"") - 1);
  std::string other_digit = good, short_checksum = good;
  const std::size_t digit = good.find("fnv1a64:") + 8;
  other_digit[digit] = other_digit[digit] == '0' ? '1' : '0';
  short_checksum.erase(digit, 1);

  const std::vector<std::pair<std::string, std::string>> cases = {
      {good.substr(0, good.size() / 2), "is corrupt"},
      {"[1, 2]", "is not a compctl checkpoint"},
      {patched("version", 99), "format version 99"},
      {patched("version", 1), "version 1 had no checksum"},
      {patched("command", "fit"), "compctl fit"},
      {patched("settings", nullptr), "'settings'"},
      {patched("every", 0), "'every'"},
      {unsealed, "'checksum' = fnv1a64:"},
      {one_space, "does not match its content"},
      {no_checksum, "'checksum' (\"fnv1a64:<16 hex digits>\", first in the file) is missing"},
      {other_digit, "does not match its content"},
      {short_checksum, "is missing or malformed"},
  };
  for (const auto& [text, expected] : cases) {
    std::ofstream(file, std::ios::binary | std::ios::trunc) << text;
    const std::string message = error_of([&] { Checkpoint::open(dir.string(), "optimize"); });
    EXPECT_NE(message.find(expected), std::string::npos) << message;
    EXPECT_NE(message.find(file), std::string::npos) << message;
    EXPECT_EQ(read_text(file), text);
  }
  fs::remove_all(dir);
}

TEST(Checkpoint, MismatchedIdentityNamesTheFirstDifferingSetting) {
  const fs::path dir = fresh_dir("identity");
  write_once(dir, "optimize", {{"generation", 1}});
  const Checkpoint r = Checkpoint::open(dir.string(), "optimize");
  EXPECT_NO_THROW(r.check_identity(kIdentity));
  nlohmann::json other = kIdentity;
  other["budget"]["max_evaluations"] = 600;
  const std::string message = error_of([&] { r.check_identity(other); });
  EXPECT_NE(message.find("'budget.max_evaluations' = 600"), std::string::npos) << message;
  EXPECT_NE(message.find("(500)"), std::string::npos) << message;
  fs::remove_all(dir);
}

// A setting the checkpoint does not record at all: it comes from an older compctl, and the message says so, with
// the file and the setting, rather than "differs from null".
TEST(Checkpoint, SettingMissingFromTheCheckpointSaysItIsFromAnOlderCompctl) {
  const fs::path dir = fresh_dir("older");
  write_once(dir, "optimize", {{"generation", 1}});
  const Checkpoint r = Checkpoint::open(dir.string(), "optimize");
  nlohmann::json newer = kIdentity;
  newer["new_setting"] = 7;
  const std::string message = error_of([&] { r.check_identity(newer); });
  for (const std::string& expected : {(dir / "checkpoint.json").string(), std::string("older compctl"),
                                      std::string("'new_setting'"), std::string("another folder")})
    EXPECT_NE(message.find(expected), std::string::npos) << expected << ": " << message;
  // A setting the checkpoint has and this version does not is a plain difference.
  nlohmann::json fewer = kIdentity;
  fewer.erase("task");
  EXPECT_EQ(error_of([&] { r.check_identity(fewer); }).find("older compctl"), std::string::npos);
  fs::remove_all(dir);
}

TEST(Checkpoint, RestoreTurnsMalformedStateIntoAConfigErrorNamingTheFile) {
  const fs::path dir = fresh_dir("restore");
  write_once(dir, "optimize", {{"generation", "one"}});
  const Checkpoint r = Checkpoint::open(dir.string(), "optimize");
  const std::string message =
      error_of([&] { r.restore([](const nlohmann::json& state) { (void)state.at("generation").get<int>(); }); });
  EXPECT_NE(message.find((dir / "checkpoint.json").string()), std::string::npos) << message;
  EXPECT_NE(message.find("not a usable checkpoint"), std::string::npos) << message;
  fs::remove_all(dir);
}

TEST(Checkpoint, WritesFromManyThreadsAreSerialised) {
  const fs::path dir = fresh_dir("threads");
  {
    Checkpoint c = Checkpoint::start(dir.string(), "fit", kSettings, kIdentity, 1);
    std::vector<std::thread> workers;
    for (int t = 0; t < 4; ++t)
      workers.emplace_back([&c, t] {
        for (int i = 0; i < 50; ++i) c.write({{"thread", t}, {"i", i}, {"payload", std::vector<double>(200, 0.5 + t)}});
      });
    for (auto& w : workers) w.join();
  }
  const Checkpoint r = Checkpoint::open(dir.string(), "fit");
  EXPECT_EQ(nlohmann::json::parse(read_text(dir / "checkpoint.json"))["writes"], 200);
  EXPECT_EQ(r.state()["i"], 49);
  fs::remove_all(dir);
}

TEST(FirstDifference, WalksObjectsInKeyOrderAndArraysInIndexOrder) {
  EXPECT_FALSE(first_difference(kIdentity, kIdentity));
  const nlohmann::json a = {{"a", 1}, {"b", {{"c", {1, 2, 3}}, {"d", "x"}}}, {"e", true}};
  nlohmann::json b = a;
  b["b"]["c"][1] = 5;
  b["e"] = false;
  auto d = first_difference(a, b);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->path, "b.c[1]");
  EXPECT_EQ(d->a, 2);
  EXPECT_EQ(d->b, 5);
  b = a;
  b.erase("a");
  d = first_difference(a, b);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->path, "a");
  EXPECT_TRUE(d->b.is_null());
  EXPECT_TRUE(d->missing_b);
  EXPECT_FALSE(d->missing_a);
  b = a;
  b["b"]["c"].push_back(4);
  d = first_difference(a, b);
  ASSERT_TRUE(d);
  EXPECT_EQ(d->path, "b.c[3]");
  EXPECT_EQ(d->b, 4);
  EXPECT_TRUE(d->missing_a);
  EXPECT_FALSE(d->missing_b);
  b = a;
  b["b"]["c"] = nullptr;
  d = first_difference(a, b);
  ASSERT_TRUE(d);
  EXPECT_FALSE(d->missing_a || d->missing_b) << "null is a value";
}

// The run loop's state callback sees the record a resume needs: stopping there and going on from it gives the
// uninterrupted run, bit for bit.
TEST(RunStateCallback, ResumingFromAnyGenerationsStateGivesTheSameRun) {
  const TestFunction task(TestFunctionKind::rastrigin, {.dimension = 4});
  SerialEvaluator evaluator;
  RunOptions options;
  options.budget.max_evaluations = 600;
  RandomSearch reference(task.search_space(), {.batch = 12}, 5);
  std::vector<std::pair<nlohmann::json, nlohmann::json>> states;  // (optimizer state, run so far) per generation
  RunOptions recording = options;
  recording.state_callbacks.push_back([&](const RunResult& so_far, const Optimizer& o) {
    EXPECT_EQ(so_far.stop_reason, StopReason::none);
    states.emplace_back(o.save_state(), so_far.to_json());
  });
  const RunResult full = run(reference, task, evaluator, recording);
  ASSERT_EQ(states.size(), full.generations);
  for (std::size_t g : {std::size_t{0}, std::size_t{17}, states.size() - 2}) {
    RandomSearch resumed(task.search_space(), {.batch = 12}, 5);
    resumed.load_state(states[g].first);
    RunOptions go_on = options;
    go_on.resume = RunResult::from_json(states[g].second);
    const RunResult rest = run(resumed, task, evaluator, go_on);
    EXPECT_EQ(rest.to_json(false).dump(), full.to_json(false).dump()) << "resumed after generation " << g + 1;
  }
}

}  // namespace
}  // namespace compctl
