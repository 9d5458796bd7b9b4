// compctl paper: both experiments of the paper (bench/studies/paper.hpp): flags -> PaperSpec -> paper_study() ->
// files, with the checkpoint glue: the paper's checkpoint records the snake seeds done, experiment 1 keeps its
// checkpoint in DIR/fit and snake seed N in DIR/snake-seed-N (as compctl fit and snake would).
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/studies/output.hpp>
#include <compctl/studies/paper.hpp>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <set>

#include "checkpointing.hpp"
#include "commands.hpp"
#include "flags.hpp"
#include "progress.hpp"
#include "snake_checkpoint.hpp"

namespace compctl::cli {
namespace {

namespace fs = std::filesystem;

// An experiment's settings object with the shared flags laid over its learner: optimiser, parameters, budget.
nlohmann::json experiment_json(const Settings& settings, const std::string& key, const char* budget,
                               const char* budget_flag, std::int64_t paper_budget) {
  nlohmann::json experiment = settings.object(key);
  if (!experiment.contains("learner")) experiment["learner"] = nlohmann::json::object();
  nlohmann::json& learner = experiment["learner"];
  if (!learner.is_object()) throw ConfigError(settings.source(key), learner.dump(), "'learner' must be a JSON object");
  learner["optimizer"] = settings.text("optimizer", "rbm-es");
  if (settings.has("optimizer_params")) learner["optimizer_parameters"] = settings.object("optimizer_params");
  if (settings.has(budget_flag) || !learner.contains(budget))
    learner[budget] = settings.integer(budget_flag, paper_budget, 1, 100000000);
  return experiment;
}

PaperSpec paper_spec(const Settings& settings) {
  PaperSpec spec;
  if (settings.has("full") && !settings.values().at("full").is_boolean())
    throw ConfigError(settings.source("full"), settings.values().at("full").dump(), "must be true or false");
  spec.full = settings.has("full") && settings.values().at("full").get<bool>();
  const std::int64_t trials = settings.has("trials") ? settings.integer("trials", 1, 1, 100000) : 0;
  spec.fit_trials = settings.integer("fit_trials",
                                     trials      ? trials
                                     : spec.full ? kPaperFitTrials
                                                 : kReducedFitTrials,
                                     1, 100000);
  spec.snake_seeds = settings.integer("snake_trials",
                                      trials      ? trials
                                      : spec.full ? kFullSnakeSeeds
                                                  : kReducedSnakeSeeds,
                                      1, 100000);
  spec.first_seed = static_cast<std::uint64_t>(settings.integer("seed", 1, 0, INT64_MAX / 2));
  spec.threads = static_cast<int>(settings.integer("threads", 2, 1, 1024));
  spec.out = settings.text("out", "results/paper");
  if (spec.out.empty()) throw ConfigError(settings.source("out"), "''", "must name a folder");
  if (fs::exists(spec.out) && !fs::is_directory(spec.out))
    throw ConfigError(settings.source("out"), "'" + spec.out + "'", "is a file, not a folder");
  spec.fit =
      FittingExperiment::from_json(experiment_json(settings, "fitting", "max_epochs", "max_epochs", kPaperMaxEpochs));
  spec.snake =
      SnakeExperiment::from_json(experiment_json(settings, "snake", "max_evaluations", "episodes", kPaperEpisodes));
  spec.names = [&settings](const std::string& key) { return settings.has(key) ? settings.source(key) : ""; };
  check_paper_spec(spec);
  return spec;
}

// The checkpoint hooks of one paper run; the session of the part under way lives in part_.
class PaperCheckpointing {
 public:
  PaperCheckpointing(CheckpointSession& session, const PaperSpec& spec) : session_(session), spec_(spec) {
    const std::string fit_dir = part_dir("fit");
    if (session.active() && !session.resuming() && Checkpoint::exists(fit_dir))
      throw ConfigError("--checkpoint", "'" + session.folder() + "'",
                        fit_dir + " holds a checkpoint already: resume it, or choose another folder");
    session.begin({{"fit", spec.fit.to_json()},
                   {"fit_trials", spec.fit_trials},
                   {"snake", spec.snake.to_json()},
                   {"snake_trials", spec.snake_seeds},
                   {"first_seed", spec.first_seed}});
    if (session.resuming())
      session.checkpoint().restore([&](const nlohmann::json& state) {
        for (const auto& s : state.at("snake_done")) snake_done_.insert(s.get<std::uint64_t>());
      });
    else
      session.write({{"snake_done", nlohmann::json::array()}});
  }

  PaperCallbacks callbacks(Progress& progress) {
    PaperCallbacks c;
    c.progress = [&progress](const std::string& text) { progress.update(text); };
    c.line = [&progress](const std::string& text) { progress.line(text); };
    c.before_fit = [this](FitSpec& fit, FitCallbacks& hooks) {
      const nlohmann::json settings = {{"fitting", fit.experiment.to_json()},
                                       {"trials", fit.trials},
                                       {"seed", fit.first_seed},
                                       {"threads", fit.threads},
                                       {"out", (fs::path(spec_.out) / "fit").string()}};
      if (!open_part("fit", "fit", session_.checkpoint().every(), settings, {"out", "threads"})) return;
      part_->begin(fit.identity());
      if (part_->resuming())
        part_->checkpoint().restore([&](const nlohmann::json& state) { fit.resume = read_fit_checkpoint(fit, state); });
      fit.save_every = part_->checkpoint().every();
      hooks.checkpoint = [part = part_.get()](const std::string& state) { part->write_text(state); };
    };
    c.after_fit = [this](const FitResult&) { part_.reset(); };
    c.before_snake = [this, &progress](SnakeStudySpec& snake, SnakeStudyCallbacks& hooks) {
      std::optional<nlohmann::json> kept = kept_run(snake);
      if (kept) {
        progress.line("paper: snake seed " + std::to_string(snake.seed) + " done before, read from " + snake.out +
                      "/snake.json");
        return kept;
      }
      const std::string name = "snake-seed-" + std::to_string(snake.seed);
      const nlohmann::json settings = {
          {"snake", snake.experiment}, {"seed", snake.seed}, {"threads", snake.threads}, {"out", snake.out}};
      if (open_part(name, "snake", kSnakeCheckpointEvery, settings, {"out", "threads", "html"})) {
        snake_.emplace(*part_, spec_.snake, snake.seed);
        snake.resume = snake_->resumed();
        const SnakeStudyCallbacks saving = snake_->callbacks();
        hooks.save_every = saving.save_every;
        hooks.save = saving.save;
      }
      return kept;
    };
    c.after_snake = [this](const SnakeStudyResult& result) {
      if (!session_.active()) return;
      prepare_output_folder(result.out);
      write_snake_files(result.out, result);  // read back by a resume
      snake_.reset();
      part_.reset();
      snake_done_.insert(result.seed);
      session_.write({{"snake_done", snake_done_}});
    };
    return c;
  }

 private:
  std::string part_dir(const std::string& name) const { return (fs::path(session_.folder()) / name).string(); }

  // The part's own checkpoint session (compctl fit's or snake's, with these settings) in the paper's checkpoint
  // folder; false when inactive.
  bool open_part(const std::string& name, const std::string& command, std::uint64_t every,
                 const nlohmann::json& settings, std::set<std::string> free) {
    if (!session_.active()) return false;
    CheckpointFlags flags;
    flags.default_every = every;
    (session_.resuming() && Checkpoint::exists(part_dir(name)) ? flags.resume : flags.checkpoint) = part_dir(name);
    Settings given("");
    for (const auto& [key, value] : settings.items()) given.set_flag(key, value);
    part_ = std::make_unique<CheckpointSession>(flags, command, given, std::move(free));
    return true;
  }

  // The snake.json of a seed recorded as done, when it is still there and this run's.
  std::optional<nlohmann::json> kept_run(const SnakeStudySpec& snake) const {
    if (!snake_done_.count(snake.seed)) return std::nullopt;
    try {
      nlohmann::json saved = read_json_file((fs::path(snake.out) / "snake.json").string());
      if (saved.at("settings").at("seed") == snake.seed && saved.at("experiment") == spec_.snake.to_json())
        return saved;
    } catch (const std::exception&) {
    }
    return std::nullopt;
  }

  CheckpointSession& session_;
  const PaperSpec& spec_;
  std::set<std::uint64_t> snake_done_;
  std::unique_ptr<CheckpointSession> part_;
  std::optional<SnakeCheckpointing> snake_;
};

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
    PaperSpec spec = paper_spec(session.settings());
    if (session.active()) spec.checkpoint = session.folder();
    PaperCheckpointing checkpointing(session, spec);
    prepare_output_folder(spec.out);
    Progress progress(quiet);
    const PaperResult result = paper_study(spec, checkpointing.callbacks(progress));
    write_paper_files(spec.out, result, this_command_line());
    std::printf("%s", result.fit.summary_table().c_str());
    for (const auto& run : result.snake)
      if (run.result)
        std::printf("snake seed %llu:\n%s", static_cast<unsigned long long>(run.seed), run.result->table().c_str());
    std::printf(
        "paper: %.1f s in all (experiment 1 %.1f s, experiment 2 %.1f s)\nwritten %s/report.md, paper.json, "
        "fit/ and snake/\n",
        result.fit_seconds + result.snake_seconds, result.fit_seconds, result.snake_seconds, spec.out.c_str());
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
