#include "compositional_controller.hpp"

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/names.hpp>

#include "sub_controller_registry.hpp"

namespace compctl {
namespace {

constexpr const char* kFormat = "compctl.compositional_controller";
constexpr int kVersion = 1;

void check_tau(double tau) {
  if (!std::isfinite(tau) || tau < 0.0) throw ConfigError("tau", std::to_string(tau), "must be finite and >= 0");
}

}  // namespace

void accumulate_weighted(double w, const double* src, double* dst, Eigen::Index n) {
  for (Eigen::Index i = 0; i < n; ++i) dst[i] = dst[i] + w * src[i];
}

void gating_softmax(const Eigen::Ref<const Eigen::VectorXd>& g, double tau, Eigen::Ref<Eigen::VectorXd> w) {
  if (g.size() == 0) return;
  double m = g[0];
  for (Eigen::Index s = 1; s < g.size(); ++s) m = std::max(m, g[s]);
  double sum = 0.0;
  for (Eigen::Index s = 0; s < g.size(); ++s) {
    w[s] = std::exp(tau * (g[s] - m));
    sum += w[s];
  }
  for (Eigen::Index s = 0; s < g.size(); ++s) w[s] = w[s] / sum;
}

CompositionalController::CompositionalController(double tau) : tau_(tau) { check_tau(tau); }

CompositionalController::CompositionalController(const CompositionalController& other)
    : tau_(other.tau_), gating_(other.gating_), names_(other.names_) {
  subs_.reserve(other.subs_.size());
  for (const auto& s : other.subs_) subs_.push_back(s->clone());
}

CompositionalController& CompositionalController::operator=(const CompositionalController& other) {
  if (this != &other) {
    CompositionalController copy(other);
    *this = std::move(copy);
  }
  return *this;
}

Eigen::Index CompositionalController::input_size() const { return subs_.empty() ? 0 : subs_.front()->input_size(); }

Eigen::Index CompositionalController::output_size() const { return subs_.empty() ? 0 : subs_.front()->output_size(); }

std::size_t CompositionalController::add_task(std::unique_ptr<SubController> sub, Eigen::VectorXd gating,
                                              std::string name) {
  if (!sub) throw ConfigError("sub_controller", "null", "a task needs its sub-controller");
  if (!subs_.empty() && (sub->input_size() != input_size() || sub->output_size() != output_size()))
    throw ConfigError("sub_controller",
                      sub->kind() + " " + std::to_string(sub->input_size()) + "->" + std::to_string(sub->output_size()),
                      "every sub-controller must have the inputs and outputs of the first (" +
                          std::to_string(input_size()) + "->" + std::to_string(output_size()) + ")");
  const std::size_t k = subs_.size();
  if (gating.size() != static_cast<Eigen::Index>(k + 1))
    throw ConfigError("gating", std::to_string(gating.size()) + " coefficients",
                      "task " + std::to_string(k) + " needs " + std::to_string(k + 1));
  subs_.push_back(std::move(sub));
  gating_.push_back(std::move(gating));
  names_.push_back(std::move(name));
  return k;
}

void CompositionalController::check_task(std::size_t k, const char* field) const {
  if (k >= subs_.size())
    throw ConfigError(field, std::to_string(k), "the controller has " + std::to_string(subs_.size()) + " tasks");
}

const SubController& CompositionalController::sub_controller(std::size_t s) const {
  check_task(s, "sub_controller");
  return *subs_[s];
}

SubController& CompositionalController::sub_controller(std::size_t s) {
  check_task(s, "sub_controller");
  return *subs_[s];
}

const std::string& CompositionalController::task_name(std::size_t k) const {
  check_task(k, "task");
  return names_[k];
}

const Eigen::VectorXd& CompositionalController::gating_coefficients(std::size_t k) const {
  check_task(k, "task");
  return gating_[k];
}

void CompositionalController::set_gating_coefficients(std::size_t k, const Eigen::VectorXd& g) {
  check_task(k, "task");
  if (g.size() != static_cast<Eigen::Index>(k + 1))
    throw ConfigError("gating", std::to_string(g.size()) + " coefficients",
                      "task " + std::to_string(k) + " needs " + std::to_string(k + 1));
  gating_[k] = g;
}

Eigen::VectorXd CompositionalController::gating_weights(std::size_t k) const {
  check_task(k, "task");
  Eigen::VectorXd w = Eigen::VectorXd::Zero(static_cast<Eigen::Index>(subs_.size()));
  gating_softmax(gating_[k], tau_, w.head(static_cast<Eigen::Index>(k + 1)));
  return w;
}

Eigen::MatrixXd CompositionalController::gating_table() const {
  const auto n = static_cast<Eigen::Index>(subs_.size());
  Eigen::MatrixXd table(n, n);
  for (Eigen::Index k = 0; k < n; ++k) table.row(k) = gating_weights(static_cast<std::size_t>(k)).transpose();
  return table;
}

void CompositionalController::respond(std::size_t k, const Eigen::Ref<const Eigen::MatrixXd>& inputs,
                                      Eigen::Ref<Eigen::MatrixXd> outputs) const {
  check_task(k, "task");
  if (inputs.rows() != input_size() || outputs.rows() != output_size() || outputs.cols() != inputs.cols())
    throw ConfigError("inputs",
                      std::to_string(inputs.rows()) + "x" + std::to_string(inputs.cols()) + " -> " +
                          std::to_string(outputs.rows()) + "x" + std::to_string(outputs.cols()),
                      "expected " + std::to_string(input_size()) + " inputs and " + std::to_string(output_size()) +
                          " outputs per step, as many steps out as in");
  const auto n = static_cast<Eigen::Index>(k + 1);
  Eigen::VectorXd w(n);
  gating_softmax(gating_[k], tau_, w);
  outputs.setZero();
  Eigen::MatrixXd sub_out(outputs.rows(), outputs.cols());
  for (Eigen::Index s = 0; s < n; ++s) {
    const SubController& sub = *subs_[static_cast<std::size_t>(s)];
    Eigen::VectorXd state(sub.state_size());
    sub.respond(sub.parameters(), inputs, sub_out, state);
    for (Eigen::Index t = 0; t < outputs.cols(); ++t)
      accumulate_weighted(w[s], sub_out.col(t).data(), outputs.col(t).data(), outputs.rows());
  }
}

Eigen::MatrixXd CompositionalController::response(std::size_t k, const Eigen::MatrixXd& inputs) const {
  Eigen::MatrixXd outputs(output_size(), inputs.cols());
  respond(k, inputs, outputs);
  return outputs;
}

CompositionalController::StepState CompositionalController::start(std::size_t k) const {
  check_task(k, "task");
  StepState state;
  state.task = k;
  state.weights.resize(static_cast<Eigen::Index>(k + 1));
  gating_softmax(gating_[k], tau_, state.weights);
  Eigen::Index size = 0;
  for (std::size_t s = 0; s <= k; ++s) size += subs_[s]->state_size();
  state.sub_state = Eigen::VectorXd::Zero(size);
  state.sub_output.resize(output_size());
  return state;
}

void CompositionalController::step(StepState& state, const Eigen::Ref<const Eigen::VectorXd>& input,
                                   Eigen::Ref<Eigen::VectorXd> output) const {
  check_task(state.task, "task");
  if (input.size() != input_size() || output.size() != output_size())
    throw ConfigError(
        "input", std::to_string(input.size()) + " -> " + std::to_string(output.size()),
        "expected " + std::to_string(input_size()) + " inputs and " + std::to_string(output_size()) + " outputs");
  output.setZero();
  Eigen::Index offset = 0;
  for (std::size_t s = 0; s <= state.task; ++s) {
    const SubController& sub = *subs_[s];
    sub.step(sub.parameters(), state.sub_state.segment(offset, sub.state_size()), input, state.sub_output);
    offset += sub.state_size();
    accumulate_weighted(state.weights[static_cast<Eigen::Index>(s)], state.sub_output.data(), output.data(),
                        output.size());
  }
}

nlohmann::json CompositionalController::to_json() const {
  nlohmann::json tasks = nlohmann::json::array();
  for (std::size_t k = 0; k < subs_.size(); ++k)
    tasks.push_back({{"name", names_[k]},
                     {"sub_controller", sub_controller_to_json(*subs_[k])},
                     {"gating_coefficients", vector_to_json(gating_[k])}});
  return {{"format", kFormat},
          {"version", kVersion},
          {"tau", double_to_json(tau_)},
          {"tasks", tasks},
          {"gating_table", matrix_to_json(gating_table())}};
}

CompositionalController CompositionalController::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw StateError("a compositional controller must be a JSON object");
  for (const char* key : {"format", "version", "tau", "tasks"})
    if (!j.contains(key)) throw StateError(std::string("'") + key + "' is missing from the compositional controller");
  if (j["format"] != kFormat)
    throw StateError("'format' must be \"" + std::string(kFormat) + "\", got " + j["format"].dump());
  if (j["version"] != kVersion) throw StateError("'version' " + j["version"].dump() + " is not supported (1 is)");
  const double tau = double_from_json(j["tau"], "tau");
  if (!std::isfinite(tau) || tau < 0.0) throw StateError("'tau' must be finite and >= 0, got " + j["tau"].dump());
  if (!j["tasks"].is_array()) throw StateError("'tasks' must be an array, got " + j["tasks"].dump());
  CompositionalController c(tau);
  const nlohmann::json& tasks = j["tasks"];
  for (std::size_t k = 0; k < tasks.size(); ++k) {
    const std::string field = indexed("tasks", k);
    const nlohmann::json& t = tasks[k];
    if (!t.is_object()) throw StateError("'" + field + "' must be an object");
    for (const char* key : {"name", "sub_controller", "gating_coefficients"})
      if (!t.contains(key)) throw StateError("'" + field + "." + key + "' is missing");
    if (!t["name"].is_string()) throw StateError("'" + field + ".name' must be a string");
    auto sub = sub_controller_from_json(t["sub_controller"], field + ".sub_controller");
    Eigen::VectorXd g = vector_from_json(t["gating_coefficients"], field + ".gating_coefficients");
    if (g.size() != static_cast<Eigen::Index>(k + 1))
      throw StateError("'" + field + ".gating_coefficients' has " + std::to_string(g.size()) + " values, task " +
                       std::to_string(k) + " needs " + std::to_string(k + 1));
    try {
      c.add_task(std::move(sub), std::move(g), t["name"].get<std::string>());
    } catch (const ConfigError& e) {
      throw StateError("'" + field + ".sub_controller': " + e.what());
    }
  }
  return c;
}

void CompositionalController::save(const std::string& path) const {
  write_file_atomically(path, to_json().dump(1) + "\n");
}

CompositionalController CompositionalController::load(const std::string& path) {
  return from_json(read_json_file(path));
}

}  // namespace compctl
