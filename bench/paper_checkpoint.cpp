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
      for (const auto& s : state.at("snake_done")) snake_done_[kSnakeFolder].insert(s.get<std::uint64_t>());
      // Absent from a checkpoint written before random search's seeds were checkpointed: none done.
      for (const auto& s : state.value("snake_random_search_done", nlohmann::json::array()))
        snake_done_[kSnakeRandomSearchFolder].insert(s.get<std::uint64_t>());
      sensitivity_ = state.value("sensitivity", nlohmann::json());
    });
  else
    write_state();
}

PaperCallbacks PaperCheckpointing::callbacks(Progress& progress) {
  PaperCallbacks c;
  c.progress = [&progress](const std::string& text) { progress.update(text); };
  c.line = [&progress](const std::string& text) { progress.line(text); };
  c.before_fit = [this, &progress](const std::string& folder, FitSpec& fit, FitCallbacks& hooks) {
    before_fit(folder, fit, hooks, progress);
  };
  c.after_fit = [this](const std::string&, const FitResult&) { part_.reset(); };
  c.before_sensitivity = [this, &progress](SensitivitySpec& table, SensitivityCallbacks& hooks) {
    before_sensitivity(table, hooks, progress);
  };
  c.before_snake = [this, &progress](const std::string& folder, SnakeStudySpec& snake, SnakeStudyCallbacks& hooks) {
    return before_snake(folder, snake, hooks, progress);
  };
  c.after_snake = [this](const std::string& folder, const SnakeStudyResult& result) { after_snake(folder, result); };
  c.kept_snake = [this, &progress](const std::string& folder, const SnakeStudySpec& snake) {
    return kept_run(folder, snake, progress);
  };
  return c;
}

// A run of experiment 1 (the main one in DIR/fit, each beside it in DIR/<its folder>) resumes its trials from its
// own checkpoint; the finished ones are taken, not run again.
void PaperCheckpointing::before_fit(const std::string& folder, FitSpec& fit, FitCallbacks& hooks, Progress& progress) {
  const nlohmann::json settings = {{"fitting", fit.experiment.to_json()},
                                   {"trials", fit.trials},
                                   {"seed", fit.first_seed},
                                   {"threads", fit.threads},
                                   {"out", (fs::path(spec_.out) / folder).string()}};
  if (!open_part(folder, "fit", session_.active() ? session_.checkpoint().every() : 0, settings, {"out", "threads"}))
    return;
  part_->begin(fit.identity());
  if (part_->resuming())
    part_->checkpoint().restore([&](const nlohmann::json& state) { fit.resume = read_fit_checkpoint(fit, state); });
  std::size_t finished = 0;
  for (const auto& [scenario, states] : fit.resume)
    for (const auto& state : states) finished += state && state->finished ? 1 : 0;
  if (finished > 0)
    progress.line("paper: " + folder + ", " + std::to_string(finished) + " of " +
                  std::to_string(fit.scenarios.size() * static_cast<std::size_t>(fit.trials)) +
                  " trials done before, read from " + part_->describe());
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

void PaperCheckpointing::write_state() {
  session_.write({{"snake_done", snake_done_[kSnakeFolder]},
                  {"snake_random_search_done", snake_done_[kSnakeRandomSearchFolder]},
                  {"sensitivity", sensitivity_}});
}

std::optional<nlohmann::json> PaperCheckpointing::before_snake(const std::string& folder, SnakeStudySpec& snake,
                                                               SnakeStudyCallbacks& hooks, Progress& progress) {
  std::optional<nlohmann::json> kept = kept_run(folder, snake, progress);
  if (kept) return kept;
  // The training under way, in the checkpoint folder as compctl snake would keep it (compctl snake's settings: the
  // optimiser of random search's seeds is in its experiment).
  const std::string name = folder + "-seed-" + std::to_string(snake.seed);
  const SnakeExperiment experiment = plan_snake_study(snake);
  const nlohmann::json settings = {
      {"snake", experiment.to_json()}, {"seed", snake.seed}, {"threads", snake.threads}, {"out", snake.out}};
  if (open_part(name, "snake", kSnakeCheckpointEvery, settings, {"out", "threads", "html"})) {
    snake_.emplace(*part_, experiment, snake.seed);
    snake.resume = snake_->resumed();
    const SnakeStudyCallbacks saving = snake_->callbacks();
    hooks.save_every = saving.save_every;
    hooks.save = saving.save;
  }
  return kept;
}

void PaperCheckpointing::after_snake(const std::string& folder, const SnakeStudyResult& result) {
  if (!session_.active()) return;
  prepare_output_folder(result.out);
  write_snake_files(result.out, result);  // now, so that a resume after an interruption reads it back
  snake_.reset();
  part_.reset();
  snake_done_[folder].insert(result.seed);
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

// The snake.json of a seed recorded as done, when it is still there and this run's (its experiment as resolved:
// random search's names its optimiser); said on a line.
std::optional<nlohmann::json> PaperCheckpointing::kept_run(const std::string& folder, const SnakeStudySpec& snake,
                                                           Progress& progress) const {
  const auto done = snake_done_.find(folder);
  if (done == snake_done_.end() || !done->second.count(snake.seed)) return std::nullopt;
  const std::string file = (fs::path(snake.out) / "snake.json").string();
  try {
    nlohmann::json saved = read_json_file(file);
    if (saved.at("settings").at("seed") == snake.seed && saved.at("experiment") == plan_snake_study(snake).to_json()) {
      progress.line("paper: " + folder + " seed " + std::to_string(snake.seed) + " done before, read from " + file);
      return saved;
    }
  } catch (const std::exception&) {
  }
  return std::nullopt;
}

}  // namespace compctl::cli
