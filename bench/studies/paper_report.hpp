#pragma once
/// The paper reproduction's results put together: experiment 1's table, the snake runs over seeds, and report.md,
/// which sets them beside the paper's claims and says, from the numbers alone, which claims this run reproduces.
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

namespace compctl {

/// Per scenario and function, from fit.json's trials: {"scenario", "function", "trials", "reached",
/// "epochs": {"median", "q1", "q3"}, "epochs_all", "reached_all" (per trial, in the order of seeds), "error_median"},
/// rows in the functions' order (basis, then targets), scratch before pretrained. Throws StateError or a JSON error on
/// a malformed fit.json.
nlohmann::json fit_epochs_table(const nlohmann::json& fit);

/// The snake runs (the snake.json of each seed, in the order of seeds) over seeds: {"seeds", "styles" (training
/// order), "per_style": {style: {"runs", "reward", "distance", "side", "heading_degrees", "episodes" (each
/// {"median", "q1", "q3", "min", "max", "all"}), "turn_reached", "reuses_every_earlier" (runs whose gating row
/// gives every earlier sub-controller a weight >= 0.05), "gating_weights_mean"}}, "left_turns",
/// "left_turns_with_s_positive", "right_turns", "right_turns_with_s_negative"}. Throws StateError or a JSON
/// error on a malformed snake.json, ConfigError when runs is empty.
nlohmann::json snake_seeds_summary(const std::vector<nlohmann::json>& runs);
/// One row per seed and style: seed,style,row,reward,distance,side,heading_degrees,episodes,turn_reached.
std::string snake_seeds_csv(const std::vector<nlohmann::json>& runs);

/// Writes rewards.dat, .gp and .png into dir: each style's reward, one point per seed (from snake_seeds_summary()).
void write_snake_rewards_figure(const std::string& dir, const nlohmann::json& summary);

/// report.md from paper.json's content; out is the results folder, where it looks for the figures it embeds
/// (a missing PNG is named as missing, never embedded).
std::string paper_report_markdown(const nlohmann::json& paper, const std::string& out);

}  // namespace compctl
