#include "paper.hpp"

#include <algorithm>

#include <chrono>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/search_space.hpp>
#include <compctl/core/stop.hpp>
#include <compctl/core/units.hpp>
#include <compctl/optimizers/rbm_es.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/controllers/table_sub_controller.hpp>
#include <compctl/tasks/fitting_reading.hpp>
#include <filesystem>

#include "output.hpp"
#include "paper_report.hpp"

namespace compctl {
namespace {

namespace fs = std::filesystem;

std::string name_of(const PaperSpec& spec, const std::string& key) { return spec.names ? spec.names(key) : key; }

// Builds the experiment's optimiser once, so that a bad name or parameter stops the run before any work, with the
// setting named: the optimiser, else its parameters, else the experiment's object.
void check_optimizer(const PaperSpec& spec, const LearnerSettings& learner, Eigen::Index dimension,
                     const std::string& experiment_key) {
  try {
    make_optimizer(learner.optimizer, SearchSpace::unbounded(dimension, -0.5, 0.5), learner.optimizer_parameters, 1);
  } catch (const ConfigError& e) {
    std::string field = e.field() == "optimizer" ? name_of(spec, "optimizer") : name_of(spec, "optimizer_params");
    if (field.empty()) field = name_of(spec, experiment_key);
    if (field.empty()) field = experiment_key;
    // The name is the setting's own value: say why once, without the registry's field.
    std::string why = e.what();
    const std::string prefix = "'" + e.field() + "' = " + e.value() + ": ";
    if (e.field() == "optimizer" && why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
    throw ConfigError(field, e.value(), why);
  }
}

std::string seed_range(std::uint64_t first, std::int64_t count) {
  return std::to_string(first) + " .. " + std::to_string(first + static_cast<std::uint64_t>(count) - 1);
}

std::string seed_folder(const std::string& folder, std::uint64_t seed) {
  return folder + "/seed-" + std::to_string(seed);
}

// Experiment 2 (folder kSnakeFolder) or random search's (kSnakeRandomSearchFolder): one training per seed, or the
// snake.json kept from before an interruption.
std::vector<PaperSnakeRun> run_snake_seeds(const PaperSpec& spec, const std::string& folder,
                                           const PaperCallbacks& callbacks) {
  const bool main = folder == kSnakeFolder;
  std::vector<PaperSnakeRun> runs;
  for (std::int64_t i = 0; i < spec.snake_seeds; ++i) {
    PaperSnakeRun run;
    run.seed = spec.first_seed + static_cast<std::uint64_t>(i);
    SnakeStudySpec snake = main ? spec.snake_spec(run.seed) : spec.snake_random_search_spec(run.seed);
    SnakeStudyCallbacks hooks;
    std::optional<nlohmann::json> kept;
    if (callbacks.before_snake) kept = callbacks.before_snake(folder, snake, hooks);
    if (kept) {
      run.json = std::move(*kept);
    } else {
      tell(callbacks.line, std::string("paper: experiment 2 ") + (main ? "(snake)" : "with random search") + ", seed " +
                               std::to_string(run.seed) + " (" + std::to_string(i + 1) + "/" +
                               std::to_string(spec.snake_seeds) + ")");
      hooks.progress = callbacks.progress;
      hooks.line = callbacks.line;
      run.result = snake_study(snake, hooks);
      run.json = run.result->to_json();
      if (callbacks.after_snake) callbacks.after_snake(folder, *run.result);
    }
    runs.push_back(std::move(run));
  }
  return runs;
}

// Experiment 2 (and random search's, when asked) with one unit per seed, in result.snake and result.snake_random in
// the order of seeds whatever order the units end in.
void run_snake_units(const PaperSpec& spec, bool random_search, const PaperCallbacks& callbacks, UnitExecutor& units,
                     PaperResult& result) {
  std::vector<SnakeStudySpec> specs;
  for (std::int64_t i = 0; i < spec.snake_seeds; ++i) specs.push_back(spec.snake_spec(spec.first_seed + i));
  if (random_search)
    for (std::int64_t i = 0; i < spec.snake_seeds; ++i)
      specs.push_back(spec.snake_random_search_spec(spec.first_seed + i));
  const auto folder_of = [&](std::size_t k) {
    return std::string(k < static_cast<std::size_t>(spec.snake_seeds) ? kSnakeFolder : kSnakeRandomSearchFolder);
  };
  std::vector<std::optional<PaperSnakeRun>> runs(specs.size());
  std::vector<nlohmann::json> list;
  std::vector<std::size_t> index;  // per unit, its place in specs
  for (std::size_t k = 0; k < specs.size(); ++k) {
    std::optional<nlohmann::json> kept;
    if (callbacks.kept_snake) kept = callbacks.kept_snake(folder_of(k), specs[k]);
    if (kept) {
      runs[k] = PaperSnakeRun{specs[k].seed, std::nullopt, std::move(*kept)};
    } else {
      list.push_back(snake_seed_unit(specs[k]));
      index.push_back(k);
    }
  }
  std::string failure;
  std::size_t ended = 0;
  units.run(list, [&](std::size_t unit, UnitOutcome& outcome) {
    const std::size_t k = index[unit];
    const std::string name = std::string(k < static_cast<std::size_t>(spec.snake_seeds) ? "snake" : "random search") +
                             " seed " + std::to_string(specs[k].seed);
    if (!outcome.error.empty() && failure.empty()) failure = name + ": " + outcome.error;
    if (!outcome.error.empty() || outcome.interrupted) return;
    PaperSnakeRun run;
    run.seed = specs[k].seed;
    run.result = snake_study_from_unit(specs[k], outcome.result);
    run.json = run.result->to_json();
    if (callbacks.after_snake) callbacks.after_snake(folder_of(k), *run.result);
    runs[k] = std::move(run);
    tell(callbacks.line, "paper: experiment 2, " + name + " done (" + std::to_string(++ended) + "/" +
                             std::to_string(list.size()) + ")");
  });
  if (stop_requested()) throw Interrupted("stopped on request");
  if (!failure.empty()) throw EvaluationError(0, failure);
  for (std::size_t k = 0; k < runs.size(); ++k)
    (k < static_cast<std::size_t>(spec.snake_seeds) ? result.snake : result.snake_random)
        .push_back(std::move(*runs[k]));
}

}  // namespace

FitSpec PaperSpec::fit_spec() const {
  FitSpec s;
  s.experiment = fit;
  s.trials = static_cast<int>(fit_trials);
  s.first_seed = first_seed;
  s.threads = threads;
  return s;
}

std::vector<std::pair<std::string, FitSpec>> PaperSpec::fit_beside_specs() const {
  std::vector<std::pair<std::string, FitSpec>> specs;
  if (reading_name(fit.samples) != "strict") {
    FitSpec strict = fit_spec();
    strict.experiment.samples = fitting_reading("strict");
    strict.experiment.learner.max_epochs = std::min(strict.experiment.learner.max_epochs, kStrictBesideEpochs);
    specs.emplace_back("strict", std::move(strict));
  }
  if (fit.learner.optimizer != "random-search") {
    // The same evaluations per epoch as RBM-ES: one candidate per offspring.
    FitSpec random = fit_spec();
    random.experiment.learner.optimizer = "random-search";
    random.experiment.learner.optimizer_parameters = {
        {"batch", fit.learner.optimizer_parameters.value("offspring", RbmEsParameters{}.offspring)}};
    specs.emplace_back("random-search", std::move(random));
  }
  return specs;
}

SensitivitySpec PaperSpec::sensitivity_spec() const {
  SensitivitySpec s;
  s.experiment = fit;
  s.trials = static_cast<int>(sensitivity_trials);
  s.first_seed = first_seed;
  s.max_epochs = std::min(sensitivity_epochs, fit.learner.max_epochs);
  s.threads = threads;
  return s;
}

SnakeStudySpec PaperSpec::snake_spec(std::uint64_t seed) const {
  SnakeStudySpec s;
  s.experiment = snake.to_json();
  s.seed = seed;
  s.threads = threads;
  s.out = (fs::path(out) / seed_folder(kSnakeFolder, seed)).string();
  return s;
}

SnakeStudySpec PaperSpec::snake_random_search_spec(std::uint64_t seed) const {
  SnakeStudySpec s = snake_spec(seed);
  s.optimizer = "random-search";
  s.optimizer_parameters = nlohmann::json::object();
  s.out = (fs::path(out) / seed_folder(kSnakeRandomSearchFolder, seed)).string();
  return s;
}

void check_paper_spec(const PaperSpec& spec) {
  const auto count = [&](const char* key, std::int64_t n) {
    if (n < 1)
      throw ConfigError(name_of(spec, key).empty() ? key : name_of(spec, key), std::to_string(n), "must be >= 1");
  };
  count("fit_trials", spec.fit_trials);
  count("snake_trials", spec.snake_seeds);
  count("sensitivity_trials", spec.sensitivity_trials);
  count("sensitivity_epochs", static_cast<std::int64_t>(spec.sensitivity_epochs));
  check_fit_spec(spec.fit_spec());
  check_sensitivity_spec(spec.sensitivity_spec());
  // Each experiment's first task: its sub-controller's parameters and one gating coefficient.
  check_optimizer(spec, spec.fit.learner, RecurrentNetwork(spec.fit.network).parameter_count() + 1, "fitting");
  plan_snake_study(spec.snake_spec(spec.first_seed));
  check_optimizer(spec, spec.snake.learner, spec.snake.locomotion.prototype().parameter_count() + 1, "snake");
}

PaperResult paper_study(const PaperSpec& spec, const PaperCallbacks& callbacks, UnitExecutor* units) {
  check_paper_spec(spec);
  PaperResult result;
  result.spec = spec;
  result.spec.names = nullptr;  // may refer to the caller's settings, which the result can outlive
  const auto start = std::chrono::steady_clock::now();
  tell(callbacks.line, "paper: experiment 1 (fit), " + std::to_string(spec.fit_trials) + " trials per scenario");
  // A run of experiment 1 with the checkpoint's hooks: the main one, then each beside it.
  const auto run_fit = [&](const std::string& folder, FitSpec fit) {
    FitCallbacks fit_callbacks{callbacks.progress, callbacks.line, nullptr};
    if (callbacks.before_fit) callbacks.before_fit(folder, fit, fit_callbacks);
    FitResult done = fit_study(fit, fit_callbacks, units);
    if (callbacks.after_fit) callbacks.after_fit(folder, done);
    return done;
  };
  result.fit = run_fit("fit", spec.fit_spec());
  for (auto& [label, beside_spec] : spec.fit_beside_specs()) {
    tell(callbacks.line, "paper: experiment 1 again, " + label);
    const auto beside_start = std::chrono::steady_clock::now();
    PaperFitBeside beside{label, "fit-" + label, {}};
    beside.result = run_fit(beside.folder, beside_spec);
    beside.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - beside_start).count();
    result.fit_beside.push_back(std::move(beside));
  }
  tell(callbacks.line, "paper: the sensitivity table, " + std::to_string(spec.sensitivity_trials) + " trials per cell");
  SensitivitySpec sensitivity = spec.sensitivity_spec();
  SensitivityCallbacks sensitivity_callbacks{callbacks.progress, nullptr};
  if (callbacks.before_sensitivity) callbacks.before_sensitivity(sensitivity, sensitivity_callbacks);
  result.sensitivity = sensitivity_study(sensitivity, sensitivity_callbacks, units);
  const auto fit_end = std::chrono::steady_clock::now();
  const bool random_search = spec.snake.learner.optimizer != "random-search";
  if (units) run_snake_units(spec, random_search, callbacks, *units, result);
  if (!units) result.snake = run_snake_seeds(spec, kSnakeFolder, callbacks);
  if (!units && random_search) result.snake_random = run_snake_seeds(spec, kSnakeRandomSearchFolder, callbacks);
  const auto end = std::chrono::steady_clock::now();
  result.fit_seconds = std::chrono::duration<double>(fit_end - start).count();
  result.snake_seconds = std::chrono::duration<double>(end - fit_end).count();
  return result;
}

nlohmann::json PaperResult::settings_json() const {
  const LearnerSettings& learner = spec.fit.learner;
  return {{"full", spec.full},
          {"seed", spec.first_seed},
          {"threads", spec.threads},
          {"fit_trials", spec.fit_trials},
          {"reading", reading_name(spec.fit.samples).value_or("custom")},
          {"max_epochs", learner.max_epochs},
          {"threshold", learner.threshold ? double_to_json(*learner.threshold) : nlohmann::json("none")},
          {"snake_trials", spec.snake_seeds},
          {"episodes", spec.snake.learner.max_evaluations},
          {"optimizer", learner.optimizer},
          {"optimizer_params", learner.optimizer_parameters},
          {"out", spec.out},
          {"checkpoint", spec.checkpoint}};
}

nlohmann::json paper_sizes_json() {
  return {{"seed", "not given"},
          {"fit_trials", kPaperFitTrials},
          {"reading", "not given (how many samples the error sums over)"},
          {"max_epochs", kPaperMaxEpochs},
          {"threshold", 0.9},
          {"snake_trials", "1 (an example run)"},
          {"episodes", kPaperEpisodes},
          {"optimizer", "rbm-es"},
          {"optimizer_params", "the paper's RBM-ES (compctl's rbm-es defaults)"}};
}

nlohmann::json PaperResult::differences() const {
  nlohmann::json list = nlohmann::json::array();
  const auto add = [&](const char* setting, nlohmann::json this_run, nlohmann::json paper, const char* why) {
    list.push_back(
        {{"setting", setting}, {"this_run", std::move(this_run)}, {"paper", std::move(paper)}, {"why", why}});
  };
  const LearnerSettings& fit = spec.fit.learner;
  if (spec.fit_trials < kPaperFitTrials)
    add("fit_trials", spec.fit_trials, kPaperFitTrials,
        "fewer trials per scenario, so that the default run takes minutes on 2 cores; medians and quartiles are "
        "noisier");
  add("reading", reading_name(spec.fit.samples).value_or("custom"), "not given",
      "the paper does not say how many samples its error sums over; the answer decides whether its RBM-ES reaches "
      "the threshold (README, \"Experiment 1's reading\"); experiment 1 is shown under strict too");
  if (fit.max_epochs != static_cast<std::uint64_t>(kPaperMaxEpochs))
    add("max_epochs", fit.max_epochs, kPaperMaxEpochs,
        "a different epoch limit per task: a trial stopped by it counts as not reached");
  if (!fit.threshold || *fit.threshold != 0.9)
    add("threshold", fit.threshold ? double_to_json(*fit.threshold) : nlohmann::json("none"), 0.9,
        "a different error threshold (set through --fitting)");
  if (spec.snake_seeds < kFullSnakeSeeds)
    add("snake_trials", spec.snake_seeds, "1 example run (--full: 25)",
        "fewer snake seeds than --full, so that the default run takes minutes; the distribution over seeds is "
        "coarse");
  const std::uint64_t episodes = spec.snake.learner.max_evaluations;
  if (episodes != static_cast<std::uint64_t>(kPaperEpisodes))
    add("episodes", episodes, kPaperEpisodes, "a different training budget per style than the paper's 600 episodes");
  if (fit.optimizer != "rbm-es") add("optimizer", fit.optimizer, "rbm-es", "another optimiser than the paper's RBM-ES");
  if (fit.optimizer_parameters != nlohmann::json::object())
    add("optimizer_params", fit.optimizer_parameters, "RBM-ES with the paper's parameters",
        "optimiser parameters other than the defaults (the paper's, for rbm-es)");
  return list;
}

nlohmann::json PaperResult::to_json(const nlohmann::json& build, const std::string& command_line) const {
  nlohmann::json runs, folders = nlohmann::json::array();
  for (const auto& r : snake) {
    runs.push_back(r.json);
    folders.push_back(seed_folder(kSnakeFolder, r.seed));
  }
  const nlohmann::json fit_json = fit.to_json();
  nlohmann::json beside = nlohmann::json::array(), beside_seconds = nlohmann::json::object();
  for (const auto& b : fit_beside) {
    const nlohmann::json j = b.result.to_json();
    beside.push_back({{"label", b.label},
                      {"folder", b.folder},
                      {"experiment", j.at("experiment")},
                      {"summary", j.at("summary")},
                      {"table", fit_epochs_table(j)}});
    beside_seconds[b.label] = b.seconds;
  }
  nlohmann::json paper = {{"command", "paper"},
                          {"size", spec.full ? "full" : "reduced"},
                          {"settings", settings_json()},
                          {"paper_sizes", paper_sizes_json()},
                          {"seeds",
                           {{"fit", seed_range(spec.first_seed, spec.fit_trials)},
                            {"snake", seed_range(spec.first_seed, spec.snake_seeds)}}},
                          {"reduced", differences()},
                          {"fit",
                           {{"folder", "fit"},
                            {"experiment", fit_json.at("experiment")},
                            {"summary", fit_json.at("summary")},
                            {"table", fit_epochs_table(fit_json)}}},
                          {"fit_beside", beside},
                          {"sensitivity", sensitivity.to_json()},
                          {"snake",
                           {{"folder", "snake"},
                            {"experiment", snake.front().json.at("experiment")},
                            {"summary", snake_seeds_summary(runs.get<std::vector<nlohmann::json>>())},
                            {"runs", folders}}},
                          {"seconds",
                           {{"fit", fit_seconds},
                            {"fit_beside", beside_seconds},
                            {"sensitivity", sensitivity.seconds},
                            {"snake", snake_seconds},
                            {"total", fit_seconds + snake_seconds}}}};
  if (!snake_random.empty()) {
    std::vector<nlohmann::json> random_runs;
    nlohmann::json random_folders = nlohmann::json::array();
    for (const auto& r : snake_random) {
      random_runs.push_back(r.json);
      random_folders.push_back(seed_folder(kSnakeRandomSearchFolder, r.seed));
    }
    paper["snake_random_search"] = {{"folder", kSnakeRandomSearchFolder},
                                    {"experiment", snake_random.front().json.at("experiment")},
                                    {"summary", snake_seeds_summary(random_runs)},
                                    {"runs", random_folders}};
  }
  if (!build.is_null()) paper["build"] = build;
  if (!command_line.empty()) paper["command_line"] = command_line;
  return paper;
}

void write_paper_files(const std::string& dir, const PaperResult& result, const std::string& command_line) {
  prepare_output_folder(dir);
  write_fit_files((fs::path(dir) / "fit").string(), result.fit);
  for (const auto& b : result.fit_beside) write_fit_files((fs::path(dir) / b.folder).string(), b.result);
  const nlohmann::json paper = result.to_json(build_info(), command_line);
  // Each seed trained here (a seed kept from before an interruption has its files already), and the summary.
  const auto write_snake_seeds = [&](const std::string& folder, const std::vector<PaperSnakeRun>& seeds,
                                     const nlohmann::json& summary) {
    std::vector<nlohmann::json> runs;
    for (const auto& r : seeds) {
      const std::string seed_dir = (fs::path(dir) / seed_folder(folder, r.seed)).string();
      if (r.result) prepare_output_folder(seed_dir);
      if (r.result) write_snake_files(seed_dir, *r.result);
      runs.push_back(r.json);
    }
    const std::string snake_dir = (fs::path(dir) / folder).string();
    prepare_output_folder(snake_dir);
    write_output(snake_dir, "summary.json", summary.dump(1) + "\n");
    write_output(snake_dir, "summary.csv", snake_seeds_csv(runs));
    write_snake_rewards_figure(snake_dir, summary);
  };
  write_snake_seeds(kSnakeFolder, result.snake, paper.at("snake").at("summary"));
  if (!result.snake_random.empty())
    write_snake_seeds(kSnakeRandomSearchFolder, result.snake_random, paper.at("snake_random_search").at("summary"));
  write_output(dir, "paper.json", paper.dump(1) + "\n");
  nlohmann::json sensitivity = paper.at("sensitivity");
  sensitivity["settings"]["threads"] = result.sensitivity.spec.threads;
  sensitivity["seconds"] = result.sensitivity.seconds;
  sensitivity["build"] = paper.at("build");
  write_output(dir, "sensitivity.json", sensitivity.dump(1) + "\n");
  write_output(dir, "report.md", paper_report_markdown(paper, dir));
}

}  // namespace compctl
