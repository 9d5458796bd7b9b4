#include "fitting_objective.hpp"

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>
#include <numbers>

namespace compctl {
namespace {

constexpr double kPi = std::numbers::pi;

double b1(double x) { return std::sin(x); }
double b2(double x) { return std::sin(2.0 * x); }
double b3(double x) { return std::sin(3.0 * x); }
double t1(double x) { return std::cos(x) / 2.0 + std::sin(2.0 * x) / 2.0; }
double t2(double x) {
  const double s = std::sin(x);
  return s * s * s;
}
double t3(double x) { return 1.0 / (1.0 + std::exp(-20.0 * std::sin(x + kPi / 6.0))) - 0.5; }
double t4(double x) { return (8.0 / (kPi * kPi)) * (std::sin(x) - std::sin(3.0 * x) / 9.0 + std::sin(5.0 * x) / 25.0); }
double t2_cubed_argument(double x) { return std::sin(x * x * x); }

}  // namespace

const std::vector<FittingTarget>& fitting_targets() {
  static const std::vector<FittingTarget> all = {
      {"B1", "sin x", b1},
      {"B2", "sin 2x", b2},
      {"B3", "sin 3x", b3},
      {"T1", "cos(x)/2 + sin(2x)/2", t1},
      {"T2", "(sin x)^3", t2},
      {"T3", "sigmoid(20 sin(x + pi/6)) - 0.5", t3},
      {"T4", "(8/pi^2) (sin x - sin(3x)/9 + sin(5x)/25)", t4},
      {"T2-cubed-argument", "sin(x^3)", t2_cubed_argument},
  };
  return all;
}

const FittingTarget& fitting_target(const std::string& name) {
  for (const auto& t : fitting_targets())
    if (t.name == name) return t;
  throw ConfigError("target", "'" + name + "'", "unknown; choose B1, B2, B3, T1, T2, T3, T4 or T2-cubed-argument");
}

std::vector<std::string> basis_names() { return {"B1", "B2", "B3"}; }
std::vector<std::string> target_names() { return {"T1", "T2", "T3", "T4"}; }

// ---------------------------------------------------------------------------------------------------------
// FittingSamples

// The samples' one field list (core/fields.hpp).
template <typename V>
void visit(FittingSamples& s, V&& v) {
  v("steps", s.steps, between(1, 1000000));
  v("period", s.period, between(1, 1000000));
}

void FittingSamples::validate() const { check_fields(*this, "samples"); }

nlohmann::json FittingSamples::to_json() const {
  nlohmann::json j = fields_to_json(*this);
  j["phase"] = "x_t = t * 2 pi / period, t = 0 .. steps - 1";
  j["input"] = "cos(x_t)";
  j["loss"] = "sum over t of (out_t - f(x_t))^2";
  j["initial_state"] = 0;
  return j;
}

FittingSamples FittingSamples::from_json(const nlohmann::json& j) {
  if (!j.is_object()) throw ConfigError("samples", j.dump(), "must be a JSON object");
  FittingSamples s;
  // The descriptive fields of to_json() are accepted back but carry no setting.
  read_fields(j, "samples", s, {"phase", "input", "loss", "initial_state"});
  s.validate();
  return s;
}

// ---------------------------------------------------------------------------------------------------------
// FunctionFitting

FunctionFitting::FunctionFitting(std::vector<std::string> targets, FittingSamples samples)
    : targets_(std::move(targets)), samples_(samples) {
  samples_.validate();
  if (targets_.empty()) throw ConfigError("targets", "[]", "at least one target is needed");
  const int n = samples_.steps;
  phases_.resize(n);
  inputs_.resize(1, n);
  for (int t = 0; t < n; ++t) {
    phases_[t] = static_cast<double>(t) * (2.0 * kPi) / static_cast<double>(samples_.period);
    inputs_(0, t) = std::cos(phases_[t]);
  }
  for (const auto& name : targets_) {
    const FittingTarget& target = fitting_target(name);
    Eigen::VectorXd values(n);
    for (int t = 0; t < n; ++t) values[t] = target.f(phases_[t]);
    values_.push_back(std::move(values));
  }
}

std::string FunctionFitting::task_name(std::size_t task) const {
  if (task >= targets_.size())
    throw ConfigError("task", std::to_string(task),
                      "the objective has " + std::to_string(targets_.size()) + " targets");
  return targets_[task];
}

nlohmann::json FunctionFitting::describe() const {
  nlohmann::json formulas = nlohmann::json::array();
  for (const auto& name : targets_) formulas.push_back(fitting_target(name).formula);
  return {{"name", "function-fitting"}, {"targets", targets_}, {"formulas", formulas}, {"samples", samples_.to_json()}};
}

const Eigen::VectorXd& FunctionFitting::target(std::size_t task) const {
  if (task >= targets_.size())
    throw ConfigError("task", std::to_string(task),
                      "the objective has " + std::to_string(targets_.size()) + " targets");
  return values_[task];
}

double FunctionFitting::output_loss(std::size_t task, const Eigen::Ref<const Eigen::MatrixXd>& outputs) const {
  const Eigen::VectorXd& y = target(task);
  if (outputs.rows() < 1 || outputs.cols() != y.size())
    throw ConfigError("outputs", std::to_string(outputs.rows()) + "x" + std::to_string(outputs.cols()),
                      "expected at least one output row of " + std::to_string(y.size()) + " steps");
  double error = 0.0;
  for (Eigen::Index t = 0; t < y.size(); ++t) {
    const double d = outputs(0, t) - y[t];
    error += d * d;
  }
  return error;
}

}  // namespace compctl
