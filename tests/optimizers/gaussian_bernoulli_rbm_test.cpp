#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/error.hpp>
#include <compctl/optimizers/gaussian_bernoulli_rbm.hpp>
#include <limits>
#include <type_traits>
#include <vector>

namespace compctl {
namespace {

// Every test but the config's runs for both precisions: GaussianBernoulliRbmTest/double.* and /float.*. Where a
// bound is set by rounding, float's is its own (named at the check), double's is as it always was.
template <typename S>
class GaussianBernoulliRbmTest : public ::testing::Test {};
struct PrecisionName {
  template <typename S>
  static std::string GetName(int) {
    return std::is_same_v<S, float> ? "float" : "double";
  }
};
using Precisions = ::testing::Types<double, float>;
TYPED_TEST_SUITE(GaussianBernoulliRbmTest, Precisions, PrecisionName);

template <typename S>
using Rbm = BasicGaussianBernoulliRbm<S>;
template <typename S>
using Mat = Eigen::Matrix<S, Eigen::Dynamic, Eigen::Dynamic>;
template <typename S>
using Vec = Eigen::Matrix<S, Eigen::Dynamic, 1>;

// double's bound, or float's.
template <typename S>
double bound(double for_double, double for_float) {
  return std::is_same_v<S, float> ? for_float : for_double;
}

double sigmoid(double x) { return 1.0 / (1.0 + std::exp(-x)); }
double softplus(double x) { return std::log1p(std::exp(x)); }

// D = 2, H = 2, every number small enough to check by hand below.
template <typename S>
Rbm<S> hand_rbm(bool per_unit, HiddenBiasConvention convention) {
  GaussianBernoulliRbmConfig config;
  config.visible = 2;
  config.hidden = 2;
  config.per_unit_variance = per_unit;
  config.hidden_bias = convention;
  Rbm<S> rbm(config);
  Eigen::MatrixXd w(2, 2);
  w << 0.5, -1.0,  // w_11, w_12
      0.25, 2.0;   // w_21, w_22
  rbm.set_weights(w.cast<S>());
  rbm.set_hidden_bias(Eigen::Vector2d(0.1, -0.2).cast<S>());
  rbm.set_visible_bias(Eigen::Vector2d(1.0, -1.0).cast<S>());
  if (per_unit)
    rbm.set_variance(Eigen::Vector2d(0.5, 2.0).cast<S>());
  else
    rbm.set_variance(Vec<S>::Constant(1, S(0.5)));
  return rbm;
}

TYPED_TEST(GaussianBernoulliRbmTest, ConditionalsMatchHandComputedValues) {
  using S = TypeParam;
  // float: p within 1e-6 (exp in float, and b = 0.1f, -0.2f: relative errors near 1e-7); F within 1e-7 (b's
  // rounding, 1.5e-9 per unit, times the softplus slope).
  const double tol_p = bound<S>(1e-15, 1e-6), tol_f = bound<S>(1e-13, 1e-7);
  const Mat<S> v = Eigen::RowVector2d(2.0, 3.0).cast<S>();
  Mat<S> p;

  // Plain, shared s^2 = 0.5: a_1 = 0.1 + (0.5*2 + 0.25*3)/0.5 = 3.6, a_2 = -0.2 + (-1*2 + 2*3)/0.5 = 7.8.
  hand_rbm<S>(false, HiddenBiasConvention::plain).hidden_probabilities(v, p);
  EXPECT_NEAR(p(0, 0), sigmoid(3.6), tol_p);
  EXPECT_NEAR(p(0, 1), sigmoid(7.8), tol_p);

  // RBM-ES form: a_j = (b_j + sum_i v_i w_ij) / s^2: a_1 = (0.1 + 1.75)/0.5 = 3.7, a_2 = (-0.2 + 4)/0.5 = 7.6.
  hand_rbm<S>(false, HiddenBiasConvention::over_variance).hidden_probabilities(v, p);
  EXPECT_NEAR(p(0, 0), sigmoid(3.7), tol_p);
  EXPECT_NEAR(p(0, 1), sigmoid(7.6), tol_p);

  // Per-unit s^2 = (0.5, 2): a_1 = 0.1 + 0.5*2/0.5 + 0.25*3/2 = 2.475, a_2 = -0.2 - 1*2/0.5 + 2*3/2 = -1.2.
  const Rbm<S> per_unit = hand_rbm<S>(true, HiddenBiasConvention::plain);
  per_unit.hidden_probabilities(v, p);
  EXPECT_NEAR(p(0, 0), sigmoid(2.475), tol_p);
  EXPECT_NEAR(p(0, 1), sigmoid(-1.2), tol_p);

  // E[v | h] = c + W h: h = (1, 0) -> (1.5, -0.75); h = (1, 1) -> (0.5, 1.25).
  Mat<S> h(2, 2);
  h << 1, 0, 1, 1;
  Mat<S> mean;
  per_unit.visible_mean(h, mean);
  EXPECT_DOUBLE_EQ(mean(0, 0), 1.5);
  EXPECT_DOUBLE_EQ(mean(0, 1), -0.75);
  EXPECT_DOUBLE_EQ(mean(1, 0), 0.5);
  EXPECT_DOUBLE_EQ(mean(1, 1), 1.25);

  // F(v) = (2-1)^2/(2*0.5) + (3+1)^2/(2*2) - softplus(2.475) - softplus(-1.2) = 1 + 4 - ...
  EXPECT_NEAR(per_unit.free_energy(v)[0], 5.0 - softplus(2.475) - softplus(-1.2), tol_f);
}

TYPED_TEST(GaussianBernoulliRbmTest, SamplersFollowTheConditionals) {
  using S = TypeParam;
  // Each sampled unit is checked against its conditional: Bernoulli frequencies within 5 binomial standard
  // errors, Gaussian means and variances within 5 standard errors (n = 200000 rows).
  const Rbm<S> rbm = hand_rbm<S>(true, HiddenBiasConvention::plain);
  constexpr int n = 200000;
  Rng rng(7);
  Mat<S> v = Eigen::RowVector2d(0.3, -0.4).cast<S>().replicate(n, 1);
  Mat<S> p, h;
  rbm.hidden_probabilities(v.topRows(1), p);
  rbm.sample_hidden(v, rng, h);
  for (int j = 0; j < 2; ++j) {
    const double freq = h.col(j).template cast<double>().mean(), pj = p(0, j);
    EXPECT_NEAR(freq, pj, 5.0 * std::sqrt(pj * (1 - pj) / n)) << "hidden unit " << j;
  }
  Mat<S> hidden = Mat<S>::Ones(n, 2);
  const Vec<S> extra = Eigen::Vector2d(0.7, 0.0).cast<S>();
  rbm.sample_visible(hidden, rng, v, extra);
  const Eigen::Vector2d expected_mean(0.5, 1.25), expected_var(0.5 + 0.7, 2.0);
  for (int i = 0; i < 2; ++i) {
    const Eigen::VectorXd column = v.col(i).template cast<double>();
    const double mean = column.mean();
    const double var = (column.array() - mean).square().sum() / (n - 1);
    EXPECT_NEAR(mean, expected_mean[i], 5.0 * std::sqrt(expected_var[i] / n)) << "visible unit " << i;
    EXPECT_NEAR(var, expected_var[i], 5.0 * expected_var[i] * std::sqrt(2.0 / n)) << "visible unit " << i;
  }
}

TYPED_TEST(GaussianBernoulliRbmTest, HiddenSamplesFollowTheSigmoidOverItsRange) {
  using S = TypeParam;
  // D = H = 1, w = 1, b = 0, s^2 = 1: the pre-activation is v itself. 20000 draws at each of v = -9 .. 9,
  // the frequency within 5 binomial standard errors of sigmoid(v) (and exactly 0 or 1 at v = -+100, where the
  // sampler's single-precision exp is clamped).
  GaussianBernoulliRbmConfig config;
  Rbm<S> rbm(config);
  rbm.set_weights(Mat<S>::Ones(1, 1));
  constexpr int n = 20000;
  std::vector<double> points;
  for (int a = -9; a <= 9; ++a) points.push_back(a);
  points.push_back(-100.0);
  points.push_back(100.0);
  Mat<S> v(n * static_cast<int>(points.size()), 1), h;
  for (std::size_t k = 0; k < points.size(); ++k)
    v.middleRows(static_cast<Eigen::Index>(k) * n, n).setConstant(static_cast<S>(points[k]));
  Rng rng(13);
  rbm.sample_hidden(v, rng, h);
  for (std::size_t k = 0; k < points.size(); ++k) {
    const double freq = h.middleRows(static_cast<Eigen::Index>(k) * n, n).template cast<double>().mean();
    const double p = sigmoid(points[k]);
    EXPECT_NEAR(freq, p, std::max(5.0 * std::sqrt(p * (1 - p) / n), 1e-12)) << "pre-activation " << points[k];
  }
}

TYPED_TEST(GaussianBernoulliRbmTest, NormalsHaveNormalMomentsAndTail) {
  // fill_standard_normal: the double ziggurat, the float Box-Muller. n = 4e6: the mean within 5/sqrt(n), the
  // variance within 5 sqrt(2/n), and within 5 binomial standard errors the fractions beyond 1 (0.317311), beyond
  // 3.4426 (5.7607e-4: the ziggurat's outer layers) and beyond its tail start R = 4.0388 (5.3708e-5, drawn by
  // its separate tail sampler).
  constexpr int n = 4000000;
  Mat<TypeParam> draws(2000, 2000);
  Rng rng(3);
  fill_standard_normal(rng, draws);
  const Eigen::MatrixXd z = draws.template cast<double>();
  const double mean = z.mean();
  const double var = (z.array() - mean).square().sum() / (n - 1);
  EXPECT_NEAR(mean, 0.0, 5.0 / std::sqrt(n));
  EXPECT_NEAR(var, 1.0, 5.0 * std::sqrt(2.0 / n));
  for (double threshold : {1.0, 3.442619855899, 4.038849846109504}) {
    const double fraction = (z.array().abs() > threshold).cast<double>().sum() / n;
    const double p = std::erfc(threshold / std::sqrt(2.0));
    EXPECT_NEAR(fraction, p, 5.0 * std::sqrt(p * (1 - p) / n)) << "beyond " << threshold;
  }
}

// A D = 3, H = 4 model with clearly non-Gaussian (multimodal) marginal, per-unit or shared variances.
template <typename S>
Rbm<S> moment_rbm(bool per_unit, HiddenBiasConvention convention) {
  GaussianBernoulliRbmConfig config;
  config.visible = 3;
  config.hidden = 4;
  config.per_unit_variance = per_unit;
  config.hidden_bias = convention;
  Rbm<S> rbm(config);
  Eigen::MatrixXd w(3, 4);
  w << 1.2, -0.8, 0.3, 0.0,  //
      0.4, 1.0, -0.9, 0.5,   //
      -0.6, 0.2, 0.7, -1.1;
  rbm.set_weights(w.cast<S>());
  rbm.set_hidden_bias(Eigen::Vector4d(-0.5, 0.3, 0.0, 0.2).cast<S>());
  rbm.set_visible_bias(Eigen::Vector3d(0.5, -0.3, 0.1).cast<S>());
  if (per_unit)
    rbm.set_variance(Eigen::Vector3d(0.6, 1.0, 0.4).cast<S>());
  else
    rbm.set_variance(Vec<S>::Constant(1, S(0.7)));
  return rbm;
}

template <typename S>
void expect_gibbs_moments_match(const Rbm<S>& rbm, std::uint64_t seed) {
  // 256 independent chains x 4000 sweeps after 200 of burn-in. Each chain's time average is one draw; the
  // 256 of them are independent, so their spread gives the standard error of the overall average whatever
  // the autocorrelation. Tolerance: 5 of those standard errors (a false alarm about once in 1.7 million per
  // entry), and the standard errors themselves must be small (< 0.02) so that the check has teeth.
  constexpr int chains = 256, burn_in = 200, sweeps = 4000;
  const int d = rbm.visible();
  Rng rng(seed);
  Mat<S> v = Mat<S>::Zero(chains, d), h;
  for (int s = 0; s < burn_in; ++s) rbm.gibbs_step(v, h, rng);
  const int stats = d + d * (d + 1) / 2;
  Eigen::MatrixXd sums = Eigen::MatrixXd::Zero(chains, stats);
  for (int s = 0; s < sweeps; ++s) {
    rbm.gibbs_step(v, h, rng);
    int k = 0;
    const Eigen::MatrixXd vd = v.template cast<double>();
    for (int i = 0; i < d; ++i) sums.col(k++) += vd.col(i);
    for (int i = 0; i < d; ++i)
      for (int j = i; j < d; ++j) sums.col(k++) += vd.col(i).cwiseProduct(vd.col(j));
  }
  const Eigen::MatrixXd per_chain = sums / sweeps;
  const RbmExactMoments exact = rbm.exact_moments();
  int k = 0;
  auto check = [&](double expected, const std::string& what) {
    const double mean = per_chain.col(k).mean();
    const double se = std::sqrt((per_chain.col(k).array() - mean).square().sum() / (chains - 1) / chains);
    EXPECT_LT(se, 0.02) << what;
    EXPECT_NEAR(mean, expected, 5.0 * se) << what << " (standard error " << se << ")";
    ++k;
  };
  for (int i = 0; i < d; ++i) check(exact.visible_mean[i], "E[v_" + std::to_string(i) + "]");
  for (int i = 0; i < d; ++i)
    for (int j = i; j < d; ++j) {
      std::string what = "E[v_";
      what += std::to_string(i);
      what += " v_";
      what += std::to_string(j);
      what += "]";
      check(exact.visible_second_moment(i, j), what);
    }
}

TYPED_TEST(GaussianBernoulliRbmTest, LongGibbsChainsMatchExactMoments) {
  expect_gibbs_moments_match(moment_rbm<TypeParam>(true, HiddenBiasConvention::plain), 11);
  expect_gibbs_moments_match(moment_rbm<TypeParam>(false, HiddenBiasConvention::over_variance), 12);
}

// log sum_h exp(-E(v, h)) straight from the energy, as written in the header.
template <typename S>
double log_unnormalised(const Rbm<S>& rbm, const Eigen::VectorXd& v) {
  const int d = rbm.visible(), nh = rbm.hidden();
  const bool over = rbm.config().hidden_bias == HiddenBiasConvention::over_variance;
  std::vector<double> terms;
  for (int state = 0; state < (1 << nh); ++state) {
    double e = 0.0;
    for (int i = 0; i < d; ++i) {
      const double s2 = rbm.variance()[i];
      e += (v[i] - rbm.visible_bias()[i]) * (v[i] - rbm.visible_bias()[i]) / (2 * s2);
      for (int j = 0; j < nh; ++j)
        if (state >> j & 1) e -= v[i] * rbm.weights()(i, j) / s2;
    }
    for (int j = 0; j < nh; ++j)
      if (state >> j & 1) e -= rbm.hidden_bias()[j] / (over ? rbm.variance()[0] : 1.0);
    terms.push_back(-e);
  }
  double m = terms[0];
  for (double t : terms) m = std::max(m, t);
  double s = 0.0;
  for (double t : terms) s += std::exp(t - m);
  return m + std::log(s);
}

TYPED_TEST(GaussianBernoulliRbmTest, FreeEnergyAndExactLikelihoodAgreeWithTheEnergy) {
  // The exact quantities are computed in double for both precisions: the same bounds.
  // D = 2: Z = integral of sum_h exp(-E) over the plane, by the trapezoidal rule on [-14, 14]^2 with 561^2
  // points (the integrand is a smooth Gaussian mixture, so the rule's error is far below the 1e-8 asked).
  for (const auto convention : {HiddenBiasConvention::plain, HiddenBiasConvention::over_variance}) {
    const bool per_unit = convention == HiddenBiasConvention::plain;
    const Rbm<TypeParam> rbm = hand_rbm<TypeParam>(per_unit, convention);
    constexpr int n = 561;
    constexpr double lo = -14.0, hi = 14.0, step = (hi - lo) / (n - 1);
    double z = 0.0;
    for (int a = 0; a < n; ++a)
      for (int b = 0; b < n; ++b) {
        const double weight = (a == 0 || a == n - 1 ? 0.5 : 1.0) * (b == 0 || b == n - 1 ? 0.5 : 1.0);
        z += weight * std::exp(log_unnormalised(rbm, Eigen::Vector2d(lo + a * step, lo + b * step)));
      }
    const double log_z_numeric = std::log(z * step * step);
    EXPECT_NEAR(rbm.log_partition(), log_z_numeric, 1e-8);

    Eigen::MatrixXd points(3, 2);
    points << 2.0, 3.0, -1.0, 0.5, 0.0, 0.0;
    const Eigen::VectorXd f = rbm.free_energy(points.cast<TypeParam>());
    const Eigen::VectorXd ll = rbm.log_likelihood(points.cast<TypeParam>());
    for (int r = 0; r < 3; ++r) {
      const Eigen::VectorXd x = points.row(r).transpose();
      EXPECT_NEAR(-f[r], log_unnormalised(rbm, x), 1e-12) << "F(v) = -log sum_h exp(-E(v, h))";
      EXPECT_NEAR(ll[r], log_unnormalised(rbm, x) - log_z_numeric, 1e-8) << "log p(v) = -F(v) - log Z";
    }
  }
}

// 600 points in 2-D: a mixture of three Gaussians (sd 0.4) or, unimodal, N((1, -1), diag(0.3, 2)).
Eigen::MatrixXd make_data(Rng& rng, bool mixture) {
  const Eigen::Vector2d centres[3] = {{-2.0, 0.0}, {2.0, 1.0}, {0.0, -2.0}};
  Eigen::MatrixXd data(600, 2);
  for (int r = 0; r < 600; ++r) {
    if (mixture) {
      data(r, 0) = centres[r % 3][0] + 0.4 * rng.normal();
      data(r, 1) = centres[r % 3][1] + 0.4 * rng.normal();
    } else {
      data(r, 0) = 1.0 + std::sqrt(0.3) * rng.normal();
      data(r, 1) = -1.0 + std::sqrt(2.0) * rng.normal();
    }
  }
  return data;
}

// Mean log-likelihood of the maximum-likelihood Gaussian with diagonal covariance: -0.5 sum_i log(2 pi e var_i).
double diagonal_gaussian_log_likelihood(const Eigen::MatrixXd& data, Eigen::RowVector2d& var) {
  const Eigen::RowVector2d mean = data.colwise().mean();
  var = (data.rowwise() - mean).array().square().colwise().mean();
  return -0.5 * (std::log(2 * M_PI * M_E * var[0]) + std::log(2 * M_PI * M_E * var[1]));
}

template <typename S>
double train(Rbm<S>& rbm, const Eigen::MatrixXd& data_double, const CdSettings& cd, int epochs, Rng& rng) {
  const Mat<S> data = data_double.cast<S>();
  for (int e = 0; e < epochs; ++e)
    for (int start = 0; start < data.rows(); start += 50) rbm.cd_update(data.middleRows(start, 50), cd, rng);
  return rbm.log_likelihood(data).mean();
}

TYPED_TEST(GaussianBernoulliRbmTest, CdTrainingRaisesTheExactLogLikelihood) {
  // Mixture data, fixed shared variance 0.25, H = 6, CD-1 (lr 0.05, momentum 0.5, 200 epochs of 12 batches):
  // measured -9.40 -> -2.53 nats per point; the best diagonal Gaussian gets -3.62 and the true mixture about
  // -2.2. Asserted: a gain of more than 1 nat, and beating the Gaussian by more than 0.5 nat.
  Rng rng(5);
  const Eigen::MatrixXd data = make_data(rng, true);
  Eigen::RowVector2d var;
  const double gaussian_ll = diagonal_gaussian_log_likelihood(data, var);
  CdSettings cd;
  cd.learning_rate = 0.05;
  cd.momentum = 0.5;
  GaussianBernoulliRbmConfig config;
  config.visible = 2;
  config.hidden = 6;
  config.variance = 0.25;
  Rbm<TypeParam> rbm(config);
  rbm.initialize(rng, 0.1);
  const double before = rbm.log_likelihood(data.cast<TypeParam>()).mean();
  const double after = train(rbm, data, cd, 200, rng);
  EXPECT_GT(after, before + 1.0);
  EXPECT_GT(after, gaussian_ll + 0.5);
}

TYPED_TEST(GaussianBernoulliRbmTest, CdLearnsPerUnitVariances) {
  // Unimodal data, per-unit variances learned from 1 (lr 0.02, momentum 0.5, 200 epochs): measured variances
  // (0.35, 1.93) against sample variances of about (0.3, 2.0), log-likelihood at the Gaussian optimum.
  // Asserted: each variance within 20% of the sample variance, the log-likelihood risen and within 0.02 nat of
  // the maximum-likelihood Gaussian's. (On the mixture data, CD-1 with learned variances sharpens spurious
  // modes that its chains never visit: the variances fit, the likelihood does not; not asserted.)
  Rng rng(5);
  const Eigen::MatrixXd data = make_data(rng, false);
  Eigen::RowVector2d var;
  const double gaussian_ll = diagonal_gaussian_log_likelihood(data, var);
  CdSettings cd;
  cd.learning_rate = 0.02;
  cd.momentum = 0.5;
  GaussianBernoulliRbmConfig config;
  config.visible = 2;
  config.hidden = 6;
  config.variance = 1.0;
  config.learn_variance = true;
  config.per_unit_variance = true;
  Rbm<TypeParam> rbm(config);
  rbm.initialize(rng, 0.1);
  const double before = rbm.log_likelihood(data.cast<TypeParam>()).mean();
  const double after = train(rbm, data, cd, 200, rng);
  EXPECT_GT(after, before);
  EXPECT_GT(after, gaussian_ll - 0.02);
  for (int i = 0; i < 2; ++i) EXPECT_NEAR(rbm.variance()[i] / var[i], 1.0, 0.2) << "unit " << i;
}

TYPED_TEST(GaussianBernoulliRbmTest, NonFiniteValuesAreErrorsThatNameTheUpdate) {
  using S = TypeParam;
  Rng rng(1);
  GaussianBernoulliRbmConfig config;
  config.visible = 2;
  config.hidden = 3;
  Rbm<S> rbm(config);
  rbm.initialize(rng, 0.1);
  CdSettings cd;
  const Mat<S> good = Mat<S>::Constant(4, 2, S(0.5));
  rbm.cd_update(good, cd, rng);
  rbm.cd_update(good, cd, rng);
  const Rbm<S> before = rbm;

  // A NaN in the data: rejected with the row, nothing changed.
  Mat<S> bad = good;
  bad(2, 1) = std::nan("");
  try {
    rbm.cd_update(bad, cd, rng);
    FAIL() << "a NaN in the data was accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("update 3"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("data row 2"), std::string::npos) << e.what();
  }

  // An update that overflows W: reported as update 3, parameter W; the RBM keeps its earlier values.
  CdSettings huge = cd;
  huge.learning_rate = 1e300;
  try {
    rbm.cd_update(Mat<S>::Constant(4, 2, S(1e20)), huge, rng);
    FAIL() << "an overflowing update was accepted";
  } catch (const RbmNumericalError& e) {
    EXPECT_EQ(e.update(), 3u);
    EXPECT_EQ(e.parameter(), "W");
    EXPECT_NE(std::string(e.what()).find("CD-1 update 3 would make W non-finite"), std::string::npos) << e.what();
  }
  EXPECT_EQ(rbm.weights(), before.weights());
  EXPECT_EQ(rbm.updates(), 2u);

  // A gradient that overflows (data near the type's limit, 1e308 or 1e38): named as the gradient.
  try {
    rbm.cd_update(Mat<S>::Constant(4, 2, static_cast<S>(bound<S>(1e308, 1e38))), cd, rng);
    FAIL() << "an infinite gradient was accepted";
  } catch (const RbmNumericalError& e) {
    EXPECT_EQ(e.parameter(), "gradient of W") << e.what();
  }

  // Setters refuse non-finite values, naming the field.
  Mat<S> w = rbm.weights();
  w(1, 2) = INFINITY;
  try {
    rbm.set_weights(w);
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "gaussian-bernoulli-rbm.weights");
  }
}

TYPED_TEST(GaussianBernoulliRbmTest, ExactQuantitiesRefuseLargeHiddenLayers) {
  GaussianBernoulliRbmConfig config;
  config.visible = 2;
  config.hidden = Rbm<TypeParam>::kMaxExactHidden + 1;
  const Rbm<TypeParam> rbm(config);
  EXPECT_THROW(rbm.log_partition(), std::domain_error);
  EXPECT_THROW(rbm.log_likelihood(Mat<TypeParam>::Zero(1, 2)), std::domain_error);
  EXPECT_THROW(rbm.exact_moments(), std::domain_error);
  try {
    rbm.log_partition();
  } catch (const std::domain_error& e) {
    EXPECT_NE(std::string(e.what()).find("H = 21 > 20"), std::string::npos) << e.what();
  }
}

TEST(GaussianBernoulliRbm, InvalidConfigAndSettingsNameTheField) {
  auto field_of = [](auto&& make) {
    try {
      make();
    } catch (const ConfigError& e) {
      return e.field();
    }
    return std::string("no error");
  };
  EXPECT_EQ(field_of([] { GaussianBernoulliRbmConfig::from_json({{"hidden", 0}}); }), "gaussian-bernoulli-rbm.hidden");
  EXPECT_EQ(field_of([] {
              GaussianBernoulliRbmConfig::from_json({{"variance", -1.0}});
            }),
            "gaussian-bernoulli-rbm.variance");
  EXPECT_EQ(field_of([] {
              GaussianBernoulliRbmConfig::from_json({{"hidden_bias", "sideways"}});
            }),
            "gaussian-bernoulli-rbm.hidden_bias");
  EXPECT_EQ(field_of([] {
              GaussianBernoulliRbmConfig::from_json({{"per_unit_variance", true}, {"hidden_bias", "over-variance"}});
            }),
            "gaussian-bernoulli-rbm.hidden_bias");
  EXPECT_EQ(field_of([] { GaussianBernoulliRbmConfig::from_json({{"hiden", 3}}); }), "gaussian-bernoulli-rbm.hiden");
  EXPECT_EQ(field_of([] { CdSettings{.momentum = 1.0}.validate(); }), "cd.momentum");
  EXPECT_EQ(field_of([] { CdSettings{.steps = 0}.validate(); }), "cd.steps");
}

TYPED_TEST(GaussianBernoulliRbmTest, JsonRoundTripContinuesExactly) {
  using S = TypeParam;
  Rng rng(9);
  GaussianBernoulliRbmConfig config;
  config.visible = 3;
  config.hidden = 5;
  config.per_unit_variance = true;
  config.learn_variance = true;
  Rbm<S> a(config);
  a.initialize(rng, 0.3);
  CdSettings cd;
  cd.momentum = 0.9;
  const Mat<S> data = (Eigen::MatrixXd::Constant(6, 3, 0.2) + 0.1 * Eigen::MatrixXd::Identity(6, 3)).cast<S>();
  a.cd_update(data, cd, rng);
  Rbm<S> b = Rbm<S>::from_json(nlohmann::json::parse(a.to_json().dump()));
  Rng ra = rng, rb = rng;
  a.cd_update(data, cd, ra);
  b.cd_update(data, cd, rb);
  EXPECT_EQ(a.weights(), b.weights());
  EXPECT_EQ(a.variance(), b.variance());
  Mat<S> va = data, vb = data, h;
  a.gibbs_step(va, h, ra);
  b.gibbs_step(vb, h, rb);
  EXPECT_EQ(va, vb);
  EXPECT_EQ(ra, rb);
}

TEST(GaussianBernoulliRbm, StateOfTheOtherPrecisionIsRefused) {
  GaussianBernoulliRbmConfig config;
  config.visible = 2;
  config.hidden = 3;
  const nlohmann::json double_state = GaussianBernoulliRbm(config).to_json();
  const nlohmann::json float_state = GaussianBernoulliRbmFloat(config).to_json();
  EXPECT_FALSE(double_state.contains("precision"));  // a double state is what it was before the float variant
  EXPECT_EQ(float_state.at("precision"), "float");
  auto message = [](auto&& load) {
    try {
      load();
    } catch (const StateError& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_NE(
      message([&] { GaussianBernoulliRbm::from_json(float_state); }).find("in float precision, this one in double"),
      std::string::npos);
  EXPECT_NE(message([&] {
              GaussianBernoulliRbmFloat::from_json(double_state);
            }).find("in double precision, this one in float"),
            std::string::npos);
  nlohmann::json odd = float_state;
  odd["precision"] = "half";
  EXPECT_NE(message([&] { GaussianBernoulliRbmFloat::from_json(odd); }).find("'precision' = \"half\""),
            std::string::npos);
}

}  // namespace
}  // namespace compctl
