#include "snake_checkpoint.hpp"

#include <compctl/core/error.hpp>

namespace compctl::cli {

void reject_checkpoint_flags_for_play(const CheckpointFlags& flags) {
  const char* why = "is for training; --play replays without training and has nothing to checkpoint";
  if (!flags.checkpoint.empty()) throw ConfigError("--checkpoint", "'" + flags.checkpoint + "'", why);
  if (!flags.resume.empty()) throw ConfigError("--resume", "'" + flags.resume + "'", why);
  if (flags.every_option && flags.every_option->count() > 0)
    throw ConfigError("--checkpoint-every", std::to_string(flags.every), why);
}

CheckpointSession snake_checkpoint_session(const CheckpointFlags& flags, const Settings& given) {
  // Episodes give the same bits on any evaluator and thread count; the folders and the page do not touch the results.
  return CheckpointSession(flags, "snake", given, {"out", "threads", "evaluator", "html"});
}

nlohmann::json snake_checkpoint_identity(const SnakeExperiment& experiment, std::uint64_t seed) {
  return {{"experiment", experiment.to_json()}, {"seed", std::to_string(seed)}};
}

SnakeCheckpointing::SnakeCheckpointing(CheckpointSession& session, const SnakeExperiment& experiment,
                                       std::uint64_t seed)
    : session_(&session) {
  for (SnakeStyle s : experiment.locomotion.styles) styles_.push_back(to_string(s));
  session.begin(snake_checkpoint_identity(experiment, seed));
  if (!session.resuming()) return;
  session.checkpoint().restore([&](const nlohmann::json& state) {
    SnakeTrainingState training = SnakeTrainingState::from_json(state.at("training"));
    training.check(experiment, seed);
    resumed_ = std::move(training);
  });
  // A finished training writes nothing more: write it again now, so that it records this resume's settings (--out).
  if (resumed_->finished) session.write(nlohmann::json{{"training", resumed_->to_json()}});
}

SnakeStudyCallbacks SnakeCheckpointing::callbacks() const {
  SnakeStudyCallbacks callbacks;
  if (!session_->active()) return callbacks;
  callbacks.save_every = session_->checkpoint().every();
  CheckpointSession* session = session_;
  callbacks.save = [session](const SnakeTrainingState& state) {
    session->write(nlohmann::json{{"training", state.to_json()}});
  };
  return callbacks;
}

std::string SnakeCheckpointing::summary() const {
  if (!session_->active()) return "";
  std::string s = "checkpoint " + session_->describe() + "\n";
  if (resumed_) {
    const std::size_t n = resumed_->done.size();
    s += "resumed with " + std::to_string(n) + " finished styles";
    if (resumed_->current) {
      s += " and " + std::to_string(resumed_->current->run.generations) + " generations of ";
      s += n < styles_.size() ? styles_[n] : std::string("?");
      s += " under way";
    }
    s += "\n";
  }
  return s;
}

}  // namespace compctl::cli
