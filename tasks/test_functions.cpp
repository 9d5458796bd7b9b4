#include "test_functions.hpp"

#include <cmath>
#include <numbers>

#include <compctl/core/error.hpp>
#include <compctl/core/fields.hpp>

namespace compctl {
namespace {

struct KindInfo {
  TestFunctionKind kind;
  const char* name;
  const char* summary;
};

constexpr KindInfo kKinds[] = {
    {TestFunctionKind::sphere, "sphere", "sum x_i^2"},
    {TestFunctionKind::ellipsoid, "ellipsoid", "sum 1e6^((i-1)/(n-1)) x_i^2, condition 1e6"},
    {TestFunctionKind::rosenbrock, "rosenbrock", "sum 100 (x_{i+1} - x_i^2)^2 + (1 - x_i)^2, optimum at 1"},
    {TestFunctionKind::rastrigin, "rastrigin", "10 n + sum x_i^2 - 10 cos(2 pi x_i), multimodal"},
    {TestFunctionKind::ackley, "ackley", "Ackley's function, multimodal"},
};

const KindInfo& info_of(TestFunctionKind kind) {
  for (const auto& k : kKinds)
    if (k.kind == kind) return k;
  return kKinds[0];
}

}  // namespace

void TestFunctionSettings::validate(const std::string& owner) const {
  if (dimension < 1 || dimension > 100000)
    throw ConfigError(owner + ".dimension", std::to_string(dimension), "must be between 1 and 100000");
  if (!(init_lower < init_upper) || !std::isfinite(init_lower) || !std::isfinite(init_upper))
    throw ConfigError(
        owner + ".init_lower", std::to_string(init_lower),
        "the initial region must be finite with init_lower < init_upper (" + std::to_string(init_upper) + ")");
  if (!(lower < upper) || init_lower < lower || init_upper > upper)
    throw ConfigError(owner + ".lower", std::to_string(lower),
                      "the bounds must contain the initial region (upper " + std::to_string(upper) + ")");
}

TestFunction::TestFunction(TestFunctionKind kind, TestFunctionSettings settings) : kind_(kind), settings_(settings) {
  settings_.validate(info_of(kind).name);
}

std::string TestFunction::name() const { return info_of(kind_).name; }

SearchSpace TestFunction::search_space() const {
  const int n = settings_.dimension;
  return {Eigen::VectorXd::Constant(n, settings_.lower), Eigen::VectorXd::Constant(n, settings_.upper),
          Eigen::VectorXd::Constant(n, settings_.init_lower), Eigen::VectorXd::Constant(n, settings_.init_upper)};
}

double TestFunction::evaluate(const Genotype& x, const EvalContext&) const {
  if (x.size() != settings_.dimension)
    throw std::invalid_argument(name() + ": genotype of dimension " + std::to_string(x.size()) + ", expected " +
                                std::to_string(settings_.dimension));
  return value(kind_, x);
}

double TestFunction::value(TestFunctionKind kind, const Eigen::VectorXd& x) {
  const Eigen::Index n = x.size();
  double f = 0.0;
  switch (kind) {
    case TestFunctionKind::sphere:
      for (Eigen::Index i = 0; i < n; ++i) f += x[i] * x[i];
      return f;
    case TestFunctionKind::ellipsoid:
      for (Eigen::Index i = 0; i < n; ++i) {
        const double weight = n == 1 ? 1.0 : std::pow(1e6, static_cast<double>(i) / static_cast<double>(n - 1));
        f += weight * x[i] * x[i];
      }
      return f;
    case TestFunctionKind::rosenbrock:
      for (Eigen::Index i = 0; i + 1 < n; ++i) {
        const double a = x[i + 1] - x[i] * x[i];
        const double b = 1.0 - x[i];
        f += 100.0 * a * a + b * b;
      }
      return f;
    case TestFunctionKind::rastrigin:
      f = 10.0 * static_cast<double>(n);
      for (Eigen::Index i = 0; i < n; ++i) f += x[i] * x[i] - 10.0 * std::cos(2.0 * std::numbers::pi * x[i]);
      return f;
    case TestFunctionKind::ackley: {
      double squares = 0.0, cosines = 0.0;
      for (Eigen::Index i = 0; i < n; ++i) {
        squares += x[i] * x[i];
        cosines += std::cos(2.0 * std::numbers::pi * x[i]);
      }
      const double nd = static_cast<double>(n);
      // Grouped so that both brackets are exactly 0 at the optimum.
      return (20.0 - 20.0 * std::exp(-0.2 * std::sqrt(squares / nd))) + (std::numbers::e - std::exp(cosines / nd));
    }
  }
  return f;
}

// The settings' one field list (core/fields.hpp): JSON both ways (infinite bounds as "inf"/"-inf"), unknown keys.
template <typename V>
void visit(TestFunctionSettings& s, V&& v) {
  v("dimension", s.dimension);
  v("init_lower", s.init_lower);
  v("init_upper", s.init_upper);
  v("lower", s.lower);
  v("upper", s.upper);
}

nlohmann::json TestFunction::describe() const {
  nlohmann::json j = fields_to_json(settings_);
  j["name"] = name();
  return j;
}

std::vector<TaskInfo> test_function_infos() {
  std::vector<TaskInfo> all;
  for (const auto& k : kKinds) {
    const TestFunctionKind kind = k.kind;
    const std::string owner = k.name;
    all.push_back({k.name, k.summary, [kind, owner](const nlohmann::json& s) -> std::unique_ptr<Task> {
                     TestFunctionSettings settings;
                     read_fields(s, owner, settings);
                     return std::make_unique<TestFunction>(kind, settings);
                   }});
  }
  return all;
}

}  // namespace compctl
