#include "paper_checkpoint.hpp"

#include <algorithm>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/studies/output.hpp>
#include <filesystem>

namespace compctl::cli {

namespace fs = std::filesystem;

PaperCheckpointing::PaperCheckpointing(CheckpointSession& session, const PaperSpec& spec)
    : session_(session), spec_(spec) {
  const std::string fit_dir = part_dir("fit");
  if (session.active() && !session.resuming() && Checkpoint::exists(fit_dir))
    throw ConfigError("--checkpoint", "'" + session.folder() + "'",
                      fit_dir + " holds a checkpoint already: resume it, or choose another folder");
  session.begin({{"fit", spec.fit.to_json()},
                 {"fit_trials", spec.fit_trials},
                 {"snake", spec.snake.to_json()},
                 {"snake_trials", spec.snake_seeds},
                 {"sensitivity_trials", spec.sensitivity_trials},
                 {"sensitivity_epochs", spec.sensitivity_epochs},
                 {"first_seed", spec.first_seed}});
  if (session.resuming())
    session.checkpoint().restore([&](const nlohmann::json& state) {
      for (const auto& s : state.at("snake_done")) snake_done_.insert(s.get<std::uint64_t>());
      sensitivity_ = state.value("sensitivity", nlohmann::json());
    });
  else
    write_state();
}

PaperCallbacks PaperCheckpointing::callbacks(Progress& progress) {
  PaperCallbacks c;
  c.progress = [&progress](const std::string& text) { progress.update(text); };
  c.line = [&progress](const std::string& text) { progress.line(text); };
  c.before_fit = [this](FitSpec& fit, FitCallbacks& hooks) { before_fit(fit, hooks); };
  c.after_fit = [this](const FitResult&) { part_.reset(); };
  c.before_sensitivity = [this, &progress](SensitivitySpec& table, SensitivityCallbacks& hooks) {
    before_sensitivity(table, hooks, progress);
  };
  c.before_snake = [this, &progress](SnakeStudySpec& snake, SnakeStudyCallbacks& hooks) {
    return before_snake(snake, hooks, progress);
  };
  c.after_snake = [this](const SnakeStudyResult& result) { after_snake(result); };
  c.kept_snake = [this, &progress](const SnakeStudySpec& snake) {
    std::optional<nlohmann::json> kept = kept_run(snake);
    if (kept)
      progress.line("paper: snake seed " + std::to_string(snake.seed) + " done before, read from " + snake.out +
                    "/snake.json");
    return kept;
  };
  return c;
}

void PaperCheckpointing::before_fit(FitSpec& fit, FitCallbacks& hooks) {
  const nlohmann::json settings = {{"fitting", fit.experiment.to_json()},
                                   {"trials", fit.trials},
                                   {"seed", fit.first_seed},
                                   {"threads", fit.threads},
                                   {"out", (fs::path(spec_.out) / "fit").string()}};
  if (!open_part("fit", "fit", session_.active() ? session_.checkpoint().every() : 0, settings, {"out", "threads"}))
    return;
  part_->begin(fit.identity());
  if (part_->resuming())
    part_->checkpoint().restore([&](const nlohmann::json& state) { fit.resume = read_fit_checkpoint(fit, state); });
  fit.save_every = part_->checkpoint().every();
  hooks.checkpoint = [part = part_.get()](const std::string& state) { part->write_text(state); };
}

// The table's units finished before an interruption are taken from the checkpoint; each unit that ends is recorded.
void PaperCheckpointing::before_sensitivity(SensitivitySpec& table, SensitivityCallbacks& hooks, Progress& progress) {
  if (!session_.active()) return;
  if (!sensitivity_.is_null())
    session_.checkpoint().restore(
        [&](const nlohmann::json&) { table.resume = read_sensitivity_checkpoint(table, sensitivity_); });
  const auto kept =
      std::count_if(table.resume.begin(), table.resume.end(), [](const auto& u) { return u.has_value(); });
  if (kept > 0)
    progress.line("paper: sensitivity table, " + std::to_string(kept) + " of " + std::to_string(table.unit_count()) +
                  " trials done before, read from " + session_.describe());
  hooks.checkpoint = [this](const nlohmann::json& state) {
    sensitivity_ = state;
    write_state();
  };
}

void PaperCheckpointing::write_state() { session_.write({{"snake_done", snake_done_}, {"sensitivity", sensitivity_}}); }

std::optional<nlohmann::json> PaperCheckpointing::before_snake(SnakeStudySpec& snake, SnakeStudyCallbacks& hooks,
                                                               Progress& progress) {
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
}

void PaperCheckpointing::after_snake(const SnakeStudyResult& result) {
  if (!session_.active()) return;
  prepare_output_folder(result.out);
  write_snake_files(result.out, result);  // now, so that a resume after an interruption reads it back
  snake_.reset();
  part_.reset();
  snake_done_.insert(result.seed);
  write_state();
}

std::string PaperCheckpointing::part_dir(const std::string& name) const {
  return (fs::path(session_.folder()) / name).string();
}

// The part's own checkpoint session (compctl fit's or snake's, with these settings) in the paper's checkpoint
// folder; false when inactive.
bool PaperCheckpointing::open_part(const std::string& name, const std::string& command, std::uint64_t every,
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
std::optional<nlohmann::json> PaperCheckpointing::kept_run(const SnakeStudySpec& snake) const {
  if (!snake_done_.count(snake.seed)) return std::nullopt;
  try {
    nlohmann::json saved = read_json_file((fs::path(snake.out) / "snake.json").string());
    if (saved.at("settings").at("seed") == snake.seed && saved.at("experiment") == spec_.snake.to_json()) return saved;
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

}  // namespace compctl::cli
