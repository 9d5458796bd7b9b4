#pragma once
/// CompositionalController: the paper's controller, sub-controllers mixed by a softmax gating row per task
/// (eqs. 1 and 3), so that later tasks never change earlier ones. Design: docs/compositional.md.
#include <cstddef>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "sub_controller.hpp"

namespace compctl {

/// dst[i] = dst[i] + w * src[i] for i in [0, n): the one mixing kernel, shared by every code path that mixes
/// sub-controller outputs.
void accumulate_weighted(double w, const double* src, double* dst, Eigen::Index n);

/// The stable softmax of eq. (3): w = softmax(tau g). w must have g's size. NaN in g gives NaN weights.
void gating_softmax(const Eigen::Ref<const Eigen::VectorXd>& g, double tau, Eigen::Ref<Eigen::VectorXd> w);

class CompositionalController {
 public:
  /// An empty controller. Throws ConfigError ("tau") unless tau is finite and >= 0.
  explicit CompositionalController(double tau = 4.0);
  CompositionalController(const CompositionalController& other);
  CompositionalController& operator=(const CompositionalController& other);
  CompositionalController(CompositionalController&&) noexcept = default;
  CompositionalController& operator=(CompositionalController&&) noexcept = default;

  double tau() const { return tau_; }
  /// Number of tasks, which is also the number of sub-controllers and of gating rows.
  std::size_t task_count() const { return subs_.size(); }
  /// The sub-controllers' input and output sizes (0 while the controller is empty).
  Eigen::Index input_size() const;
  Eigen::Index output_size() const;

  /// Appends task k = task_count(): its own sub-controller (its parameters as held) and its gating
  /// coefficients g_0..g_k. Returns k. Throws ConfigError when sub is null, its input or output size differs
  /// from the earlier sub-controllers', or gating does not have k + 1 entries.
  std::size_t add_task(std::unique_ptr<SubController> sub, Eigen::VectorXd gating, std::string name = "");

  /// Sub-controller s (the one trained for task s). Throws ConfigError ("sub_controller") when out of range.
  const SubController& sub_controller(std::size_t s) const;
  SubController& sub_controller(std::size_t s);
  /// The task's name as given to add_task ("B1"); may be empty.
  const std::string& task_name(std::size_t k) const;
  /// Row k of the gating coefficients: k + 1 values g_0..g_k. Throws ConfigError ("task") when out of range.
  const Eigen::VectorXd& gating_coefficients(std::size_t k) const;
  /// Throws ConfigError when k is out of range or g does not have k + 1 entries.
  void set_gating_coefficients(std::size_t k, const Eigen::VectorXd& g);
  /// Row k of the gating table: task_count() weights, zero after k.
  Eigen::VectorXd gating_weights(std::size_t k) const;
  /// The whole table of weights (task_count() x task_count(), lower triangular): the paper's Fig. 6.
  Eigen::MatrixXd gating_table() const;

  /// Task k's response to a whole input sequence from the zero state: inputs is input_size() x T, outputs
  /// output_size() x T. Throws ConfigError when k is out of range or the sizes differ.
  void respond(std::size_t k, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
               Eigen::Ref<Eigen::MatrixXd> outputs) const;
  /// respond() into a new matrix.
  Eigen::MatrixXd response(std::size_t k, const Eigen::MatrixXd& inputs) const;

  /// What stepping a task in closed loop needs: every sub-controller's state and the task's weights.
  struct StepState {
    std::size_t task = 0;
    Eigen::VectorXd weights;    ///< gating row of the task (k + 1 entries)
    Eigen::VectorXd sub_state;  ///< states of sub-controllers 0..k, concatenated
    Eigen::VectorXd sub_output;
  };
  /// The zero state for task k. Throws ConfigError when k is out of range.
  StepState start(std::size_t k) const;
  /// One step of the task in state: the same bits as the matching column of respond(). Throws ConfigError
  /// when input or output has the wrong size.
  void step(StepState& state, const Eigen::Ref<const Eigen::VectorXd>& input, Eigen::Ref<Eigen::VectorXd> output) const;

  /// {"format": "compctl.compositional_controller", "version": 1, "tau": ..., "tasks": [{"name", "sub_controller":
  /// {"kind", "settings", "parameters"}, "gating_coefficients"}...], "gating_table": [[...]]}. The gating table
  /// is written for readers and recomputed on load. Every double round-trips bit for bit.
  nlohmann::json to_json() const;
  /// Throws StateError naming the field when j is malformed (missing members, wrong sizes, unknown kinds).
  static CompositionalController from_json(const nlohmann::json& j);
  /// Writes to_json() atomically. Throws std::runtime_error naming the path.
  void save(const std::string& path) const;
  /// Throws ConfigError when the file cannot be read or parsed, StateError when its content is malformed.
  static CompositionalController load(const std::string& path);

 private:
  void check_task(std::size_t k, const char* field) const;

  double tau_;
  std::vector<std::unique_ptr<SubController>> subs_;
  std::vector<Eigen::VectorXd> gating_;
  std::vector<std::string> names_;
};

}  // namespace compctl
