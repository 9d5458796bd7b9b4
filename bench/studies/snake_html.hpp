#pragma once
/// The browser replay of snake runs: one self-contained HTML page drawing the snake from above, frame by frame,
/// with its URL-fragment controls. Details (data, fragment, colour test): docs/snake.md.
#include <compctl/sims/snake_definition.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/experiments/snake_schedule.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace compctl {

/// One run of the page, with the name its selector shows.
struct SnakeReplayRun {
  std::string name;
  SnakeSteeredRun run;
};

/// The page's data: {"title", "segment_length", "segment_width", "runs": [{"name", "dt", "steps", "rows", "goal":
/// null or {"x", "y", "radius"}, "arrived", "switches": [{"t", "step", "to"}], "frames": [{"t", "head", "com",
/// "heading", "style", "blend", "weights", "segments": [[x, y, angle] ...]}]}]}, steps + 1 frames a run;
/// numbers rounded to 1e-5 (the page needs no more).
nlohmann::json snake_replay_json(const std::string& title, const std::vector<SnakeReplayRun>& runs,
                                 const CompositionalController& controller, const SnakeDefinition& snake);

/// The whole page for that data.
std::string snake_replay_html(const nlohmann::json& data);

/// Writes the page to path (atomically). Throws ConfigError naming the flag when it cannot be written.
void write_snake_html(const std::string& path, const std::string& flag, const std::string& title,
                      const std::vector<SnakeReplayRun>& runs, const CompositionalController& controller,
                      const SnakeDefinition& snake);

}  // namespace compctl
