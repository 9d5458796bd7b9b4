#pragma once
/// TaskFamily: a problem that may depend on the trial seed, for comparisons of optimisers, and what a comparison
/// measures on it. Plain and compositional families: docs/compositional.md.
#include <compctl/core/evaluator.hpp>
#include <compctl/core/search_space.hpp>
#include <compctl/core/task.hpp>
#include <cstdint>
#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

namespace compctl {

/// What a comparison reports of a family's runs.
enum class ProblemMeasure {
  fitness,  ///< the best fitness; success = reaching the target
  error,    ///< a fitting error (fitness); success = reaching the threshold, measured in epochs and evaluations
  reward,   ///< a reward (-fitness); success = reward >= a target in reward units, when one is given
};

/// "fitness", "error" or "reward".
const char* measure_name(ProblemMeasure measure);

/// Where the training of a basis is: sent after every generation of every basis task.
struct BasisProgress {
  std::uint64_t seed = 0;
  std::string task;         ///< "B2"
  std::size_t index = 0;    ///< of the basis task, 0-based
  std::size_t count = 0;    ///< basis tasks in all
  std::uint64_t epoch = 0;  ///< generation of the task, 1-based
  double loss = 0.0;        ///< best so far
};
/// Called from the thread that asked for the problem.
using BasisCallback = std::function<void(const BasisProgress&)>;

/// The problem of one seed.
struct SeededProblem {
  std::shared_ptr<const Task> task;
  /// Null for a family without a basis; else the trained controller's JSON (CompositionalController::from_json()
  /// reads it, so "fit:T4" with {"pretrained": that file} is the same problem) plus "basis": {"family", "seed",
  /// "tasks": the basis tasks' training results}.
  nlohmann::json basis;
};

/// The default budget of a family's comparisons, and why.
struct FamilyBudget {
  std::uint64_t evaluations = 0;
  std::string rule;  ///< "20000 epochs x 16 (the CMA-ES population for dimension 63)"
};

/// A problem for every trial seed: plain (the same task each time) or compositional (docs/compositional.md).
class TaskFamily {
 public:
  virtual ~TaskFamily() = default;
  /// The name it was made from ("fit:T4").
  virtual std::string name() const = 0;
  /// Every setting that decides its problems (for results files and checkpoint identities).
  virtual nlohmann::json describe() const = 0;
  /// The same for every seed.
  virtual SearchSpace search_space() const = 0;
  Eigen::Index dimension() const { return search_space().lower.size(); }
  virtual ProblemMeasure measure() const = 0;
  /// The fitness a run stops at and counts as a success by default: fit's error threshold, a plain task's known
  /// optimum + 1e-8; none for rewards.
  virtual std::optional<double> threshold() const = 0;
  /// The experiment's own budget, when it has one (the paper's).
  virtual std::optional<FamilyBudget> default_budget() const = 0;
  /// Whether problem() depends on the seed (it trains a basis).
  virtual bool seeded() const = 0;
  /// The problem of a seed: the same bits for the same seed, whatever the evaluator's thread count. Trains the
  /// basis with evaluator (slow: the comparison should keep the result). Throws what training throws.
  virtual SeededProblem problem(std::uint64_t seed, Evaluator& evaluator, const BasisCallback& progress = {}) const = 0;

  /// {"task": name, "settings": settings} of make_task_family(), which rebuilds an equal family from them (what
  /// another MPI rank needs to run a trial); null for a family built otherwise.
  const nlohmann::json& recipe() const { return recipe_; }

 private:
  friend std::unique_ptr<TaskFamily> make_task_family(const std::string&, const nlohmann::json&);
  nlohmann::json recipe_;
};

/// A registered task, the same for every seed.
class PlainTaskFamily final : public TaskFamily {
 public:
  /// measure: what a comparison reports (fit:<NAME> on a fixed basis: error; snake-table:<style>: reward);
  /// threshold: the default success threshold (none: the task's known optimum + 1e-8, if any); budget: the
  /// experiment's own.
  explicit PlainTaskFamily(std::unique_ptr<Task> task, ProblemMeasure measure = ProblemMeasure::fitness,
                           std::optional<double> threshold = std::nullopt,
                           std::optional<FamilyBudget> budget = std::nullopt)
      : task_(std::move(task)), measure_(measure), threshold_(threshold), budget_(std::move(budget)) {}
  std::string name() const override { return task_->name(); }
  nlohmann::json describe() const override { return task_->describe(); }
  SearchSpace search_space() const override { return task_->search_space(); }
  ProblemMeasure measure() const override { return measure_; }
  std::optional<double> threshold() const override;
  std::optional<FamilyBudget> default_budget() const override { return budget_; }
  bool seeded() const override { return false; }
  SeededProblem problem(std::uint64_t, Evaluator&, const BasisCallback& = {}) const override {
    return {task_, nullptr};
  }

 private:
  std::shared_ptr<const Task> task_;
  ProblemMeasure measure_;
  std::optional<double> threshold_;
  std::optional<FamilyBudget> budget_;
};

/// "fit:<NAME>" (unless settings hold "pretrained" or "basis": "none") and "snake:<style>" make compositional
/// families; any other name is a registered task, as make_task() builds it, the same for every seed (fit:<NAME>
/// measured by its error, threshold 0.9, and snake-table:<style> by its reward, each with its experiment's budget).
/// Throws ConfigError naming the field and value of a bad name or setting.
std::unique_ptr<TaskFamily> make_task_family(const std::string& name, const nlohmann::json& settings);
/// make_task_family() from a family's recipe(). Throws ConfigError for a null or malformed recipe.
std::unique_ptr<TaskFamily> task_family_from_recipe(const nlohmann::json& recipe);

/// Builds the family of a name with the kind's prefix ("fit:T4") from its settings (an object).
using TaskFamilyFactory =
    std::function<std::unique_ptr<TaskFamily>(const std::string& name, const nlohmann::json& settings)>;
/// A kind of family: the names "<prefix>:..." (built in: "fit", "snake", "snake-table").
struct TaskFamilyKind {
  std::string prefix;
  TaskFamilyFactory make;
};
/// Throws std::invalid_argument when the prefix is taken or empty, or the factory missing.
void register_task_family_kind(TaskFamilyKind kind);

/// A family name and what it is, for `compctl list`.
struct TaskFamilyInfo {
  std::string name;
  std::string summary;
};
/// The compositional families: fit:B1 .. fit:T4, fit:T2-cubed-argument, snake:straight, snake:left, snake:right.
std::vector<TaskFamilyInfo> task_family_infos();

}  // namespace compctl
