#pragma once
/// The browser replay of snake runs: one self-contained HTML page (no network, no external scripts) that
/// draws the snake from above on a canvas, frame by frame, with the head and centre-of-mass trails, the goal
/// if any, the style and gating weights in use, play/pause, speed and a time slider, and a selector when the
/// page holds several runs (a training's three styles). The runs are inlined as JSON in
/// <script type="application/json" id="episode-data">; the page reads `#t=SECONDS`, `&run=INDEX` and `&pause`
/// from its URL fragment (to open at a given moment, e.g. for screenshots). Segments are drawn in pure
/// #d62728 and nothing else is, so that a test can find the snake by its colour.
#include <compctl/sims/snake_definition.hpp>
#include <compctl/tasks/compositional_controller.hpp>
#include <compctl/tasks/snake_schedule.hpp>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace compctl::cli {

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

}  // namespace compctl::cli
