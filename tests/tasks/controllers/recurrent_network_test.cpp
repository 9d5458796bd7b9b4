#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/core/rng.hpp>
#include <compctl/tasks/controllers/recurrent_network.hpp>
#include <compctl/tasks/controllers/sub_controller_registry.hpp>

namespace compctl {
namespace {

Eigen::VectorXd random_vector(Eigen::Index n, std::uint64_t seed, double scale = 1.0) {
  Rng rng(seed);
  Eigen::VectorXd v(n);
  for (Eigen::Index i = 0; i < n; ++i) v[i] = rng.uniform(-scale, scale);
  return v;
}

TEST(RecurrentNetwork, PaperSizesGive56Parameters) {
  const RecurrentNetwork net;
  EXPECT_EQ(net.parameter_count(), 56);
  EXPECT_EQ(net.input_size(), 1);
  EXPECT_EQ(net.output_size(), 1);
  EXPECT_EQ(net.parameters().size(), 56);
  // Layout: the 7 input weights first, then the 7x7 recurrent weights row-major.
  EXPECT_EQ(net.input_weight_index(6, 0), 6);
  EXPECT_EQ(net.recurrent_weight_index(0, 0), 7);
  EXPECT_EQ(net.recurrent_weight_index(2, 3), 7 + 2 * 7 + 3);
  EXPECT_EQ(RecurrentNetwork({.neurons = 4, .inputs = 3, .outputs = 2}).parameter_count(), 4 * 3 + 16);
}

TEST(RecurrentNetwork, HandComputedThreeSteps) {
  // Two neurons, one input, neuron 0 the output. u = (1, -0.5), v = [[0.5, 0.25], [-1, 0]].
  RecurrentNetwork net({.neurons = 2, .inputs = 1, .outputs = 1});
  Eigen::VectorXd p(6);
  p << 1.0, -0.5,  // u_0, u_1
      0.5, 0.25,   // v_00, v_01
      -1.0, 0.0;   // v_10, v_11
  net.set_parameters(p);
  Eigen::MatrixXd x(1, 3);
  x << 1.0, 0.0, -2.0;
  const Eigen::MatrixXd out = net.response(x);
  ASSERT_EQ(out.rows(), 1);
  ASSERT_EQ(out.cols(), 3);
  // t = 0, o(-1) = 0: a = u x = (1, -0.5); o = (tanh 1, tanh -0.5) = (0.7615941559557649, -0.46211715726000974).
  const double o00 = std::tanh(1.0), o10 = std::tanh(-0.5);
  EXPECT_DOUBLE_EQ(out(0, 0), o00);
  EXPECT_NEAR(out(0, 0), 0.7615941559557649, 1e-15);
  // t = 1, x = 0: a_0 = 0.5 o_0 + 0.25 o_1 = 0.26526778866288, a_1 = -o_0;
  // o = (tanh 0.26526778866288, tanh -0.7615941559557649) = (0.2592160364212781, -0.6420149920119997).
  const double o01 = std::tanh(0.5 * o00 + 0.25 * o10), o11 = std::tanh(-1.0 * o00);
  EXPECT_DOUBLE_EQ(out(0, 1), o01);
  EXPECT_NEAR(out(0, 1), 0.2592160364212781, 1e-15);
  // t = 2, x = -2: a_0 = 0.5 o_0 + 0.25 o_1 - 2 = -2.030895729792361 -> o_0 = -0.9661466010467763.
  EXPECT_DOUBLE_EQ(out(0, 2), std::tanh(0.5 * o01 + 0.25 * o11 - 2.0));
  EXPECT_NEAR(out(0, 2), -0.9661466010467763, 1e-15);

  // With two outputs, the second output is neuron 1: o_1(2) = tanh(-o_0(1) + 0 o_1(1)) = 0.6296185800801966.
  RecurrentNetwork two({.neurons = 2, .inputs = 1, .outputs = 2});
  two.set_parameters(p);
  const Eigen::MatrixXd out2 = two.response(x);
  EXPECT_EQ(out2(0, 2), out(0, 2));
  EXPECT_NEAR(out2(1, 2), 0.6296185800801966, 1e-15);
}

TEST(RecurrentNetwork, StepMatchesRespondBitForBit) {
  // step() runs the neuron-by-neuron kernel; respond() runs the transposed one for a small network (7 neurons)
  // and the neuron-by-neuron one for a large network (40 neurons, past the fixed-size buffer).
  for (const int neurons : {7, 40}) {
    RecurrentNetwork net({.neurons = neurons, .inputs = 2, .outputs = 3});
    net.set_parameters(random_vector(net.parameter_count(), 5, 7.0 / neurons));
    Eigen::MatrixXd x(2, 40);
    for (Eigen::Index t = 0; t < 40; ++t) x.col(t) << std::cos(0.1 * t), std::sin(0.3 * t);
    const Eigen::MatrixXd whole = net.response(x);
    Eigen::VectorXd state = Eigen::VectorXd::Constant(net.state_size(), 123.0);
    state.setZero();
    Eigen::VectorXd out(3);
    for (Eigen::Index t = 0; t < 40; ++t) {
      net.step(net.parameters(), state, x.col(t), out);
      for (Eigen::Index m = 0; m < 3; ++m)
        EXPECT_EQ(out[m], whole(m, t)) << "neurons = " << neurons << ", t = " << t << ", m = " << m;
    }
    // respond() ignores the state it is handed and starts from zero.
    Eigen::MatrixXd again(3, 40);
    Eigen::VectorXd dirty = Eigen::VectorXd::Constant(net.state_size(), 9.0);
    net.respond(net.parameters(), x, again, dirty);
    EXPECT_EQ(again, whole) << "neurons = " << neurons;
  }
}

TEST(RecurrentNetwork, ZeroWeightsGiveZeroOutputs) {
  const RecurrentNetwork net;
  Eigen::MatrixXd x = Eigen::MatrixXd::Constant(1, 10, 0.7);
  EXPECT_TRUE(net.response(x).isZero(0.0));
}

TEST(RecurrentNetwork, BadSettingsAndSizesNameTheField) {
  try {
    RecurrentNetwork({.neurons = 3, .inputs = 1, .outputs = 4});
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "rnn.outputs");
  }
  EXPECT_THROW(RecurrentNetwork({.neurons = 0}), ConfigError);
  EXPECT_THROW(RecurrentNetwork({.neurons = 2, .inputs = -1}), ConfigError);
  RecurrentNetwork net;
  try {
    net.set_parameters(Eigen::VectorXd::Zero(55));
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "rnn.parameters");
  }
  EXPECT_THROW(net.response(Eigen::MatrixXd::Zero(2, 5)), ConfigError);
  EXPECT_THROW(RecurrentNetworkSettings::from_json({{"neurons", 7}, {"biases", true}}), ConfigError);
  EXPECT_THROW(RecurrentNetworkSettings::from_json({{"neurons", "seven"}}), ConfigError);
}

TEST(RecurrentNetwork, RegistryRoundTripIsBitExact) {
  RecurrentNetwork net({.neurons = 5, .inputs = 1, .outputs = 2});
  Eigen::VectorXd p = random_vector(net.parameter_count(), 11);
  p[3] = 1.0 / 3.0;
  p[4] = -0.0;
  net.set_parameters(p);
  const nlohmann::json j = sub_controller_to_json(net);
  EXPECT_EQ(j["kind"], "rnn");
  const auto back = sub_controller_from_json(nlohmann::json::parse(j.dump()), "sub");
  EXPECT_EQ(back->kind(), "rnn");
  EXPECT_EQ(back->settings(), net.settings());
  ASSERT_EQ(back->parameters().size(), p.size());
  for (Eigen::Index i = 0; i < p.size(); ++i) EXPECT_EQ(std::signbit(back->parameters()[i]), std::signbit(p[i]));
  EXPECT_EQ(back->parameters(), p);
  try {
    nlohmann::json bad = j;
    bad["parameters"].erase(0);
    sub_controller_from_json(bad, "tasks[1].sub_controller");
    FAIL();
  } catch (const StateError& e) {
    EXPECT_NE(std::string(e.what()).find("tasks[1].sub_controller.parameters"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace compctl
