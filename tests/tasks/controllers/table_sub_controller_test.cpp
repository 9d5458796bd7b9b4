#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/tasks/controllers/compositional_controller.hpp>
#include <compctl/tasks/controllers/sub_controller_registry.hpp>
#include <compctl/tasks/controllers/table_sub_controller.hpp>

namespace compctl {
namespace {

// The snake's shape: 8 amplitudes R_max logistic(gene), 8 offsets X_max tanh(gene).
TableDecode snake_like() {
  return TableDecode{{{8, TableTransform::logistic, 0.75, 0.0}, {8, TableTransform::tanh, 0.5, 0.0}}};
}

TEST(TableSubController, DecodesEachSegment) {
  TableDecode d{{{1, TableTransform::identity, 2.0, 1.0},
                 {1, TableTransform::logistic, 1.0, 0.0},
                 {1, TableTransform::tanh, 3.0, 0.0},
                 {2, TableTransform::clip, 1.0, -1.0}}};
  TableSubController table(d);
  EXPECT_EQ(table.parameter_count(), 5);
  EXPECT_EQ(table.output_size(), 5);
  EXPECT_EQ(table.input_size(), 0);
  Eigen::VectorXd g(5);
  g << 0.25, 0.0, 0.5, 7.0, -0.5;
  table.set_parameters(g);
  const Eigen::VectorXd v = table.table();
  EXPECT_EQ(v[0], 1.0 + 2.0 * 0.25);
  EXPECT_EQ(v[1], 0.5);  // logistic(0)
  EXPECT_DOUBLE_EQ(v[2], 3.0 * std::tanh(0.5));
  EXPECT_EQ(v[3], 0.0);   // clip(7) = 1, -1 + 1
  EXPECT_EQ(v[4], -1.5);  // clip(-0.5) = -0.5
}

TEST(TableSubController, OutputIsTheSameTableAtEveryStep) {
  TableSubController table(snake_like(), 1);
  Eigen::VectorXd g(16);
  for (int i = 0; i < 16; ++i) g[i] = 0.1 * (i - 8);
  table.set_parameters(g);
  Eigen::MatrixXd x(1, 4);
  x << 0.0, 1.0, -5.0, 2.0;
  const Eigen::MatrixXd out = table.response(x);
  ASSERT_EQ(out.rows(), 16);
  for (Eigen::Index t = 0; t < 4; ++t) EXPECT_EQ(out.col(t), table.table());
  EXPECT_DOUBLE_EQ(table.table()[0], 0.75 / (1.0 + std::exp(0.8)));
}

TEST(TableSubController, CompositionalControllerMixesTablesByTheGatingRow) {
  // The snake's use: no inputs, one step; the mixed table is sum_s w_ks table_s.
  CompositionalController c(4.0);
  Eigen::VectorXd a = Eigen::VectorXd::Constant(16, 0.3), b = Eigen::VectorXd::Constant(16, -1.2);
  auto ta = std::make_unique<TableSubController>(snake_like());
  ta->set_parameters(a);
  auto tb = std::make_unique<TableSubController>(snake_like());
  tb->set_parameters(b);
  const Eigen::VectorXd table_a = ta->table(), table_b = tb->table();
  c.add_task(std::move(ta), Eigen::VectorXd::Zero(1), "straight");
  Eigen::VectorXd g(2);
  g << 0.1, -0.2;
  c.add_task(std::move(tb), g, "left");
  const Eigen::MatrixXd none(0, 1);
  EXPECT_EQ(c.response(0, none).col(0), table_a);  // w_00 = 1: 0 + 1 * table exactly
  const Eigen::VectorXd w = c.gating_weights(1);
  const Eigen::MatrixXd mixed = c.response(1, none);
  for (int i = 0; i < 16; ++i) EXPECT_EQ(mixed(i, 0), 0.0 + w[0] * table_a[i] + w[1] * table_b[i]);
  const CompositionalController back = CompositionalController::from_json(nlohmann::json::parse(c.to_json().dump()));
  EXPECT_EQ(back.response(1, none), mixed);
}

TEST(TableSubController, SettingsRoundTripAndBadDecodesNameTheField) {
  const TableSubController table(snake_like(), 2);
  const auto back = make_sub_controller("table", table.settings());
  EXPECT_EQ(back->settings(), table.settings());
  EXPECT_EQ(back->input_size(), 2);
  try {
    TableDecode::from_json(nlohmann::json::parse(R"([{"count": 8}, {"count": 0}])"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "table.segments[1].count");
  }
  try {
    TableDecode::from_json(nlohmann::json::parse(R"([{"count": 8, "transform": "relu"}])"));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "table.segments[0].transform");
  }
  EXPECT_THROW(TableDecode::from_json(nlohmann::json::parse(R"([{"count": 8, "scale": "big"}])")), ConfigError);
  EXPECT_THROW(TableDecode::from_json(nlohmann::json::array()), ConfigError);
  EXPECT_THROW(make_sub_controller("table", {{"inputs", 0}}), ConfigError);
  EXPECT_THROW(make_sub_controller("cpg", {}), ConfigError);
}

}  // namespace
}  // namespace compctl
