#pragma once
/// The snake study (the paper's experiment 2): locomotion styles trained in sequence, and replays of a saved
/// controller (one style, a schedule, a goal); `compctl snake` is flags -> spec -> snake_study() or play_snake() ->
/// files.
#include <compctl/core/evaluator.hpp>
#include <compctl/studies/snake_html.hpp>
#include <compctl/tasks/experiments/snake_experiment.hpp>
#include <compctl/tasks/experiments/snake_schedule.hpp>
#include <compctl/tasks/experiments/snake_training.hpp>
#include <compctl/tasks/snake_locomotion.hpp>
#include <compctl/tasks/snake_locomotion_settings.hpp>
#include <cstdint>
#include <functional>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace compctl {

/// What an error message calls a setting, by its key in `compctl snake`'s settings (e.g. "styles" -> "--styles"; the
/// keys of experiment, controller and goal are "snake", "play" and "goto"); the key itself when empty.
using SnakeFieldNames = std::function<std::string(const std::string& key)>;

/// What a training asks for: SnakeExperiment's settings with the optional fields laid over.
struct SnakeStudySpec {
  nlohmann::json experiment = nlohmann::json::object();  ///< SnakeExperiment::from_json()'s object
  std::optional<std::string> optimizer;                  ///< learner.optimizer
  std::optional<nlohmann::json> optimizer_parameters;    ///< learner.optimizer_parameters
  std::optional<std::uint64_t> episodes;                 ///< learner.max_evaluations (episodes per style)
  std::vector<std::string> styles;                       ///< the training order; empty: the experiment's
  std::optional<std::string> reward_mode;                ///< paper or forward (episode.reward_mode)
  std::uint64_t seed = 1;
  int threads = 2;                           ///< episodes of a generation run on this many threads
  std::string out;                           ///< the results folder, recorded in snake.json
  bool replays = false;                      ///< also each style's kept episode with the poses a browser page draws
  std::optional<SnakeTrainingState> resume;  ///< go on from this checkpoint state (of the same experiment and seed)
  SnakeFieldNames names;                     ///< what error messages call the fields (empty: their keys)
};

/// What snake_study() tells as it goes; every member may be empty.
struct SnakeStudyCallbacks {
  std::function<void(const std::string&)> progress;     ///< a status line that the next one replaces
  std::function<void(const std::string&)> line;         ///< a line to keep
  std::uint64_t save_every = 0;                         ///< generations of the style under way between saves (0: none)
  std::function<void(const SnakeTrainingState&)> save;  ///< after every style (and every save_every generations)
};

/// The training's results.
struct SnakeStudyResult {
  SnakeExperiment experiment;
  nlohmann::json objective;  ///< SnakeLocomotion::describe()
  nlohmann::json evaluator;  ///< the evaluator's describe()
  std::uint64_t seed = 0;
  int threads = 0;
  std::string out;
  SnakeTrainingResult training;
  double seconds = 0;
  std::string page_title;               ///< with spec.replays: the page and its runs
  std::vector<SnakeReplayRun> replays;  ///< each style's kept episode again, with poses

  /// snake.json (without "build").
  nlohmann::json to_json() const;
  /// summary.txt: one row per style (reward, distance, side, heading, episodes, gating row).
  std::string table() const;
  /// controller.json: the controller with its snake_locomotion settings.
  nlohmann::json controller_json() const;
};

/// Resolves and checks spec (bad style, reward mode, threads, settings: ConfigError) without running.
SnakeExperiment plan_snake_study(const SnakeStudySpec& spec);
/// Trains the styles in order, each generation's episodes on evaluator (null: OpenMpEvaluator(spec.threads)): the
/// same bits for the same spec, whatever the evaluator, thread or rank count, or resume point.
SnakeStudyResult snake_study(const SnakeStudySpec& spec, const SnakeStudyCallbacks& callbacks = {},
                             Evaluator* evaluator = nullptr);
/// spec as a unit of work ("kind": "snake-seed", without names and replays) that a rank trains whole.
nlohmann::json snake_seed_unit(const SnakeStudySpec& spec);
/// Trains a snake-seed unit: {"state": its final SnakeTrainingState, "seconds": its training's}.
nlohmann::json run_snake_seed_unit(const nlohmann::json& unit);
/// snake_study(spec)'s result from its unit's result, the same bits: the episodes replayed from the final state
/// (as a resume does), seconds the unit's training's.
SnakeStudyResult snake_study_from_unit(SnakeStudySpec spec, const nlohmann::json& unit_result);
/// Writes dir/snake.json (with "build"), controller.json, summary.txt and the figures.
void write_snake_files(const std::string& dir, const SnakeStudyResult& result);

/// Writes the browser replay of result.replays (spec.replays) to path; ConfigError naming field when it cannot.
void write_snake_page(const std::string& path, const std::string& field, const SnakeStudyResult& result);

/// What a replay of a saved controller asks for: exactly one of style, schedule and goal.
struct SnakePlaySpec {
  std::string controller;                           ///< the controller file
  nlohmann::json snake = nlohmann::json::object();  ///< laid over the file's snake_locomotion settings
  std::optional<std::string> reward_mode;
  std::optional<std::string> style;     ///< replay this row for one episode
  std::optional<std::string> schedule;  ///< STYLE:SECONDS,... one episode switching rows
  std::optional<std::string> goal;      ///< X,Y in metres: steer towards it by the bearing rule
  std::optional<double> blend;          ///< schedule, goal: seconds of the move between rows (default 0)
  std::optional<double> goal_radius, time_limit, turn_on, turn_off, max_turn, escape_time;  ///< goal; degrees
  std::optional<std::int64_t> decide_every;                                                 ///< goal
  bool replays = false;   ///< also the run with the poses a browser page draws
  SnakeFieldNames names;  ///< what error messages call the fields (empty: their keys)
};

/// A replay's results.
struct SnakePlayResult {
  std::string stem;  ///< play, schedule or goal: the files' name
  std::string controller_file;
  bool stored = false;  ///< the file held its snake_locomotion settings (else the defaults were used)
  CompositionalController controller;
  SnakeLocomotionSettings settings;
  nlohmann::json report;  ///< <stem>.json (without "build")
  std::string figure_title;
  std::optional<SnakeEpisodeResult> episode;  ///< style replays
  std::optional<SnakeSteeredRun> run;         ///< schedules and goals
  std::string text;                           ///< the lines a program prints
  std::string page_title;                     ///< with spec.replays: the page and its runs
  std::vector<SnakeReplayRun> replays;

  nlohmann::json to_json() const { return report; }
};

/// Checks spec (ConfigError naming the field), reads the controller (ConfigError, StateError naming the file) and
/// replays it.
SnakePlayResult play_snake(const SnakePlaySpec& spec);
/// Writes dir/<stem>.json (with "build") and the figure <stem>.dat, .gp, .png.
void write_snake_play_files(const std::string& dir, const SnakePlayResult& result);
/// Writes the browser replay of result.replays (spec.replays) to path; ConfigError naming field when it cannot.
void write_snake_page(const std::string& path, const std::string& field, const SnakePlayResult& result);

}  // namespace compctl
