#include "snake_locomotion.hpp"

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/names.hpp>
#include <limits>
#include <span>
#include <stdexcept>
#include <vector>

#include "snake_settings_json.hpp"

namespace compctl {
namespace {

// A table the episode can run: finite, amplitudes >= 0. Mixing finite genes always gives one.
bool runnable(const double* values, Eigen::Index joints) {
  for (Eigen::Index i = 0; i < 2 * joints; ++i)
    if (!std::isfinite(values[i]) || (i < joints && values[i] < 0.0)) return false;
  return true;
}

}  // namespace

// ---------------------------------------------------------------------------------------------------------
// SnakeLocomotion

SnakeLocomotion::SnakeLocomotion(SnakeLocomotionSettings settings) : settings_(std::move(settings)), inputs_(0, 1) {
  settings_.validate();
}

SnakeStyle SnakeLocomotion::style(std::size_t task) const {
  if (task >= settings_.styles.size())
    throw ConfigError("task", std::to_string(task),
                      "the objective has " + std::to_string(settings_.styles.size()) + " styles");
  return settings_.styles[task];
}

std::string SnakeLocomotion::task_name(std::size_t task) const { return to_string(style(task)); }

nlohmann::json SnakeLocomotion::describe() const {
  nlohmann::json j = settings_.to_json();
  j["name"] = "snake-locomotion";
  j["sub_controller"] = {{"kind", "table"}, {"settings", settings_.prototype().settings()}};
  j["mixing"] = "table_k = sum_{s <= k} w_ks table_s of the decoded tables, w_k = softmax(tau g_k) (eq. 1, 3)";
  j["loss"] = "-reward of one episode of the task's style driven by the mixed table";
  return j;
}

double SnakeLocomotion::output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const {
  const SnakeStyle s = style(task);
  const Eigen::Index joints = settings_.snake.joint_count();
  if (outputs.rows() != 2 * joints || outputs.cols() != 1)
    throw ConfigError("outputs", std::to_string(outputs.rows()) + "x" + std::to_string(outputs.cols()),
                      "expected the mixed table, " + std::to_string(2 * joints) + "x1 (amplitudes, then offsets)");
  const double* values = outputs.data();
  if (!runnable(values, joints)) return std::numeric_limits<double>::quiet_NaN();
  SnakeEpisodeSettings quick = settings_.episode;
  quick.record_trajectories = false;
  const auto n = static_cast<std::size_t>(joints);
  return -run_snake_episode(settings_.snake, settings_.cpg, quick, std::span<const double>(values, n),
                            std::span<const double>(values + n, n), s)
              .reward;
}

void SnakeLocomotion::check_controller(const CompositionalController& controller) const {
  const Eigen::Index outputs = 2 * settings_.snake.joint_count();
  for (std::size_t k = 0; k < controller.task_count(); ++k) {
    const SubController& sub = controller.sub_controller(k);
    std::string field = "'";
    field += indexed("tasks", k);
    field += ".sub_controller': ";
    if (sub.input_size() != 0)
      throw StateError(field + "takes " + std::to_string(sub.input_size()) +
                       " inputs; a snake sub-controller takes none (it is a table)");
    if (sub.output_size() != outputs)
      throw StateError(field + "gives " + std::to_string(sub.output_size()) + " outputs; this snake needs " +
                       std::to_string(outputs) + " (amplitudes, then offsets, one per joint)");
  }
}

CpgTable SnakeLocomotion::mixed_table(const CompositionalController& controller, std::size_t row) const {
  if (row >= controller.task_count())
    throw ConfigError("row", std::to_string(row),
                      "the controller has " + std::to_string(controller.task_count()) + " rows");
  check_controller(controller);
  Eigen::MatrixXd out(controller.output_size(), 1);
  controller.respond(row, inputs_, out);
  const auto n = static_cast<std::size_t>(settings_.snake.joint_count());
  CpgTable table;
  table.amplitudes.assign(out.data(), out.data() + n);
  table.offsets.assign(out.data() + n, out.data() + 2 * n);
  return table;
}

SnakeEpisodeResult SnakeLocomotion::episode(const CompositionalController& controller, std::size_t row,
                                            SnakeStyle s) const {
  const CpgTable table = mixed_table(controller, row);
  std::vector<double> values = table.amplitudes;
  values.insert(values.end(), table.offsets.begin(), table.offsets.end());
  if (!runnable(values.data(), settings_.snake.joint_count()))
    throw std::invalid_argument("snake controller row " + std::to_string(row) +
                                ": the mixed table has a non-finite value or a negative amplitude");
  SnakeEpisodeSettings recorded = settings_.episode;
  recorded.record_trajectories = true;
  return run_snake_episode(settings_.snake, settings_.cpg, recorded, table, s);
}

}  // namespace compctl
