// The bbob functions against COCO's own values for all 24 functions, dimensions 2, 3, 5, 10, 20, 40 and
// instances 1-5 (720 problems). tests/data/bbob-reference-values.json is a copy of
// /work/shared/bbob/reference-values.json (COCO's C code, see its "source" field), kept in the repository
// so that the suite does not depend on a folder outside it.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <iomanip>
#include <iostream>
#include <map>

#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/tasks/bbob_functions.hpp>
#include <compctl/tasks/registry.hpp>

namespace compctl {
namespace {

const nlohmann::json& reference() {
  static const nlohmann::json j =
      read_json_file(std::string(COMPCTL_TEST_DATA_DIR) + "/bbob-reference-values.json");
  return j;
}

// Values depend on the evaluation order; f16, f19 and f23 amplify rounding (see the file's README).
double tolerance(int function) { return function == 16 || function == 19 || function == 23 ? 1e-9 : 1e-12; }

double relative_error(double ours, double coco) {
  if (ours == coco) return 0.0;
  return std::fabs(ours - coco) / std::max(std::fabs(coco), 1e-300);
}

std::vector<double> fixed_point(int k, int n) {
  std::vector<double> x(static_cast<std::size_t>(n));
  for (int j = 0; j < n; ++j) x[static_cast<std::size_t>(j)] = 4.5 * std::sin(1.7 * (j + 1) * (k + 1) + 0.3 * k);
  return x;
}

TEST(Bbob, AgreesWithCocoOnAll720ReferenceProblems) {
  const auto& problems = reference().at("problems");
  ASSERT_EQ(problems.size(), 720u);
  std::map<int, double> worst;  // per function, over f_opt, x_opt and the five evaluated points
  int checked = 0;
  for (const auto& p : problems) {
    const int f = p.at("function"), n = p.at("dimension"), i = p.at("instance");
    const BbobFunction problem(f, n, i);
    ASSERT_EQ(problem.id(), p.at("id").get<std::string>());
    const double tol = tolerance(f);
    double& w = worst[f];
    auto check = [&](double ours, double coco, const std::string& what) {
      const double e = relative_error(ours, coco);
      w = std::max(w, e);
      EXPECT_LE(e, tol) << problem.id() << " " << what << ": ours " << std::setprecision(17) << ours << ", COCO "
                        << coco;
    };
    check(problem.f_opt(), p.at("fopt"), "f_opt");
    const auto& xopt = p.at("xopt");
    ASSERT_EQ(xopt.size(), static_cast<std::size_t>(n));
    for (int j = 0; j < n; ++j)
      check(problem.x_opt()[static_cast<std::size_t>(j)], xopt[static_cast<std::size_t>(j)],
            "x_opt[" + std::to_string(j) + "]");
    check(problem(std::vector<double>(static_cast<std::size_t>(n), 0.0)), p.at("f_at_zero"), "f(0)");
    check(problem(problem.x_opt()), p.at("f_at_xopt"), "f(x_opt)");
    for (int k = 0; k < 4; ++k)
      check(problem(fixed_point(k, n)), p.at("f_at_points")[static_cast<std::size_t>(k)],
            "f(point " + std::to_string(k) + ")");
    ++checked;
  }
  std::cout << checked << " problems; worst relative error per function:";
  for (const auto& [f, e] : worst) std::cout << " f" << f << " " << std::setprecision(2) << e;
  std::cout << "\n";
}

TEST(Bbob, FOptIsTheBestValueNearXOpt) {
  // Small steps away from x_opt never go below f_opt (a check that does not come from the reference file).
  for (int f = 1; f <= 24; ++f) {
    const BbobFunction problem(f, 5, 7);
    for (int j = 0; j < 5; ++j)
      for (double step : {-1e-3, 1e-3}) {
        auto x = problem.x_opt();
        x[static_cast<std::size_t>(j)] += step;
        if (std::fabs(x[static_cast<std::size_t>(j)]) > 5.0) continue;
        EXPECT_GE(problem(x), problem.f_opt() - 1e-12) << problem.id() << " coordinate " << j << " step " << step;
      }
  }
}

TEST(Bbob, TasksAreRegisteredWithTheirSettings) {
  const auto task = make_task("bbob:f8", {{"dimension", 5}, {"instance", 3}});
  EXPECT_EQ(task->dimension(), 5);
  const BbobFunction problem(8, 5, 3);
  ASSERT_TRUE(task->known_optimum().has_value());
  EXPECT_EQ(*task->known_optimum(), problem.f_opt());
  EXPECT_EQ(task->search_space().init_lower[0], -5.0);
  EXPECT_TRUE(std::isinf(task->search_space().upper[0]));
  const auto rebuilt = task_from_description(task->describe());
  Genotype x = Genotype::Constant(5, 0.25);
  EXPECT_EQ(rebuilt->evaluate(x, {}), problem(std::vector<double>(5, 0.25)));
  EXPECT_THROW(make_task("bbob:f8", {{"dimension", 1}}), ConfigError);
  EXPECT_THROW(make_task("bbob:f8", {{"instance", 0}}), ConfigError);
  EXPECT_THROW(make_task("bbob:f8", {{"dim", 5}}), ConfigError);
  EXPECT_THROW(make_task("bbob:f25", {}), ConfigError);
}

TEST(Bbob, RandomGeneratorMatchesCocosLegacyGenerator) {
  // Instance 1 of f1 in 2-D: x_opt = 8 floor(1e4 u) / 1e4 - 4 for COCO's first two uniforms of seed 10001.
  const auto u = bbob_uniform(2, 10001);
  EXPECT_NEAR(8.0 * std::floor(1e4 * u[0]) / 1e4 - 4.0, 0.2528, 1e-12);
  EXPECT_NEAR(8.0 * std::floor(1e4 * u[1]) / 1e4 - 4.0, -1.1568, 1e-12);
}

}  // namespace
}  // namespace compctl
