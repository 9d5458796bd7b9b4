#pragma once
/// The classic test functions with known optima, at any dimension: sphere, ellipsoid (condition 1e6),
/// Rosenbrock, Rastrigin, Ackley. All have optimum 0; Rosenbrock's is at (1, ..., 1), the others' at 0.
#include <string>
#include <vector>

#include <compctl/core/task.hpp>

#include "registry.hpp"

namespace compctl {

enum class TestFunctionKind { sphere, ellipsoid, rosenbrock, rastrigin, ackley };

/// Settings of a test function task (all optional in JSON).
struct TestFunctionSettings {
  int dimension = 10;
  double init_lower = -4.0;  ///< initial region [init_lower, init_upper]^n
  double init_upper = 4.0;
  double lower = -std::numeric_limits<double>::infinity();  ///< hard bounds; unbounded by default
  double upper = std::numeric_limits<double>::infinity();

  /// Throws ConfigError naming the field.
  void validate(const std::string& owner) const;
};

class TestFunction final : public Task {
 public:
  /// Throws ConfigError for invalid settings.
  TestFunction(TestFunctionKind kind, TestFunctionSettings settings);

  std::string name() const override;
  SearchSpace search_space() const override;
  double evaluate(const Genotype& x, const EvalContext& context) const override;
  std::unique_ptr<Task> clone() const override { return std::make_unique<TestFunction>(*this); }
  nlohmann::json describe() const override;
  std::optional<double> known_optimum() const override { return 0.0; }

  /// The function itself, without a task around it.
  static double value(TestFunctionKind kind, const Eigen::VectorXd& x);

 private:
  TestFunctionKind kind_;
  TestFunctionSettings settings_;
};

std::vector<TaskInfo> test_function_infos();

}  // namespace compctl
