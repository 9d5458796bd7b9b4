#include "checkpointing.hpp"

#include <compctl/core/error.hpp>
#include <compctl/core/hash.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/state_log.hpp>
#include <filesystem>
#include <fstream>

namespace compctl::cli {

void add_checkpoint_flags(CLI::App& command, CheckpointFlags& flags, std::uint64_t default_every,
                          const std::string& unit) {
  flags.default_every = default_every;
  flags.checkpoint_option =
      command.add_option("--checkpoint", flags.checkpoint,
                         "write the whole state to DIR/checkpoint.json every N " + unit +
                             " and after each completed unit; refuses a DIR that holds a checkpoint already");
  flags.resume_option =
      command.add_option("--resume", flags.resume,
                         "go on from DIR/checkpoint.json with its settings (and write further checkpoints there); "
                         "the results equal an uninterrupted run's");
  flags.every_option =
      command.add_option("--checkpoint-every", flags.every,
                         "checkpoint interval in " + unit + " (default " + std::to_string(default_every) + ")");
}

CheckpointSession::CheckpointSession(const CheckpointFlags& flags, std::string command, const Settings& given,
                                     std::set<std::string> free)
    : command_(std::move(command)), given_(given), settings_(given), free_(std::move(free)) {
  const bool every_given = flags.every_option && flags.every_option->count() > 0;
  // CLI11 reads "-1" into an unsigned as 2^64 - 1; the text given tells.
  if (every_given && (flags.every == 0 || flags.every_option->results().front().find('-') != std::string::npos))
    throw ConfigError("--checkpoint-every", flags.every_option->results().front(), "must be at least 1");
  for (const CLI::Option* folder : {flags.checkpoint_option, flags.resume_option})
    if (folder && folder->count() > 0 && folder->results().front().empty())
      throw ConfigError(folder->get_name(), "''", "must name a folder");
  if (flags.checkpoint.empty() && flags.resume.empty()) {
    if (every_given)
      throw ConfigError("--checkpoint-every", std::to_string(flags.every), "needs --checkpoint DIR or --resume DIR");
    return;
  }
  if (!flags.checkpoint.empty() && !flags.resume.empty()) {
    std::error_code ea, eb;
    if (std::filesystem::weakly_canonical(flags.checkpoint, ea) != std::filesystem::weakly_canonical(flags.resume, eb))
      throw ConfigError("--checkpoint", "'" + flags.checkpoint + "'",
                        "differs from --resume '" + flags.resume + "': a resumed run checkpoints where it was");
  }
  every_ = every_given ? flags.every : flags.default_every;
  if (flags.resume.empty()) {
    dir_ = flags.checkpoint;
    if (Checkpoint::exists(dir_)) Checkpoint::start(dir_, command_, {}, {}, every_);  // throws: never overwrite
    return;
  }
  dir_ = flags.resume;
  resuming_ = true;
  checkpoint_ = Checkpoint::open(dir_, command_);
  if (every_given) checkpoint_->set_every(every_);
  Settings merged("");
  for (const auto& [key, value] : checkpoint_->settings().items()) merged.set_flag(key, value);
  for (const auto& [key, value] : given.values().items()) {
    const nlohmann::json& saved = checkpoint_->settings();
    if (!free_.count(key) && (!saved.contains(key) || saved[key] != value)) changed_.push_back(key);
    merged.set_flag(key, value);
  }
  settings_ = merged;
}

void CheckpointSession::begin(const nlohmann::json& identity) {
  if (dir_.empty()) return;
  if (!resuming_) {
    checkpoint_ = Checkpoint::start(dir_, command_, settings_.values(), identity, every_);
    return;
  }
  const std::optional<JsonDifference> d = first_difference(checkpoint_->identity(), identity);
  if (d && !d->missing_a && !changed_.empty()) {  // a checkpoint of an older compctl: check_identity() says so
    // Name the setting the user gave, which is what made the resolved settings differ.
    const std::string& key = changed_.front();
    const nlohmann::json& saved = checkpoint_->settings();
    throw ConfigError(given_.source(key), given_.values().at(key).dump(),
                      "differs from the checkpoint's (" + (saved.contains(key) ? saved[key].dump() : "not set") +
                          "; resolved '" + d->path + "' " + d->a.dump() + " vs " + d->b.dump() + ") in " +
                          checkpoint_->file() + ": resume with the same settings, or start again in another folder");
  }
  checkpoint_->check_identity(identity);
  checkpoint_->set_settings(settings_.values());
  checkpoint_->remove_stale_temporaries();
}

void CheckpointSession::write(const nlohmann::json& state) {
  if (checkpoint_) checkpoint_->write(state);
}

void CheckpointSession::write_text(const std::string& state_text) {
  if (checkpoint_) checkpoint_->write_text(state_text);
}

std::string CheckpointSession::describe() const { return checkpoint_ ? checkpoint_->file() : std::string(); }

AppendLog::AppendLog(const std::string& dir, const std::string& file_name)
    : path_((std::filesystem::path(dir) / file_name).string()), hash_(kFnv1aStart) {}

std::string AppendLog::checksum() const { return "fnv1a64:" + hash_text(hash_); }

std::vector<std::string> AppendLog::restore(std::size_t n, const std::string& checksum) {
  std::vector<std::string> lines;
  std::ifstream in(path_, std::ios::binary);
  std::string line, kept;
  std::uint64_t hash = kFnv1aStart;
  // Complete lines only: a line a killed process left without its newline does not count.
  while (lines.size() < n && std::getline(in, line) && !in.eof()) {
    line += '\n';
    hash = fnv1a(line, hash);
    kept += line;
    line.pop_back();
    lines.push_back(std::move(line));
  }
  if (lines.size() < n)
    throw ConfigError("checkpoint", "'" + path_ + "'",
                      "holds " + std::to_string(lines.size()) + " complete lines; the checkpoint counts " +
                          std::to_string(n) + " (the file was left as it is)");
  hash_ = hash;
  if (this->checksum() != checksum)
    throw ConfigError("checkpoint", "'" + path_ + "'",
                      "is damaged: its first " + std::to_string(n) + " lines have checksum " + this->checksum() +
                          ", the checkpoint's field 'checksum' says " + checksum + " (the file was left as it is)");
  in.close();
  write_file_atomically(path_, kept);
  written_ = n;
  started_ = true;
  return lines;
}

void AppendLog::append(std::size_t count, const std::function<std::string(std::size_t)>& line) {
  if (started_ && count <= written_) return;
  std::ofstream out(path_, std::ios::binary | (started_ ? std::ios::app : std::ios::trunc));
  if (!out) throw std::runtime_error("cannot write '" + path_ + "'");
  std::string text;
  for (std::size_t i = started_ ? written_ : 0; i < count; ++i) text += line(i) + "\n";
  out << text;
  out.flush();
  if (!out) throw std::runtime_error("writing '" + path_ + "' failed");
  hash_ = fnv1a(text, started_ ? hash_ : kFnv1aStart);
  written_ = count;
  started_ = true;
}

nlohmann::json run_state_json(const RunResult& so_far, const Optimizer& optimizer) {
  nlohmann::json run = so_far.to_json();
  // A run stopped on request is a run under way: its resume goes on.
  if (so_far.stop_reason == StopReason::interrupted) {
    run["stop_reason"] = stop_name(StopReason::none);
    run["stop_message"] = stop_message(StopReason::none);
  }
  return {{"optimizer", optimizer.save_state()}, {"run", run}};
}

RunResult restore_run_state(const nlohmann::json& state, Optimizer& optimizer) {
  optimizer.load_state(state.at("optimizer"));
  RunResult run = RunResult::from_json(state.at("run"));
  // A run under way has no stop reason yet, a finished one has: "finished" written mid-run would skip the rest.
  if (state.contains("finished")) {
    if (!state["finished"].is_boolean()) throw StateError("'finished' must be true or false");
    if (state["finished"].get<bool>() != (run.stop_reason != StopReason::none))
      throw StateError(std::string("'finished' = ") + (state["finished"].get<bool>() ? "true" : "false") +
                       " contradicts run.stop_reason = " + std::string(stop_name(run.stop_reason)));
  }
  return run;
}

RunCheckpoint::RunCheckpoint(CheckpointSession& session) : session_(session) {
  if (session.active()) history_.emplace(session.folder(), "history.jsonl");
}

std::optional<RunResult> RunCheckpoint::restore(Optimizer& optimizer, RunOptions& options) {
  std::optional<RunResult> finished;
  if (!session_.active()) return finished;
  auto* log = dynamic_cast<StateLog*>(&optimizer);
  if (log) {
    replay_.emplace(session_.folder(), "replay.jsonl");
    log->keep_log_outside({});
  }
  if (!session_.resuming()) return finished;
  session_.checkpoint().restore([&](const nlohmann::json& state) {
    if (log) {
      const nlohmann::json& replay = state.at("replay");
      log->keep_log_outside(replay_->restore(count_from_json(replay.at("length"), "replay.length"),
                                             replay.at("checksum").get<std::string>()));
    }
    RunResult so_far = restore_run_state(state, optimizer);
    const nlohmann::json& history = state.at("history");
    for (const std::string& line : history_->restore(count_from_json(history.at("length"), "history.length"),
                                                     history.at("checksum").get<std::string>()))
      so_far.history.push_back(GenerationRecord::from_json(nlohmann::json::parse(line)));
    if (state.at("finished").get<bool>())
      finished = std::move(so_far);
    else
      options.resume = std::move(so_far);
  });
  return finished;
}

void RunCheckpoint::save(const RunResult& so_far, const Optimizer& optimizer, bool done) {
  const bool stopping = so_far.stop_reason == StopReason::interrupted;
  if (!session_.active() || (!done && !stopping && !session_.due(so_far.generations))) return;
  history_->append(so_far.history.size(), [&](std::size_t i) { return so_far.history[i].to_json().dump(); });
  // Every field but the history (in the log), which a whole copy at every write would make quadratic. All
  // fields are listed: one added to RunResult and missed here is a -Wmissing-field-initializers error.
  const RunResult head{so_far.best,       so_far.evaluations, so_far.generations, so_far.evaluations_to_target,
                       so_far.non_finite, so_far.stop_reason, so_far.seconds,     {}};
  nlohmann::json state = run_state_json(head, optimizer);
  state["history"] = {{"length", history_->written()}, {"checksum", history_->checksum()}};
  if (const auto* log = dynamic_cast<const StateLog*>(&optimizer); log && replay_) {
    replay_->append(log->log_length(), [&](std::size_t i) { return log->log_entry(i); });
    state["replay"] = {{"length", replay_->written()}, {"checksum", replay_->checksum()}};
  }
  state["finished"] = done;
  session_.write(state);
}

}  // namespace compctl::cli
