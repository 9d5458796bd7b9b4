#pragma once
/// SnakeTableTask: one CPG table (one snake sub-controller, without gating) trained for one locomotion style;
/// genes decoded by decode_cpg_table, fitness = -reward. Registered as "snake-table:straight", "...:left", "...:right".
#include <memory>
#include <string>
#include <vector>

#include <compctl/core/task.hpp>
#include <compctl/sims/snake_definition.hpp>

#include <compctl/tasks/controllers/cpg.hpp>
#include <compctl/tasks/controllers/cpg_table.hpp>
#include "registry.hpp"
#include "snake_episode.hpp"

namespace compctl {

/// Everything a SnakeTableTask runs with; the defaults are the paper's snake (docs/snake.md).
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

/// The task itself: 2 n genes for n joints (16 for 9 segments), amplitudes first.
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
