// compctl paper: both experiments of the paper in one run (compctl fit, then compctl snake over several seeds, both
// in-process), at a reduced default size or the paper's (--full), into one results folder with report.md.
#include <chrono>
#include <compctl/core/checkpoint.hpp>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/search_space.hpp>
#include <compctl/optimizers/registry.hpp>
#include <compctl/tasks/fitting_experiment.hpp>
#include <compctl/tasks/fitting_trials.hpp>
#include <compctl/tasks/snake_experiment.hpp>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <memory>
#include <optional>
#include <set>

#include <compctl/studies/output.hpp>
#include <compctl/studies/paper_report.hpp>
#include "checkpointing.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "progress.hpp"
#include "snake_checkpoint.hpp"

namespace compctl::cli {
namespace {

namespace fs = std::filesystem;

// The paper's sizes (section IV: 25 trials, 20000 epochs; section V: 600 episodes per style; it shows one snake
// run, --full runs 25 seeds so that the report shows a distribution).
constexpr std::int64_t kPaperFitTrials = 25;
constexpr std::int64_t kPaperMaxEpochs = 20000;
constexpr std::int64_t kPaperEpisodes = 600;
constexpr std::int64_t kFullSnakeSeeds = 25;
// The reduced default: fewer trials and snake seeds, at the paper's epoch limit and episode budget; a few
// minutes on 2 cores (measured: README, "Reproducing the paper").
constexpr std::int64_t kReducedFitTrials = 5;
constexpr std::int64_t kReducedSnakeSeeds = 3;

// The genotype sizes of each experiment's first task with the default networks (56 weights + 1 gating
// coefficient; 16 table entries + 1), to build the optimiser once while validating.
constexpr Eigen::Index kFitDimension = 57;
constexpr Eigen::Index kSnakeDimension = 17;

// The command line as typed (Linux: /proc/self/cmdline), each argument quoted where the shell would need it.
std::string command_line() {
  std::ifstream in("/proc/self/cmdline", std::ios::binary);
  std::string all((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (all.empty()) return "compctl paper (command line not available)";
  std::string line;
  std::size_t start = 0;
  while (start < all.size()) {
    std::size_t end = all.find('\0', start);
    if (end == std::string::npos) end = all.size();
    const std::string arg = all.substr(start, end - start);
    const bool plain = !arg.empty() && arg.find_first_not_of(
                                           "abcdefghijklmnopqrstuvwxyzABCDEFGHIJKLMNOPQRSTUVWXYZ"
                                           "0123456789-_./=:,+@%") == std::string::npos;
    if (!line.empty()) line += ' ';
    if (plain) {
      line += arg;
    } else {
      line += '\'';
      for (char c : arg) line += c == '\'' ? std::string("'\\''") : std::string(1, c);
      line += '\'';
    }
    start = end + 1;
  }
  return line;
}

// The "learner" object of an experiment's JSON (created when absent); ConfigError naming the flag otherwise.
nlohmann::json& learner_of(nlohmann::json& experiment, const Settings& settings, const std::string& key) {
  if (!experiment.contains("learner")) experiment["learner"] = nlohmann::json::object();
  if (!experiment["learner"].is_object())
    throw ConfigError(settings.source(key), experiment["learner"].dump(), "'learner' must be a JSON object");
  return experiment["learner"];
}

// Builds the experiment's optimiser once, so that a bad name or parameter stops the command before anything
// is written, with the flag named.
void check_optimizer(const Settings& settings, const LearnerSettings& learner, Eigen::Index dimension,
                     const std::string& experiment_key) {
  try {
    make_optimizer(learner.optimizer, SearchSpace::unbounded(dimension, -0.5, 0.5), learner.optimizer_parameters, 1);
  } catch (const ConfigError& e) {
    const std::string flag = e.field() == "optimizer"           ? settings.source("optimizer")
                             : settings.has("optimizer_params") ? settings.source("optimizer_params")
                                                                : settings.source(experiment_key);
    // The name is the flag's own value: say why once, without the registry's field.
    std::string why = e.what();
    const std::string prefix = "'" + e.field() + "' = " + e.value() + ": ";
    if (e.field() == "optimizer" && why.rfind(prefix, 0) == 0) why = why.substr(prefix.size());
    throw ConfigError(flag, e.value(), why);
  }
}

// Everything the command runs with, resolved and validated.
struct Plan {
  bool full = false;
  std::uint64_t seed = 1;
  int threads = 2;
  std::int64_t fit_trials = 0;
  std::int64_t snake_trials = 0;
  std::string out;
  nlohmann::json fitting;  // the fit experiment as compctl fit's --fitting
  nlohmann::json snake;    // the snake experiment as compctl snake's --snake
  FittingExperiment fit_experiment;
  SnakeExperiment snake_experiment;
};

Plan resolve(const Settings& settings) {
  Plan plan;
  if (settings.has("full")) {
    const nlohmann::json& v = settings.values().at("full");
    if (!v.is_boolean()) throw ConfigError(settings.source("full"), v.dump(), "must be true or false");
    plan.full = v.get<bool>();
  }
  const std::optional<std::int64_t> trials =
      settings.has("trials") ? std::optional<std::int64_t>(settings.integer("trials", 1, 1, 100000)) : std::nullopt;
  plan.fit_trials =
      settings.integer("fit_trials", trials.value_or(plan.full ? kPaperFitTrials : kReducedFitTrials), 1, 100000);
  plan.snake_trials =
      settings.integer("snake_trials", trials.value_or(plan.full ? kFullSnakeSeeds : kReducedSnakeSeeds), 1, 100000);
  plan.seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX / 2));
  plan.threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
  plan.out = settings.text("out", "results/paper");
  if (plan.out.empty()) throw ConfigError(settings.source("out"), "''", "must name a folder");
  if (fs::exists(plan.out) && !fs::is_directory(plan.out))
    throw ConfigError(settings.source("out"), "'" + plan.out + "'", "is a file, not a folder");
  const std::string optimizer = settings.text("optimizer", "rbm-es");
  std::optional<nlohmann::json> parameters;
  if (settings.has("optimizer_params")) parameters = settings.object("optimizer_params");

  // Experiment 1: the paper's settings, the --fitting object, then the flags (as compctl fit lays them).
  plan.fitting = settings.object("fitting");
  nlohmann::json& fit_learner = learner_of(plan.fitting, settings, "fitting");
  fit_learner["optimizer"] = optimizer;
  if (parameters) fit_learner["optimizer_parameters"] = *parameters;
  if (settings.has("max_epochs") || !fit_learner.contains("max_epochs"))
    fit_learner["max_epochs"] = settings.integer("max_epochs", kPaperMaxEpochs, 1, 100000000);
  plan.fit_experiment = FittingExperiment::from_json(plan.fitting);
  check_optimizer(settings, plan.fit_experiment.learner, kFitDimension, "fitting");

  // Experiment 2: the snake defaults, the --snake object, then the flags (as compctl snake lays them).
  plan.snake = settings.object("snake");
  nlohmann::json& snake_learner = learner_of(plan.snake, settings, "snake");
  snake_learner["optimizer"] = optimizer;
  if (parameters) snake_learner["optimizer_parameters"] = *parameters;
  if (settings.has("episodes") || !snake_learner.contains("max_evaluations"))
    snake_learner["max_evaluations"] = settings.integer("episodes", kPaperEpisodes, 1, 100000000);
  plan.snake_experiment = SnakeExperiment::from_json(plan.snake);
  check_optimizer(settings, plan.snake_experiment.learner, kSnakeDimension, "snake");
  return plan;
}

// What this run changes relative to the paper, and why.
nlohmann::json differences(const Plan& plan) {
  nlohmann::json list = nlohmann::json::array();
  const LearnerSettings& fit = plan.fit_experiment.learner;
  if (plan.fit_trials < kPaperFitTrials)
    list.push_back({{"setting", "fit_trials"},
                    {"this_run", plan.fit_trials},
                    {"paper", kPaperFitTrials},
                    {"why",
                     "fewer trials per scenario, so that the default run takes minutes on 2 cores; medians and "
                     "quartiles are noisier"}});
  if (fit.max_epochs != static_cast<std::uint64_t>(kPaperMaxEpochs))
    list.push_back({{"setting", "max_epochs"},
                    {"this_run", fit.max_epochs},
                    {"paper", kPaperMaxEpochs},
                    {"why", "a different epoch limit per task: a trial stopped by it counts as not reached"}});
  if (!fit.threshold || *fit.threshold != 0.9)
    list.push_back({{"setting", "threshold"},
                    {"this_run", fit.threshold ? double_to_json(*fit.threshold) : nlohmann::json("none")},
                    {"paper", 0.9},
                    {"why", "a different error threshold (set through --fitting)"}});
  if (plan.snake_trials < kFullSnakeSeeds)
    list.push_back({{"setting", "snake_trials"},
                    {"this_run", plan.snake_trials},
                    {"paper", "1 example run (--full: 25)"},
                    {"why",
                     "fewer snake seeds than --full, so that the default run takes minutes; the distribution over "
                     "seeds is coarse"}});
  const std::uint64_t episodes = plan.snake_experiment.learner.max_evaluations;
  if (episodes != static_cast<std::uint64_t>(kPaperEpisodes))
    list.push_back({{"setting", "episodes"},
                    {"this_run", episodes},
                    {"paper", kPaperEpisodes},
                    {"why", "a different training budget per style than the paper's 600 episodes"}});
  if (fit.optimizer != "rbm-es")
    list.push_back({{"setting", "optimizer"},
                    {"this_run", fit.optimizer},
                    {"paper", "rbm-es"},
                    {"why", "another optimiser than the paper's RBM-ES"}});
  if (fit.optimizer_parameters != nlohmann::json::object())
    list.push_back({{"setting", "optimizer_params"},
                    {"this_run", fit.optimizer_parameters},
                    {"paper", "RBM-ES with the paper's parameters"},
                    {"why", "optimiser parameters other than the defaults (the paper's, for rbm-es)"}});
  return list;
}

// Experiment 1, as `compctl fit --fitting ... --trials N --seed S --threads T --out DIR/fit`, its checkpoint in
// the paper's checkpoint folder's fit/; returns fit.json.
nlohmann::json run_experiment1(const Plan& plan, CheckpointSession& session, bool quiet) {
  Settings fit_settings("");
  fit_settings.set_flag("fitting", plan.fitting);
  fit_settings.set_flag("trials", plan.fit_trials);
  fit_settings.set_flag("seed", plan.seed);
  fit_settings.set_flag("threads", plan.threads);
  fit_settings.set_flag("out", (fs::path(plan.out) / "fit").string());
  CheckpointFlags fit_flags;
  if (session.active()) {
    const std::string dir = (fs::path(session.folder()) / "fit").string();
    fit_flags.default_every = session.checkpoint().every();
    (session.resuming() && Checkpoint::exists(dir) ? fit_flags.resume : fit_flags.checkpoint) = dir;
  }
  return run_fit(fit_settings, fit_flags, quiet);
}

// The snake.json written for seed before an interruption, when it is there and this run's; nullopt otherwise.
std::optional<nlohmann::json> snake_run_done_before(const std::string& dir, std::uint64_t seed,
                                                    const nlohmann::json& identity) {
  try {
    nlohmann::json saved = read_json_file((fs::path(dir) / "snake.json").string());
    if (saved.at("settings").at("seed") == seed && saved.at("experiment") == identity) return saved;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

// Experiment 2, one `compctl snake --snake ... --seed S+i --threads T --out DIR/snake/seed-(S+i)` per seed; each
// finished seed is recorded in the paper's checkpoint (snake_done: the seeds recorded before a resume). Returns each
// seed's snake.json; folders gets their paths.
std::vector<nlohmann::json> run_experiment2(const Plan& plan, CheckpointSession& session,
                                            std::set<std::uint64_t> snake_done, Progress& progress, bool quiet,
                                            nlohmann::json& folders) {
  std::vector<nlohmann::json> runs;
  const nlohmann::json identity = plan.snake_experiment.to_json();
  for (std::int64_t i = 0; i < plan.snake_trials; ++i) {
    const std::uint64_t seed = plan.seed + static_cast<std::uint64_t>(i);
    const std::string folder = "snake/seed-" + std::to_string(seed);
    const std::string dir = (fs::path(plan.out) / folder).string();
    folders.push_back(folder);
    // Written before the interruption; run again when it is not there (another --out) or not this run's.
    if (snake_done.count(seed))
      if (auto saved = snake_run_done_before(dir, seed, identity)) {
        progress.line("paper: snake seed " + std::to_string(seed) + " done before, read from " + dir + "/snake.json");
        runs.push_back(std::move(*saved));
        continue;
      }
    Settings snake_settings("");
    snake_settings.set_flag("snake", plan.snake);
    snake_settings.set_flag("seed", seed);
    snake_settings.set_flag("threads", plan.threads);
    snake_settings.set_flag("out", dir);
    CheckpointFlags snake_flags;
    if (session.active()) {
      const std::string ck = (fs::path(session.folder()) / ("snake-seed-" + std::to_string(seed))).string();
      snake_flags.default_every = kSnakeCheckpointEvery;
      (session.resuming() && Checkpoint::exists(ck) ? snake_flags.resume : snake_flags.checkpoint) = ck;
    }
    progress.line("paper: experiment 2 (snake), seed " + std::to_string(seed) + " (" + std::to_string(i + 1) + "/" +
                  std::to_string(plan.snake_trials) + ")");
    runs.push_back(run_snake(snake_settings, snake_flags, quiet));
    snake_done.insert(seed);
    session.write({{"snake_done", snake_done}});
  }
  return runs;
}

// The settings of this run and the paper's, side by side (paper.json's "settings" and "paper_sizes").
nlohmann::json settings_json(const Plan& plan, CheckpointSession& session) {
  const LearnerSettings& learner = plan.fit_experiment.learner;
  return {{"full", plan.full},
          {"seed", plan.seed},
          {"threads", plan.threads},
          {"fit_trials", plan.fit_trials},
          {"max_epochs", learner.max_epochs},
          {"threshold", learner.threshold ? double_to_json(*learner.threshold) : nlohmann::json("none")},
          {"snake_trials", plan.snake_trials},
          {"episodes", plan.snake_experiment.learner.max_evaluations},
          {"optimizer", learner.optimizer},
          {"optimizer_params", learner.optimizer_parameters},
          {"out", plan.out},
          {"checkpoint", session.active() ? session.folder() : std::string("none")}};
}

nlohmann::json paper_sizes_json() {
  return {{"seed", "not given"},
          {"fit_trials", kPaperFitTrials},
          {"max_epochs", kPaperMaxEpochs},
          {"threshold", 0.9},
          {"snake_trials", "1 (an example run)"},
          {"episodes", kPaperEpisodes},
          {"optimizer", "rbm-es"},
          {"optimizer_params", "the paper's RBM-ES (compctl's rbm-es defaults)"}};
}

std::string seed_range(std::uint64_t first, std::int64_t count) {
  return std::to_string(first) + " .. " + std::to_string(first + static_cast<std::uint64_t>(count) - 1);
}

// Starts or resumes the paper's checkpoint; returns the snake seeds recorded as done (the fit part keeps its own
// checkpoint in the checkpoint folder's fit/).
std::set<std::uint64_t> begin_checkpoint(CheckpointSession& session, const Plan& plan) {
  const std::string fit_checkpoint_dir = session.active() ? (fs::path(session.folder()) / "fit").string() : "";
  if (session.active() && !session.resuming() && Checkpoint::exists(fit_checkpoint_dir))
    throw ConfigError("--checkpoint", "'" + session.folder() + "'",
                      fit_checkpoint_dir + " holds a checkpoint already: resume it, or choose another folder");
  session.begin({{"fit", plan.fit_experiment.to_json()},
                 {"fit_trials", plan.fit_trials},
                 {"snake", plan.snake_experiment.to_json()},
                 {"snake_trials", plan.snake_trials},
                 {"first_seed", plan.seed}});
  std::set<std::uint64_t> snake_done;
  if (session.resuming())
    session.checkpoint().restore([&](const nlohmann::json& state) {
      for (const auto& s : state.at("snake_done")) snake_done.insert(s.get<std::uint64_t>());
    });
  else
    session.write({{"snake_done", nlohmann::json::array()}});
  return snake_done;
}

struct PaperCommand {
  Flags flags;
  CheckpointFlags checkpoint;
  bool quiet = false;
  bool full = false;

  void run() const {
    Settings given = flags.settings();
    if (full) given.set_flag("full", true);
    // Both experiments give the same bits on any thread count, and the results go where --out says.
    CheckpointSession session(checkpoint, "paper", given, {"out", "threads"});
    const Plan plan = resolve(session.settings());
    const std::set<std::uint64_t> snake_done = begin_checkpoint(session, plan);
    prepare_output_folder(plan.out);
    prepare_output_folder((fs::path(plan.out) / "snake").string());
    Progress progress(quiet);
    const auto start = std::chrono::steady_clock::now();
    progress.line("paper: experiment 1 (fit), " + std::to_string(plan.fit_trials) + " trials per scenario");
    const nlohmann::json fit = run_experiment1(plan, session, quiet);
    const auto fit_end = std::chrono::steady_clock::now();
    nlohmann::json folders = nlohmann::json::array();
    const std::vector<nlohmann::json> runs = run_experiment2(plan, session, snake_done, progress, quiet, folders);
    const nlohmann::json snake_summary = snake_seeds_summary(runs);
    const std::string snake_dir = (fs::path(plan.out) / "snake").string();
    write_output(snake_dir, "summary.json", snake_summary.dump(1) + "\n");
    write_output(snake_dir, "summary.csv", snake_seeds_csv(runs));
    write_snake_rewards_figure(snake_dir, snake_summary);
    const auto end = std::chrono::steady_clock::now();

    auto seconds = [](auto from, auto to) { return std::chrono::duration<double>(to - from).count(); };
    const nlohmann::json paper = {
        {"command", "paper"},
        {"command_line", command_line()},
        {"build", build_info()},
        {"size", plan.full ? "full" : "reduced"},
        {"settings", settings_json(plan, session)},
        {"paper_sizes", paper_sizes_json()},
        {"seeds",
         {{"fit", seed_range(plan.seed, plan.fit_trials)}, {"snake", seed_range(plan.seed, plan.snake_trials)}}},
        {"reduced", differences(plan)},
        {"fit",
         {{"folder", "fit"},
          {"experiment", fit.at("experiment")},
          {"summary", fit.at("summary")},
          {"table", fit_epochs_table(fit)}}},
        {"snake",
         {{"folder", "snake"},
          {"experiment", runs.front().at("experiment")},
          {"summary", snake_summary},
          {"runs", folders}}},
        {"seconds",
         {{"fit", seconds(start, fit_end)}, {"snake", seconds(fit_end, end)}, {"total", seconds(start, end)}}}};
    write_output(plan.out, "paper.json", paper.dump(1) + "\n");
    write_output(plan.out, "report.md", paper_report_markdown(paper, plan.out));
    std::printf(
        "paper: %.1f s in all (experiment 1 %.1f s, experiment 2 %.1f s)\nwritten %s/report.md, paper.json, "
        "fit/ and snake/\n",
        paper["seconds"]["total"].get<double>(), paper["seconds"]["fit"].get<double>(),
        paper["seconds"]["snake"].get<double>(), plan.out.c_str());
    if (session.active()) std::printf("checkpoint %s\n", session.describe().c_str());
  }
};

}  // namespace

void add_paper_command(CLI::App& app) {
  auto state = std::make_shared<PaperCommand>();
  CLI::App* command = app.add_subcommand(
      "paper",
      "both experiments of the paper (fit, then snake over several seeds) into one folder with report.md; "
      "a reduced size by default, --full for the paper's");
  command->add_flag(
      "--full", state->full,
      "the paper's sizes: " + std::to_string(kPaperFitTrials) + " fit trials per scenario, " +
          std::to_string(kFullSnakeSeeds) + " snake seeds (default: " + std::to_string(kReducedFitTrials) + " and " +
          std::to_string(kReducedSnakeSeeds) + "); both sizes train " + std::to_string(kPaperMaxEpochs) +
          " epochs per target and " + std::to_string(kPaperEpisodes) + " episodes per style, as in the paper");
  Flags& f = state->flags;
  f.also_known("full");  // --full, a boolean flag of its own
  f.add(*command, "out", FlagType::text, "results folder (default results/paper)");
  f.add(*command, "seed", FlagType::integer, "first seed (default 1): fit trial i and snake run i use seed + i - 1");
  f.add(*command, "threads", FlagType::integer,
        "threads (default 2): fit trials in parallel, snake episodes of a generation");
  f.add(*command, "trials", FlagType::integer,
        "fit trials per scenario and snake seeds, both (overridden by the two below)");
  f.add(*command, "fit-trials", FlagType::integer, "fit trials per scenario");
  f.add(*command, "snake-trials", FlagType::integer, "snake training runs (seeds)");
  f.add(*command, "max-epochs", FlagType::integer, "fit: epoch limit per task");
  f.add(*command, "episodes", FlagType::integer, "snake: episodes per style");
  f.add(*command, "optimizer", FlagType::text, "optimiser of both experiments (default rbm-es, the paper's)");
  f.add(*command, "optimizer-params", FlagType::json, "the optimiser's parameters as a JSON object");
  f.add(*command, "fitting", FlagType::json, "experiment 1's settings as a JSON object, as compctl fit --fitting");
  f.add(*command, "snake", FlagType::json, "experiment 2's settings as a JSON object, as compctl snake --snake");
  add_config_flag(*command, f);
  add_checkpoint_flags(*command, state->checkpoint, 1000,
                       "epochs of each fit trial's task under way (DIR/fit is the fit's checkpoint)");
  command->add_flag("--quiet", state->quiet, "no progress lines");
  command->callback([state] { state->run(); });
}

}  // namespace compctl::cli
