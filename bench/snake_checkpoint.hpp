#pragma once
/// compctl snake's checkpoints: the training state, written during and after every style (the flags and session:
/// bench/checkpointing.hpp). Usage: docs/checkpoints.md.
#include <compctl/studies/snake.hpp>
#include <compctl/tasks/experiments/snake_experiment.hpp>
#include <compctl/tasks/experiments/snake_training.hpp>
#include <cstdint>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "checkpointing.hpp"
#include "settings.hpp"

namespace compctl::cli {

/// The --checkpoint-every default for compctl snake, in generations of the style under way.
inline constexpr std::uint64_t kSnakeCheckpointEvery = 10;

/// Throws ConfigError naming --checkpoint, --resume or --checkpoint-every when one is given: --play trains nothing.
void reject_checkpoint_flags_for_play(const CheckpointFlags& flags);

/// The session of compctl snake: the settings that may change on resume are out, threads and html. Throws as
/// CheckpointSession's constructor does.
CheckpointSession snake_checkpoint_session(const CheckpointFlags& flags, const Settings& given);

/// The resolved settings that decide the results: {"experiment": experiment.to_json(), "seed"}.
nlohmann::json snake_checkpoint_identity(const SnakeExperiment& experiment, std::uint64_t seed);

/// The checkpointing of one training.
class SnakeCheckpointing {
 public:
  /// Calls session.begin(snake_checkpoint_identity(experiment, seed)) and, on resume, reads the checkpoint's
  /// state. Throws ConfigError naming the setting that differs from the checkpoint's, or naming the file when its
  /// state is malformed or not of this training (SnakeTrainingState::check()). A finished training's checkpoint
  /// is written again at once, with this resume's settings. The session must outlive this.
  SnakeCheckpointing(CheckpointSession& session, const SnakeExperiment& experiment, std::uint64_t seed);

  /// snake_study()'s checkpoint hooks: when the session is active, a save into the checkpoint every N generations
  /// and after every style; none otherwise.
  SnakeStudyCallbacks callbacks() const;
  /// "checkpoint DIR/checkpoint.json\n" when active, and on resume "resumed with N finished styles and G
  /// generations of STYLE under way\n"; "" when inactive.
  std::string summary() const;

  /// The state read from the checkpoint (resume only).
  const std::optional<SnakeTrainingState>& resumed() const { return resumed_; }

 private:
  CheckpointSession* session_;
  std::optional<SnakeTrainingState> resumed_;
  std::vector<std::string> styles_;
};

}  // namespace compctl::cli
