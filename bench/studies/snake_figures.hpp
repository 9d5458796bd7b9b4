#pragma once
/// The figures of the snake experiment, as the paper draws them: the head trajectories of the styles on one
/// plot (Fig. 8, equal axis scale, start marked), the gating table as grouped bars per task (Fig. 9), and the
/// learning curves (best reward against episodes, per style); and the figure of one replayed episode.
#include <compctl/tasks/experiments/snake_schedule.hpp>
#include <compctl/tasks/experiments/snake_training.hpp>
#include <string>

namespace compctl {

/// Writes fig8_trajectories, fig9_gating and learning_curves (.dat, .gp and .png) into out.
void write_snake_figures(const std::string& out, const SnakeTrainingResult& result);

/// Writes play.dat, play.gp and play.png into out: the head and centre-of-mass trajectories of one episode.
void write_play_figure(const std::string& out, const std::string& title, const SnakeEpisodeResult& episode);

/// Writes <stem>.dat, .gp and .png into out: a steered run's head and centre-of-mass trajectories, each
/// switch marked and labelled with the new style, the start and end marked, and the goal (circle of its
/// radius) for goal runs.
void write_steered_figure(const std::string& out, const std::string& stem, const std::string& title,
                          const SnakeSteeredRun& run);

}  // namespace compctl
