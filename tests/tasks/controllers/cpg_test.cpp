#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/tasks/controllers/cpg.hpp>
#include <compctl/tasks/controllers/cpg_table.hpp>
#include <numbers>
#include <vector>

#include "../../angles.hpp"

namespace compctl {
namespace {

using test::kPi;

double wrapped(double angle) { return std::remainder(angle, 2.0 * kPi); }

TEST(Cpg, StartsOnTheTravellingWaveAtZeroAmplitude) {
  const Cpg cpg(8, CpgSettings{});
  EXPECT_DOUBLE_EQ(cpg.phase_bias(), 2.0 * kPi / 9.0);  // N = 9 body segments
  for (int i = 0; i < 8; ++i) {
    EXPECT_DOUBLE_EQ(cpg.phases()[static_cast<std::size_t>(i)], -i * 2.0 * kPi / 9.0);
    EXPECT_EQ(cpg.amplitudes()[static_cast<std::size_t>(i)], 0.0);
  }
  for (double x : cpg.outputs()) EXPECT_EQ(x, 0.0);
}

// Started away from the wave, the coupling must pull the chain to the set phase lags (each joint behind
// the one ahead of it by 2 pi / N: a head-to-tail wave), and the amplitudes must converge to R.
TEST(Cpg, PhaseLagsSettleToTheBiasesAndAmplitudesToR) {
  Cpg cpg(8, CpgSettings{});
  const std::vector<double> R = {0.3, 0.7, 0.4, 0.6, 0.5, 0.7, 0.3, 0.5};
  const std::vector<double> X(8, 0.1);
  cpg.set_table(R, X);
  const std::vector<double> scrambled = {0.0, 2.5, -1.0, 0.4, 3.0, -2.2, 1.1, -0.3};
  cpg.set_phases(scrambled);
  for (std::size_t i = 0; i + 1 < 8; ++i)
    ASSERT_GT(std::abs(wrapped(cpg.phases()[i] - cpg.phases()[i + 1]) - 2.0 * kPi / 9.0), 0.3);

  for (int k = 0; k < 2000; ++k) cpg.advance(0.005);  // 10 s
  for (std::size_t i = 0; i + 1 < 8; ++i)
    EXPECT_NEAR(wrapped(cpg.phases()[i] - cpg.phases()[i + 1]), 2.0 * kPi / 9.0, 1e-6) << "lag " << i;
  for (std::size_t i = 0; i < 8; ++i) {
    EXPECT_NEAR(cpg.amplitudes()[i], R[i], 1e-9) << "amplitude " << i;
    EXPECT_NEAR(cpg.amplitude_rates()[i], 0.0, 1e-9);
  }
  // Locked, every oscillator turns at 2 pi v.
  const double before = cpg.phases()[3];
  for (int k = 0; k < 200; ++k) cpg.advance(0.005);
  EXPECT_NEAR(cpg.phases()[3] - before, 2.0 * kPi * 1.0, 1e-6);
  EXPECT_NEAR(cpg.time(), 11.0, 1e-9);
  // The output is X + r cos(theta).
  const std::vector<double> out = cpg.outputs();
  for (std::size_t i = 0; i < 8; ++i) EXPECT_DOUBLE_EQ(out[i], X[i] + cpg.amplitudes()[i] * std::cos(cpg.phases()[i]));
}

// From the constructor's wave with r = 0, amplitudes growing at different rates must not break the lags
// (the coupling scales with r).
TEST(Cpg, LagsHoldWhileUnevenAmplitudesGrow) {
  Cpg cpg(8, CpgSettings{});
  const std::vector<double> R = {0.05, 0.7, 0.05, 0.7, 0.05, 0.7, 0.05, 0.7};
  cpg.set_table(R, std::vector<double>(8, 0.0));
  double worst = 0.0;
  for (int k = 0; k < 600; ++k) {  // 3 s
    cpg.advance(0.005);
    for (std::size_t i = 0; i + 1 < 8; ++i)
      worst = std::max(worst, std::abs(wrapped(cpg.phases()[i] - cpg.phases()[i + 1]) - 2.0 * kPi / 9.0));
  }
  EXPECT_LT(worst, 1e-9);
}

TEST(Cpg, AmplitudeConvergesCriticallyDampedInAboutHalfASecond) {
  Cpg cpg(1, CpgSettings{});
  cpg.set_table(std::vector<double>{0.5}, std::vector<double>{0.0});
  double peak = 0.0;
  for (int k = 0; k < 100; ++k) {  // 0.5 s
    cpg.advance(0.005);
    peak = std::max(peak, cpg.amplitudes()[0]);
  }
  // Critically damped with a = 20: r(t) = R (1 - (1 + 10 t) e^{-10 t}); at 0.5 s, 0.96 R. No overshoot.
  EXPECT_NEAR(cpg.amplitudes()[0], 0.5 * (1.0 - 6.0 * std::exp(-5.0)), 1e-6);
  EXPECT_LE(peak, 0.5);
}

TEST(Cpg, RejectsBadSettingsAndTables) {
  const auto field_of = [](CpgSettings s) -> std::string {
    try {
      Cpg cpg(8, s);
    } catch (const ConfigError& e) {
      return e.field();
    }
    return "";
  };
  CpgSettings s;
  s.frequency = -1.0;
  EXPECT_EQ(field_of(s), "cpg.frequency");
  s = {};
  s.coupling = std::nan("");
  EXPECT_EQ(field_of(s), "cpg.coupling");
  s = {};
  s.amplitude_gain = 0.0;
  EXPECT_EQ(field_of(s), "cpg.amplitude_gain");
  s = {};
  s.body_waves = INFINITY;
  EXPECT_EQ(field_of(s), "cpg.body_waves");
  EXPECT_THROW(Cpg(0, CpgSettings{}), ConfigError);

  Cpg cpg(8, CpgSettings{});
  EXPECT_THROW(cpg.set_table(std::vector<double>(7, 0.1), std::vector<double>(8, 0.0)), std::invalid_argument);
  EXPECT_THROW(cpg.set_table(std::vector<double>(8, -0.1), std::vector<double>(8, 0.0)), std::invalid_argument);
  EXPECT_THROW(cpg.set_table(std::vector<double>(8, 0.1), std::vector<double>(8, std::nan(""))), std::invalid_argument);
}

TEST(CpgTable, DecodesLogisticAmplitudesAndTanhOffsets) {
  Eigen::VectorXd genes(4);
  genes << 0.0, 2.0, -1.0, 30.0;
  const CpgTable table = decode_cpg_table(genes);
  ASSERT_EQ(table.amplitudes.size(), 2u);
  EXPECT_DOUBLE_EQ(table.amplitudes[0], kPi / 4.0 * 0.5);
  EXPECT_DOUBLE_EQ(table.amplitudes[1], kPi / 4.0 / (1.0 + std::exp(-2.0)));
  EXPECT_DOUBLE_EQ(table.offsets[0], kPi / 6.0 * std::tanh(-1.0));
  EXPECT_NEAR(table.offsets[1], kPi / 6.0, 1e-15);
  // Saturation instead of overflow, and a mirrored offset gene mirrors the offset.
  genes << -1e6, 1e6, 1.0, -30.0;
  const CpgTable saturated = decode_cpg_table(genes, CpgTableRange{1.0, 0.5});
  EXPECT_EQ(saturated.amplitudes[0], 0.0);
  EXPECT_EQ(saturated.amplitudes[1], 1.0);
  EXPECT_EQ(saturated.offsets[0], -decode_cpg_table(-genes, CpgTableRange{1.0, 0.5}).offsets[0]);
  EXPECT_THROW(decode_cpg_table(Eigen::VectorXd::Zero(3)), std::invalid_argument);
  EXPECT_THROW(decode_cpg_table(Eigen::VectorXd::Zero(0)), std::invalid_argument);
  genes[2] = std::nan("");
  EXPECT_THROW(decode_cpg_table(genes), std::invalid_argument);
  try {
    CpgTableRange{-1.0, 0.5}.validate();
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "table.amplitude_max");
  }
}

}  // namespace
}  // namespace compctl
