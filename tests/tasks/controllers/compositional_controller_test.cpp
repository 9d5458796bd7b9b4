#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/json.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/controllers/table_sub_controller.hpp>
#include <filesystem>
#include <limits>

namespace compctl {
namespace {

std::unique_ptr<RecurrentNetwork> random_rnn(std::uint64_t seed, double scale = 0.5) {
  auto net = std::make_unique<RecurrentNetwork>();
  Rng rng(seed);
  Eigen::VectorXd p(net->parameter_count());
  for (Eigen::Index i = 0; i < p.size(); ++i) p[i] = rng.uniform(-scale, scale);
  net->set_parameters(p);
  return net;
}

Eigen::MatrixXd cosine(int steps) {
  Eigen::MatrixXd x(1, steps);
  for (int t = 0; t < steps; ++t) x(0, t) = std::cos(t * 2.0 * 3.141592653589793 / 50.0);
  return x;
}

// A controller of n random RNN tasks, row k's coefficients random too.
CompositionalController random_controller(std::size_t n, double tau = 4.0) {
  CompositionalController c(tau);
  Rng rng(99);
  for (std::size_t k = 0; k < n; ++k) {
    Eigen::VectorXd g(static_cast<Eigen::Index>(k + 1));
    for (Eigen::Index s = 0; s < g.size(); ++s) g[s] = rng.uniform(-0.5, 0.5);
    std::string name = "task";
    name += std::to_string(k);
    c.add_task(random_rnn(k + 1), g, name);
  }
  return c;
}

TEST(GatingSoftmax, HandValuesAndStability) {
  // g = (0, ln 2 / 4), tau = 4: exp(tau g) = (1, 2) -> w = (1/3, 2/3).
  Eigen::VectorXd g(2), w(2);
  g << 0.0, std::log(2.0) / 4.0;
  gating_softmax(g, 4.0, w);
  EXPECT_NEAR(w[0], 1.0 / 3.0, 1e-15);
  EXPECT_NEAR(w[1], 2.0 / 3.0, 1e-15);
  // Huge coefficients: a naive exp(tau g) overflows; subtracting the max keeps it exact.
  g << 1000.0, 1000.0 + std::log(2.0) / 4.0;
  gating_softmax(g, 4.0, w);
  EXPECT_NEAR(w[0], 1.0 / 3.0, 1e-12);
  EXPECT_NEAR(w[1], 2.0 / 3.0, 1e-12);
  g << -1e300, 0.0;
  gating_softmax(g, 4.0, w);
  EXPECT_EQ(w[0], 0.0);
  EXPECT_EQ(w[1], 1.0);
  // tau = 0 mixes uniformly; a single coefficient gives weight exactly 1 whatever its value.
  Eigen::VectorXd g3(3), w3(3);
  g3 << -3.0, 0.1, 7.0;
  gating_softmax(g3, 0.0, w3);
  for (int s = 0; s < 3; ++s) EXPECT_DOUBLE_EQ(w3[s], 1.0 / 3.0);
  Eigen::VectorXd g1(1), w1(1);
  g1 << -42.0;
  gating_softmax(g1, 4.0, w1);
  EXPECT_EQ(w1[0], 1.0);
  g << std::nan(""), 0.0;
  gating_softmax(g, 4.0, w);
  EXPECT_TRUE(std::isnan(w[0]) && std::isnan(w[1]));
}

TEST(CompositionalController, OutputIsTheWeightedSumOfSubControllers) {
  const CompositionalController c = random_controller(3);
  const Eigen::MatrixXd x = cosine(100);
  const Eigen::VectorXd w = c.gating_weights(2);
  EXPECT_NEAR(w.sum(), 1.0, 1e-15);
  const Eigen::MatrixXd out = c.response(2, x);
  for (Eigen::Index t = 0; t < 100; t += 7) {
    double expected = 0.0;
    for (std::size_t s = 0; s < 3; ++s)
      expected = expected + w[static_cast<Eigen::Index>(s)] * c.sub_controller(s).response(x)(0, t);
    EXPECT_EQ(out(0, t), expected);
  }
  // Row 0 is sub-controller 0 alone, exactly.
  EXPECT_EQ(c.response(0, x), c.sub_controller(0).response(x));
  // The table is lower triangular with rows summing to 1.
  const Eigen::MatrixXd table = c.gating_table();
  for (Eigen::Index k = 0; k < 3; ++k) {
    EXPECT_NEAR(table.row(k).sum(), 1.0, 1e-15);
    for (Eigen::Index s = k + 1; s < 3; ++s) EXPECT_EQ(table(k, s), 0.0);
  }
}

TEST(CompositionalController, GatingMasksLaterSubControllersExactly) {
  CompositionalController c = random_controller(3);
  const Eigen::MatrixXd x = cosine(100);
  const Eigen::MatrixXd before0 = c.response(0, x), before1 = c.response(1, x);
  // Later sub-controllers with absurd parameters: huge, then NaN and infinite.
  auto wild = std::make_unique<RecurrentNetwork>();
  wild->set_parameters(Eigen::VectorXd::Constant(56, 1e300));
  Eigen::VectorXd g3(4);
  g3 << 1e300, -1e300, 0.0, 5.0;
  c.add_task(std::move(wild), g3);
  auto nan = std::make_unique<RecurrentNetwork>();
  Eigen::VectorXd p = Eigen::VectorXd::Constant(56, std::numeric_limits<double>::quiet_NaN());
  p[0] = std::numeric_limits<double>::infinity();
  nan->set_parameters(p);
  c.add_task(std::move(nan), Eigen::VectorXd::Constant(5, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(c.response(0, x), before0);
  EXPECT_EQ(c.response(1, x), before1);
  c.sub_controller(2).set_parameters(Eigen::VectorXd::Constant(56, std::numeric_limits<double>::quiet_NaN()));
  EXPECT_EQ(c.response(0, x), before0);
  EXPECT_EQ(c.response(1, x), before1);
  EXPECT_TRUE(c.response(2, x).array().isNaN().all());  // ...while the task that uses it sees it
  EXPECT_EQ(c.gating_weights(1).tail(3), Eigen::VectorXd::Zero(3));
}

TEST(CompositionalController, StepMatchesRespondBitForBit) {
  const CompositionalController c = random_controller(4);
  const Eigen::MatrixXd x = cosine(60);
  for (std::size_t k = 0; k < 4; ++k) {
    const Eigen::MatrixXd whole = c.response(k, x);
    CompositionalController::StepState state = c.start(k);
    Eigen::VectorXd out(1);
    for (Eigen::Index t = 0; t < 60; ++t) {
      c.step(state, x.col(t), out);
      ASSERT_EQ(out[0], whole(0, t)) << "k = " << k << ", t = " << t;
    }
  }
}

TEST(CompositionalController, CopiesAreDeep) {
  CompositionalController a = random_controller(2);
  const CompositionalController b = a;
  const Eigen::MatrixXd x = cosine(30);
  const Eigen::MatrixXd before = b.response(1, x);
  a.sub_controller(1).set_parameters(Eigen::VectorXd::Zero(56));
  a.set_gating_coefficients(1, Eigen::Vector2d(3.0, -3.0));
  EXPECT_EQ(b.response(1, x), before);
  EXPECT_NE(a.response(1, x), before);
}

TEST(CompositionalController, SaveAndLoadReproduceOutputsExactly) {
  CompositionalController c = random_controller(3, 2.5);
  // Awkward doubles: thirds, a negative zero, a denormal, a large value.
  Eigen::VectorXd p = c.sub_controller(1).parameters();
  p[0] = 1.0 / 3.0;
  p[1] = -0.0;
  p[2] = 4.9e-324;
  p[3] = 1e17 / 7.0;
  c.sub_controller(1).set_parameters(p);
  const std::string path = (std::filesystem::temp_directory_path() / "compctl_controller_test.json").string();
  c.save(path);
  const CompositionalController back = CompositionalController::load(path);
  std::filesystem::remove(path);
  EXPECT_EQ(back.tau(), 2.5);
  ASSERT_EQ(back.task_count(), 3u);
  const Eigen::MatrixXd x = cosine(100);
  for (std::size_t k = 0; k < 3; ++k) {
    EXPECT_EQ(back.task_name(k), c.task_name(k));
    EXPECT_EQ(back.gating_coefficients(k), c.gating_coefficients(k));
    EXPECT_EQ(back.sub_controller(k).parameters(), c.sub_controller(k).parameters());
    EXPECT_EQ(back.response(k, x), c.response(k, x));
  }
  EXPECT_TRUE(std::signbit(back.sub_controller(1).parameters()[1]));
  EXPECT_EQ(back.to_json(), c.to_json());
}

std::string state_error_of(const nlohmann::json& j) {
  try {
    CompositionalController::from_json(j);
  } catch (const StateError& e) {
    return e.what();
  }
  return "no error";
}

TEST(CompositionalController, MalformedFilesNameTheField) {
  const nlohmann::json good = random_controller(2).to_json();
  auto with = [&](auto edit) {
    nlohmann::json j = good;
    edit(j);
    return state_error_of(j);
  };
  EXPECT_NE(with([](nlohmann::json& j) { j.erase("tau"); }).find("'tau'"), std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["tau"] = "hot"; }).find("'tau'"), std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["tau"] = -1; }).find("'tau'"), std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["format"] = "other"; }).find("'format'"), std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) {
              j["tasks"][1]["gating_coefficients"] = {0.5};
            }).find("tasks[1].gating_coefficients"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) {
              j["tasks"][1]["gating_coefficients"][0] = "x";
            }).find("tasks[1].gating_coefficients[0]"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) {
              j["tasks"][0]["sub_controller"]["kind"] = "lstm";
            }).find("tasks[0].sub_controller.kind"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) {
              j["tasks"][0]["sub_controller"]["settings"]["neurons"] = 0;
            }).find("tasks[0].sub_controller.settings"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) {
              j["tasks"][1]["sub_controller"]["settings"]["outputs"] = 2;
            }).find("tasks[1].sub_controller"),
            std::string::npos);
  EXPECT_NE(with([](nlohmann::json& j) { j["tasks"][0].erase("name"); }).find("tasks[0].name"), std::string::npos);
  EXPECT_EQ(state_error_of(good), "no error");
  EXPECT_THROW(CompositionalController::load("/nonexistent/controller.json"), ConfigError);
}

TEST(CompositionalController, BadUseThrowsConfigError) {
  EXPECT_THROW(CompositionalController(-1.0), ConfigError);
  EXPECT_THROW(CompositionalController(std::nan("")), ConfigError);
  CompositionalController c;
  EXPECT_THROW(c.add_task(nullptr, Eigen::VectorXd::Zero(1)), ConfigError);
  EXPECT_THROW(c.add_task(random_rnn(1), Eigen::VectorXd::Zero(2)), ConfigError);
  c.add_task(random_rnn(1), Eigen::VectorXd::Zero(1));
  EXPECT_THROW(c.add_task(std::make_unique<RecurrentNetwork>(RecurrentNetworkSettings{.neurons = 7, .inputs = 2}),
                          Eigen::VectorXd::Zero(2)),
               ConfigError);
  EXPECT_THROW(c.add_task(std::make_unique<TableSubController>(TableDecode::identity(1), 1), Eigen::VectorXd::Zero(1)),
               ConfigError);  // one coefficient short
  EXPECT_THROW(c.response(1, cosine(5)), ConfigError);
  EXPECT_THROW(c.response(0, Eigen::MatrixXd::Zero(2, 5)), ConfigError);
  EXPECT_THROW(c.set_gating_coefficients(0, Eigen::VectorXd::Zero(2)), ConfigError);
  EXPECT_THROW(c.sub_controller(3), ConfigError);
  // A table with the same input and output sizes may sit next to an RNN.
  c.add_task(std::make_unique<TableSubController>(TableDecode::identity(1), 1), Eigen::VectorXd::Zero(2));
  EXPECT_EQ(c.task_count(), 2u);
}

}  // namespace
}  // namespace compctl
