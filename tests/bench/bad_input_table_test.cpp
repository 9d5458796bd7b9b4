// Bad input, row by row (tests/data/bad_input_table.tsv): each row's command line must end with its exit code
// and a short message holding its words, never a crash, a hang or a value repeated whole.
#include <gtest/gtest.h>

#include <compctl/core/checkpoint.hpp>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "cli_test_support.hpp"

namespace {

namespace fs = std::filesystem;

using compctl_cli_test::read_text;
using compctl_cli_test::run_compctl;

struct Row {
  int line;
  int exit_code;
  std::vector<std::string> words;
  std::string arguments;
};

std::vector<std::string> split(const std::string& text, char separator) {
  std::vector<std::string> parts;
  std::stringstream in(text);
  for (std::string part; std::getline(in, part, separator);) parts.push_back(part);
  return parts;
}

// "exit<TAB>word|word<TAB>arguments" lines; '#' starts a comment line.
std::vector<Row> read_rows() {
  std::ifstream in(std::string(COMPCTL_TEST_DATA_DIR) + "/bad_input_table.tsv");
  std::vector<Row> rows;
  int number = 0;
  for (std::string line; std::getline(in, line);) {
    ++number;
    if (line.empty() || line[0] == '#') continue;
    const std::vector<std::string> cells = split(line, '\t');
    if (cells.size() != 3) throw std::runtime_error("bad_input_table.tsv:" + std::to_string(number) + ": not 3 cells");
    rows.push_back({number, std::stoi(cells[0]), split(cells[1], '|'), cells[2]});
  }
  return rows;
}

void write(const fs::path& path, const std::string& text) { std::ofstream(path, std::ios::binary) << text; }

void replace_all(std::string& text, const std::string& from, const std::string& to) {
  for (std::size_t at = text.find(from); at != std::string::npos; at = text.find(from, at + to.size()))
    text.replace(at, from.size(), to);
}

// A copy of the checkpoint folder `from` whose checkpoint.json is `text`.
void damaged_copy(const fs::path& from, const fs::path& to, const std::string& text) {
  fs::create_directories(to);
  fs::copy_file(from / "history.jsonl", to / "history.jsonl");
  write(to / "checkpoint.json", text);
}

// The files the rows name as $D/...: deep, duplicate, overflowing and huge JSON, damaged checkpoints.
void make_fixtures(const fs::path& d) {
  fs::create_directories(d);
  const std::string deep_open(100000, '['), deep = deep_open + std::string(100000, ']');
  write(d / "deep_open.txt", deep_open);
  write(d / "deep.json", deep);
  write(d / "deep_config.json", "{\"task_settings\": " + deep + "}");
  write(d / "duplicate.json", "{\"max_evals\": 100, \"max_evals\": 200}");
  write(d / "duplicate_nested.json", "{\"task_settings\": {\"init_lower\": -1, \"init_lower\": -2}}");
  write(d / "overflow.json", "{\"max_evals\": 1e999}");
  write(d / "huge_value.json", "{\"task\": \"" + std::string(50000000, 'x') + "\"}");
  write(d / "array.json", "[1, 2]");
  write(d / "truncated.json", "{\"max_evals\": ");
  write(d / "unknown_key.json", "{\"max_evalz\": 10}");
  write(d / "optimizer_typo.json", "{\"optimizer\": \"cma-se\"}");
  write(d / "empty.json", "");
  write(d / "max_evals_float.json", "{\"max_evals\": 1e19}");
  write(d / "string_number.json", "{\"max_evals\": \"100\"}");

  // One finished run's checkpoint, and copies damaged in one field each.
  const fs::path good = d / "checkpoint";
  const auto made = run_compctl("optimize --task sphere --dim 3 --max-evals 300 --checkpoint " + good.string() +
                                " --checkpoint-every 1 --quiet --out " + (d / "checkpoint_out").string());
  ASSERT_EQ(made.exit_code, 0) << made.output;
  const std::string text = read_text(good / "checkpoint.json");
  const nlohmann::json checkpoint = nlohmann::json::parse(text);
  const auto with_run_field = [&](const std::string& name, const std::string& field, const nlohmann::json& value) {
    nlohmann::json j = checkpoint;
    j["state"]["optimizer"]["state"]["run"][field] = value;
    damaged_copy(good, d / name, compctl::Checkpoint::seal(j));
  };
  with_run_field("ck_lambda", "lambda", 1000000000);
  with_run_field("ck_lambda_one", "lambda", 1);
  with_run_field("ck_lambda_text", "lambda", "many");
  with_run_field("ck_sigma_negative", "sigma", -1);
  with_run_field("ck_sigma_zero", "sigma", 0);
  with_run_field("ck_sigma_nan", "sigma", "nan");
  with_run_field("ck_generation_negative", "generation", -5);
  nlohmann::json j = checkpoint;
  j["state"]["optimizer"]["state"]["run"]["mean"][0] = "nan";
  damaged_copy(good, d / "ck_mean_nan", compctl::Checkpoint::seal(j));
  j = checkpoint;
  j["state"]["optimizer"]["state"]["run"]["C"][0][1] =
      j["state"]["optimizer"]["state"]["run"]["C"][0][1].get<double>() + 1;
  damaged_copy(good, d / "ck_covariance_asymmetric", compctl::Checkpoint::seal(j));
  j = checkpoint;
  j["state"]["optimizer"]["state"]["run"]["C"][0][1] = "nan";
  damaged_copy(good, d / "ck_covariance_nan", compctl::Checkpoint::seal(j));
  j = checkpoint;
  j["state"]["finished"] = false;
  damaged_copy(good, d / "ck_finished_false", compctl::Checkpoint::seal(j));
  damaged_copy(good, d / "ck_truncated", text.substr(0, text.size() / 2));
  damaged_copy(good, d / "ck_empty", "");
  damaged_copy(good, d / "ck_array", "[]");
  std::string deep_settings = text, duplicate_every = text;
  replace_all(deep_settings, "\"settings\":{", "\"settings\":{\"deep\":" + deep + ",");
  damaged_copy(good, d / "ck_deep", deep_settings);
  replace_all(duplicate_every, "\"format\":", "\"every\":7,\"format\":");
  damaged_copy(good, d / "ck_duplicate_key", duplicate_every);
  nlohmann::json other_command = checkpoint;
  other_command["command"] = "compare";
  damaged_copy(good, d / "ck_other_command", compctl::Checkpoint::seal(other_command));
  nlohmann::json other_version = checkpoint;
  other_version["version"] = 99;
  damaged_copy(good, d / "ck_other_version", compctl::Checkpoint::seal(other_version));
}

TEST(BadInputTable, EveryRowEndsWithItsExitCodeAndWords) {
  const std::vector<Row> rows = read_rows();
  ASSERT_GE(rows.size(), 60u);
  const fs::path d = compctl_cli_test::fresh_dir("bad_input_table", "fixtures");
  make_fixtures(d);
  if (HasFatalFailure()) return;
  for (const Row& row : rows) {
    std::string arguments = row.arguments;
    replace_all(arguments, "$D", d.string());
    const auto outcome = run_compctl(arguments);
    SCOPED_TRACE("bad_input_table.tsv:" + std::to_string(row.line) + ": compctl " + row.arguments);
    EXPECT_EQ(outcome.exit_code, row.exit_code) << outcome.output.substr(0, 2000);
    for (const std::string& word : row.words)
      EXPECT_NE(outcome.output.find(word), std::string::npos) << "no '" << word << "' in: " << outcome.output;
    // A message quotes a short prefix of a value, never the whole of a long one.
    EXPECT_LT(outcome.output.size(), 3000u) << outcome.output.substr(0, 3000);
  }
  fs::remove_all(d);
}

}  // namespace
