// Fuzz target: the JSON readers of settings and parameters. The input's first line picks the reader and its
// subject ("optimizer cma-es 3": cma-es's parameters in 3 dimensions; "task sphere"; "snake_locomotion"; "snake";
// "cpg"; "episode"; "table"; "snake_experiment"; "fitting_experiment"), the rest is the JSON text, parsed as the
// program parses it. What a reader accepts must survive its own round trip (to_json, then the reader again).
#include <cstddef>
#include <cstdint>
#include <sstream>
#include <string>
#include <utility>

#include <compctl/core/json.hpp>
#include <compctl/core/optimizer_registry.hpp>
#include <compctl/core/search_space.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/experiments/fitting_experiment.hpp>
#include <compctl/tasks/experiments/snake_experiment.hpp>
#include <compctl/tasks/registry.hpp>
#include <compctl/tasks/snake_locomotion_settings.hpp>
#include <compctl/tasks/snake_settings_json.hpp>

#include "fuzz_support.hpp"

namespace {

using compctl::fuzz::expect_clean_refusal;

void read_optimizer_parameters(const std::string& name, long dimension, const nlohmann::json& parameters) {
  // A few dimensions only: the factory's memory checks for large ones are the table test's (one input there costs
  // what thousands cost here).
  const compctl::SearchSpace space = compctl::SearchSpace::box(1 + (dimension < 0 ? 0 : dimension % 8), -5.0, 5.0);
  const auto optimizer = compctl::make_optimizer(name, space, parameters, 1);
  compctl::make_optimizer(name, space, optimizer->parameters(), 1);
}

void read_task_settings(const std::string& name, const nlohmann::json& settings) {
  const auto task = compctl::make_task(name, settings);
  compctl::task_from_description(task->describe());
}

void read(const std::string& header, const std::string& body) {
  std::istringstream words(header);
  std::string reader, name;
  long dimension = 0;
  words >> reader >> name >> dimension;
  const nlohmann::json j = compctl::parse_json(body, "file", "'fuzz input'");
  if (reader == "optimizer") {
    read_optimizer_parameters(name, dimension, j);
  } else if (reader == "task") {
    read_task_settings(name, j);
  } else if (reader == "snake_locomotion") {
    compctl::SnakeLocomotionSettings::from_json(compctl::SnakeLocomotionSettings::from_json(j).to_json());
  } else if (reader == "snake") {
    compctl::snake_definition_from_json(compctl::to_json(compctl::snake_definition_from_json(j)));
  } else if (reader == "cpg") {
    compctl::cpg_settings_from_json(compctl::to_json(compctl::cpg_settings_from_json(j)));
  } else if (reader == "episode") {
    compctl::snake_episode_settings_from_json(compctl::to_json(compctl::snake_episode_settings_from_json(j)));
  } else if (reader == "table") {
    compctl::cpg_table_range_from_json(compctl::to_json(compctl::cpg_table_range_from_json(j)));
  } else if (reader == "snake_experiment") {
    compctl::SnakeExperiment::from_json(compctl::SnakeExperiment::from_json(j).to_json());
  } else if (reader == "fitting_experiment") {
    compctl::FittingExperiment::from_json(compctl::FittingExperiment::from_json(j).to_json());
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  static const bool registered = (compctl::register_builtin_optimizers(), true);
  (void)registered;
  const std::pair<std::string, std::string> input = compctl::fuzz::split_first_line(data, size);
  expect_clean_refusal([&] { read(input.first, input.second); });
  return 0;
}
