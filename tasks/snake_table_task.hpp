#pragma once
/// SnakeTableTask: one CPG table (one sub-controller of the paper's snake, without gating) trained for one
/// locomotion style. The genotype is 2 n genes for n joints (16 for the 9-segment snake), amplitudes first,
/// decoded by decode_cpg_table; the fitness is minus the episode's reward. Registered as
/// "snake-table:straight", "snake-table:left" and "snake-table:right".
#include <memory>
#include <string>
#include <vector>

#include <compctl/core/task.hpp>
#include <compctl/sims/snake_definition.hpp>

#include "cpg.hpp"
#include "cpg_table.hpp"
#include "registry.hpp"
#include "snake_episode.hpp"

namespace compctl {

/// Everything a SnakeTableTask runs with; snake.md's defaults.
struct SnakeTableSettings {
  SnakeDefinition snake;
  CpgSettings cpg;
  SnakeEpisodeSettings episode;
  CpgTableRange table;
  double init_lower = -2.0;  ///< initial region of every gene (the genes are unbounded)
  double init_upper = 2.0;

  /// Validates every part; throws ConfigError naming the field ("snake.segment_mass", "init_lower").
  void validate() const;
};

/// The task itself; see the file comment.
class SnakeTableTask final : public Task {
 public:
  /// Throws ConfigError for invalid settings.
  explicit SnakeTableTask(SnakeStyle style, SnakeTableSettings settings = {});

  /// "snake-table:<style>".
  std::string name() const override;
  SearchSpace search_space() const override;
  /// -reward of the episode. Throws std::invalid_argument for a genotype of the wrong size or a NaN gene.
  double evaluate(const Genotype& x, const EvalContext& context) const override;
  /// An episode is a pure function of the genotype and the (immutable) settings.
  ThreadSafety thread_safety() const override { return ThreadSafety::constant; }
  std::unique_ptr<Task> clone() const override { return std::make_unique<SnakeTableTask>(*this); }
  /// {"name", "snake": {...}, "cpg": {...}, "episode": {...}, "table": {...}, "init_lower", "init_upper"}.
  nlohmann::json describe() const override;

  /// The whole episode of a genotype (trajectories included when settings().episode asks for them), for
  /// reports and plots. Throws as evaluate().
  SnakeEpisodeResult episode(const Genotype& x) const;
  /// The table a genotype decodes to. Throws as evaluate().
  CpgTable table(const Genotype& x) const;

  /// The style it was built for.
  SnakeStyle style() const { return style_; }
  /// Its settings, validated.
  const SnakeTableSettings& settings() const { return settings_; }

 private:
  SnakeStyle style_;
  SnakeTableSettings settings_;
};

/// The three registry entries.
std::vector<TaskInfo> snake_table_task_infos();

}  // namespace compctl
