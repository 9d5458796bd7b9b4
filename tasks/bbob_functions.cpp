#include "bbob_functions.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <numeric>
#include <stdexcept>

namespace compctl {
namespace {

constexpr int kMaxDimension = 44;  // COCO's bbob2009_compute_rotation needs n * n < 2000
constexpr double kTwoPi = 2.0 * std::numbers::pi;
using Buffer = std::array<double, kMaxDimension>;

// The exponent i / (n - 1) that scales coordinate i in most definitions.
double ramp(int i, int n) { return static_cast<double>(i) / (static_cast<double>(n) - 1.0); }

// COCO rounds with floor(x + 0.5) (halves up), not std::round (halves away from zero).
double round_half_up(double x) { return std::floor(x + 0.5); }

// A random orthogonal matrix: Gram-Schmidt on the columns of a Gaussian matrix whose entries are read
// column by column from bbob_gauss (COCO's bbob2009_compute_rotation). Row-major result.
std::vector<double> rotation(long seed, int n) {
  const auto g = bbob_gauss(static_cast<std::size_t>(n) * static_cast<std::size_t>(n), seed);
  std::vector<double> b(static_cast<std::size_t>(n * n));
  auto at = [&](int row, int col) -> double& { return b[static_cast<std::size_t>(row * n + col)]; };
  for (int row = 0; row < n; ++row)
    for (int col = 0; col < n; ++col) at(row, col) = g[static_cast<std::size_t>(col * n + row)];
  for (int i = 0; i < n; ++i) {
    for (int j = 0; j < i; ++j) {
      double dot = 0.0;
      for (int k = 0; k < n; ++k) dot += at(k, i) * at(k, j);
      for (int k = 0; k < n; ++k) at(k, i) -= dot * at(k, j);
    }
    double norm2 = 0.0;
    for (int k = 0; k < n; ++k) norm2 += at(k, i) * at(k, i);
    const double norm = std::sqrt(norm2);
    for (int k = 0; k < n; ++k) at(k, i) /= norm;
  }
  return b;
}

// left * diag(base^(k / (n - 1))) * right, summed over k in order (as COCO builds Q Lambda R).
std::vector<double> product_with_scaling(const std::vector<double>& left, double base, const std::vector<double>& right,
                                         int n) {
  std::vector<double> m(static_cast<std::size_t>(n * n), 0.0);
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      double sum = 0.0;
      for (int k = 0; k < n; ++k)
        sum += left[static_cast<std::size_t>(i * n + k)] * std::pow(base, ramp(k, n)) *
               right[static_cast<std::size_t>(k * n + j)];
      m[static_cast<std::size_t>(i * n + j)] = sum;
    }
  return m;
}

// The random optimum of most functions: uniform on [-4, 4) in steps of 8e-4, never exactly 0.
std::vector<double> random_x_opt(long seed, int n) {
  auto x = bbob_uniform(static_cast<std::size_t>(n), seed);
  for (double& v : x) {
    v = 8.0 * std::floor(1e4 * v) / 1e4 - 4.0;
    if (v == 0.0) v = -1e-5;
  }
  return x;
}

// The nominal optimal value: a ratio of two normals, rounded to 2 decimals, clipped to [-1000, 1000].
double nominal_f_opt(int function, int instance) {
  const long base = function == 4 ? 3 : function == 18 ? 17 : function;
  const long seed = base + 10000L * instance;
  const double numerator = bbob_gauss(1, seed)[0];
  const double denominator = bbob_gauss(1, seed + 1)[0];
  const double f = round_half_up(100.0 * 100.0 * numerator / denominator) / 100.0;
  return std::min(1000.0, std::max(-1000.0, f));
}

// y = offset + M x, summed in column order.
void apply(const std::vector<double>& m, const double* x, double* y, int n, double offset = 0.0) {
  for (int i = 0; i < n; ++i) {
    double sum = offset;
    for (int j = 0; j < n; ++j) sum += x[j] * m[static_cast<std::size_t>(i * n + j)];
    y[i] = sum;
  }
}

// T_osz, the oscillation of one value (also applied to function values in f6 and f21/f22).
double oscillate(double x) {
  if (x > 0.0) {
    const double t = std::log(x) / 0.1;
    return std::pow(std::exp(t + 0.49 * (std::sin(t) + std::sin(0.79 * t))), 0.1);
  }
  if (x < 0.0) {
    const double t = std::log(-x) / 0.1;
    return -std::pow(std::exp(t + 0.49 * (std::sin(0.55 * t) + std::sin(0.31 * t))), 0.1);
  }
  return 0.0;
}

void oscillate(double* x, int n) {
  for (int i = 0; i < n; ++i) x[i] = oscillate(x[i]);
}

// T_asy^beta.
void asymmetric(double* x, int n, double beta) {
  for (int i = 0; i < n; ++i)
    if (x[i] > 0.0)
      x[i] = std::pow(x[i], 1.0 + beta * static_cast<double>(i) / (static_cast<double>(n) - 1.0) * std::sqrt(x[i]));
}

// f_pen: the squared excess over the box [-5, 5]^n (or [-bound, bound]^n).
double penalty(const double* x, int n, double bound = 5.0) {
  double sum = 0.0;
  for (int i = 0; i < n; ++i) {
    const double excess = std::fabs(x[i]) - bound;
    if (excess > 0.0) sum += excess * excess;
  }
  return sum;
}

double ellipsoid(const double* z, int n) {
  double sum = z[0] * z[0];
  for (int i = 1; i < n; ++i) sum += std::pow(1.0e6, ramp(i, n)) * z[i] * z[i];
  return sum;
}

double rastrigin(const double* z, int n) {
  double cosines = 0.0, squares = 0.0;
  for (int i = 0; i < n; ++i) {
    cosines += std::cos(kTwoPi * z[i]);
    squares += z[i] * z[i];
  }
  return 10.0 * (static_cast<double>(n) - cosines) + squares;
}

double rosenbrock(const double* z, int n) {
  double sum = 0.0;
  for (int i = 0; i + 1 < n; ++i) {
    const double a = z[i] * z[i] - z[i + 1];
    const double b = z[i] - 1.0;
    sum += 100.0 * a * a + b * b;
  }
  return sum;
}

// Indices 0..count-1 ordered by their uniforms (the random permutations of Gallagher's functions).
std::vector<std::size_t> ranks(const std::vector<double>& values, std::size_t count) {
  std::vector<std::size_t> order(count);
  std::iota(order.begin(), order.end(), std::size_t{0});
  std::sort(order.begin(), order.end(), [&](std::size_t a, std::size_t b) { return values[a] < values[b]; });
  return order;
}

constexpr const char* kNames[] = {"sphere",
                                  "ellipsoid",
                                  "rastrigin",
                                  "bueche-rastrigin",
                                  "linear-slope",
                                  "attractive-sector",
                                  "step-ellipsoid",
                                  "rosenbrock",
                                  "rosenbrock-rotated",
                                  "ellipsoid-rotated",
                                  "discus",
                                  "bent-cigar",
                                  "sharp-ridge",
                                  "different-powers",
                                  "rastrigin-rotated",
                                  "weierstrass",
                                  "schaffers-f7",
                                  "schaffers-f7-ill-conditioned",
                                  "griewank-rosenbrock",
                                  "schwefel",
                                  "gallagher-101-peaks",
                                  "gallagher-21-peaks",
                                  "katsuura",
                                  "lunacek-bi-rastrigin"};

constexpr double kSchwefelOptimum = 4.2096874637;  // 2 |x_opt| of f20's definition

}  // namespace

std::vector<double> bbob_uniform(std::size_t n, long seed) {
  // Park-Miller minimal standard generator behind a 32-entry shuffle table (Numerical Recipes' ran1).
  if (seed < 0) seed = -seed;
  if (seed < 1) seed = 1;
  long state = seed;
  auto step = [&state] {
    const long quotient = state / 127773;
    state = 16807 * (state - quotient * 127773) - 2836 * quotient;
    if (state < 0) state += 2147483647;
  };
  std::array<long, 32> table{};
  for (int i = 39; i >= 0; --i) {
    step();
    if (i < 32) table[static_cast<std::size_t>(i)] = state;
  }
  long last = table[0];
  std::vector<double> r(n);
  for (std::size_t i = 0; i < n; ++i) {
    step();
    const auto slot = static_cast<std::size_t>(last / 67108865);
    last = table[slot];
    table[slot] = state;
    r[i] = static_cast<double>(last) / 2.147483647e9;
    if (r[i] == 0.0) r[i] = 1e-99;
  }
  return r;
}

std::vector<double> bbob_gauss(std::size_t n, long seed) {
  const auto u = bbob_uniform(2 * n, seed);
  std::vector<double> g(n);
  for (std::size_t i = 0; i < n; ++i) {
    g[i] = std::sqrt(-2.0 * std::log(u[i])) * std::cos(kTwoPi * u[n + i]);
    if (g[i] == 0.0) g[i] = 1e-99;
  }
  return g;
}

int BbobFunction::group_of(int function) {
  if (function <= 5) return 1;
  if (function <= 9) return 2;
  if (function <= 14) return 3;
  if (function <= 19) return 4;
  return 5;
}

const char* BbobFunction::name_of(int function) {
  if (function < 1 || function > 24) return "unknown";
  return kNames[function - 1];
}

std::string BbobFunction::id() const {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "bbob_f%03d_i%02d_d%02d", function_, instance_, n_);
  return buffer;
}

BbobFunction::BbobFunction(int function, int dimension, int instance)
    : function_(function), n_(dimension), instance_(instance) {
  if (function < 1 || function > 24)
    throw std::invalid_argument("bbob: function " + std::to_string(function) + " is not 1..24");
  if (dimension < 2 || dimension > kMaxDimension)
    throw std::invalid_argument("bbob: dimension " + std::to_string(dimension) + " is not 2.." +
                                std::to_string(kMaxDimension));
  if (instance < 1 || instance > 100000)
    throw std::invalid_argument("bbob: instance " + std::to_string(instance) + " is not 1..100000");

  const int n = n_;
  const long seed = function + 10000L * instance;
  f_shift_ = nominal_f_opt(function, instance);
  shift_ = random_x_opt(seed, n);
  auto rotation_a = [&] { return rotation(seed + 1000000, n); };  // COCO's rot1
  auto rotation_b = [&] { return rotation(seed, n); };            // COCO's rot2

  switch (function) {
    case 4:
      shift_ = random_x_opt(3 + 10000L * instance, n);
      for (int i = 0; i < n; i += 2)
        shift_[static_cast<std::size_t>(i)] = std::fabs(shift_[static_cast<std::size_t>(i)]);
      break;
    case 5:
      for (double& v : shift_) v = v < 0.0 ? -5.0 : 5.0;
      break;
    case 6:
    case 13:
      first_ = product_with_scaling(rotation_a(), std::sqrt(10.0), rotation_b(), n);
      break;
    case 7: {
      first_ = rotation_b();
      for (int i = 0; i < n; ++i) {
        const double scale = std::sqrt(std::pow(100.0 / 10.0, static_cast<double>(i) / static_cast<double>(n - 1)));
        for (int j = 0; j < n; ++j)
          first_[static_cast<std::size_t>(i * n + j)] = scale * first_[static_cast<std::size_t>(i * n + j)];
      }
      second_ = rotation_a();
      break;
    }
    case 8:
      for (double& v : shift_) v *= 0.75;
      break;
    case 9:
    case 19: {
      const double factor = std::max(1.0, std::sqrt(static_cast<double>(n)) / 8.0);
      const auto r = rotation_b();
      first_ = r;
      for (double& v : first_) v *= factor;
      // The optimum solves factor R x + 1/2 = 1: x = R^T (1/2, ..., 1/2) / factor.
      shift_.assign(static_cast<std::size_t>(n), 0.0);
      for (int col = 0; col < n; ++col) {
        for (int row = 0; row < n; ++row)
          shift_[static_cast<std::size_t>(col)] += r[static_cast<std::size_t>(row * n + col)];
        shift_[static_cast<std::size_t>(col)] /= 2.0 * factor;
      }
      break;
    }
    case 10:
    case 11:
    case 14:
      first_ = rotation_a();
      break;
    case 12:
      shift_ = random_x_opt(seed + 1000000, n);
      first_ = rotation_a();
      break;
    case 15:
      first_ = rotation_a();
      second_ = product_with_scaling(first_, std::sqrt(10.0), rotation_b(), n);
      break;
    case 16:
      first_ = rotation_a();
      second_ = product_with_scaling(first_, 1.0 / std::sqrt(100.0), rotation_b(), n);
      break;
    case 17:
    case 18: {
      const double condition = function == 17 ? 10.0 : 1000.0;
      const long s = function == 17 ? seed : 17 + 10000L * instance;
      shift_ = random_x_opt(s, n);
      first_ = rotation(s + 1000000, n);
      second_ = rotation(s, n);
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          second_[static_cast<std::size_t>(i * n + j)] *= std::pow(std::sqrt(condition), ramp(i, n));
      break;
    }
    case 20: {
      const auto u = bbob_uniform(static_cast<std::size_t>(n), seed);
      sign_.resize(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) {
        sign_[static_cast<std::size_t>(i)] = u[static_cast<std::size_t>(i)] - 0.5 < 0.0 ? -1.0 : 1.0;
        // COCO's best parameter uses 4.2096874633, its definition 4.2096874637: f(x_opt) differs from the
        // nominal f_opt in the last digits, and COCO reports f(x_opt).
        shift_[static_cast<std::size_t>(i)] = sign_[static_cast<std::size_t>(i)] * 0.5 * 4.2096874633;
      }
      break;
    }
    case 21:
    case 22: {
      peaks_ = function == 21 ? 101 : 21;
      const double max_condition = 1000.0;
      const double first_condition = function == 21 ? std::sqrt(1000.0) : 1000.0;
      const double b = function == 21 ? 10.0 : 9.8;
      const double c = function == 21 ? 5.0 : 4.9;
      const auto peaks = static_cast<std::size_t>(peaks_);
      first_ = rotation_b();
      const auto order = ranks(bbob_uniform(peaks - 1, seed), peaks - 1);
      std::vector<double> condition(peaks);
      peak_height_.assign(peaks, 10.0);
      condition[0] = first_condition;
      for (std::size_t i = 1; i < peaks; ++i) {
        condition[i] = std::pow(max_condition, static_cast<double>(order[i - 1]) / static_cast<double>(peaks - 2));
        peak_height_[i] = static_cast<double>(i - 1) / static_cast<double>(peaks - 2) * (9.1 - 1.1) + 1.1;
      }
      peak_scale_.assign(peaks * static_cast<std::size_t>(n), 0.0);
      for (std::size_t i = 0; i < peaks; ++i) {
        const auto axis_order = ranks(bbob_uniform(static_cast<std::size_t>(n), seed + static_cast<long>(1000 * i)),
                                      static_cast<std::size_t>(n));
        for (int j = 0; j < n; ++j)
          peak_scale_[i * static_cast<std::size_t>(n) + static_cast<std::size_t>(j)] =
              std::pow(condition[i],
                       static_cast<double>(axis_order[static_cast<std::size_t>(j)]) / static_cast<double>(n - 1) - 0.5);
      }
      const auto u = bbob_uniform(static_cast<std::size_t>(n) * peaks, seed);
      peak_position_.assign(static_cast<std::size_t>(n) * peaks, 0.0);
      for (int i = 0; i < n; ++i) {
        shift_[static_cast<std::size_t>(i)] = 0.8 * (b * u[static_cast<std::size_t>(i)] - c);
        for (std::size_t j = 0; j < peaks; ++j) {
          double sum = 0.0;
          for (int k = 0; k < n; ++k)
            sum += first_[static_cast<std::size_t>(i * n + k)] *
                   (b * u[j * static_cast<std::size_t>(n) + static_cast<std::size_t>(k)] - c);
          if (j == 0) sum *= 0.8;
          peak_position_[static_cast<std::size_t>(i) * peaks + j] = sum;
        }
      }
      break;
    }
    case 23:
      first_ = product_with_scaling(rotation_a(), std::sqrt(100.0), rotation_b(), n);
      break;
    case 24: {
      const auto g = bbob_gauss(static_cast<std::size_t>(n), seed);
      sign_.resize(static_cast<std::size_t>(n));
      for (int i = 0; i < n; ++i) {
        sign_[static_cast<std::size_t>(i)] = g[static_cast<std::size_t>(i)] < 0.0 ? -1.0 : 1.0;
        shift_[static_cast<std::size_t>(i)] = sign_[static_cast<std::size_t>(i)] * 0.5 * 2.5;
      }
      first_ = rotation_b();
      for (int i = 0; i < n; ++i)
        for (int j = 0; j < n; ++j)
          first_[static_cast<std::size_t>(i * n + j)] =
              std::pow(std::sqrt(100.0), ramp(i, n)) * first_[static_cast<std::size_t>(i * n + j)];
      second_ = rotation_a();
      break;
    }
    default:
      break;
  }
  x_opt_ = shift_;
  f_opt_ = (*this)(x_opt_.data());
}

double BbobFunction::operator()(const double* x) const {
  const int n = n_;
  Buffer z{}, t{};
  const double* xopt = shift_.data();
  auto shifted = [&](double* out) {
    for (int i = 0; i < n; ++i) out[i] = x[i] - xopt[i];
  };
  double f = 0.0;
  switch (function_) {
    case 1:
      shifted(z.data());
      for (int i = 0; i < n; ++i) f += z[i] * z[i];
      return f + f_shift_;
    case 2:
      shifted(z.data());
      oscillate(z.data(), n);
      return ellipsoid(z.data(), n) + f_shift_;
    case 3:
      shifted(z.data());
      oscillate(z.data(), n);
      asymmetric(z.data(), n, 0.2);
      for (int i = 0; i < n; ++i) z[i] = std::pow(10.0, 0.5 * ramp(i, n)) * z[i];
      return rastrigin(z.data(), n) + f_shift_;
    case 4: {
      shifted(z.data());
      oscillate(z.data(), n);
      for (int i = 0; i < n; ++i) {
        double factor = std::pow(std::sqrt(10.0), ramp(i, n));
        if (z[i] > 0.0 && i % 2 == 0) factor *= 10.0;
        z[i] = factor * z[i];
      }
      return (rastrigin(z.data(), n) + f_shift_) + 100.0 * penalty(x, n);
    }
    case 5:
      for (int i = 0; i < n; ++i) {
        const double magnitude = std::pow(std::sqrt(100.0), ramp(i, n));
        const double s = xopt[i] > 0.0 ? magnitude : -magnitude;
        // Beyond the optimum (outside the box) the slope is flat.
        f += x[i] * xopt[i] < 25.0 ? 5.0 * std::fabs(s) - s * x[i] : 5.0 * std::fabs(s) - s * xopt[i];
      }
      return f + f_shift_;
    case 6:
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      for (int i = 0; i < n; ++i) f += xopt[i] * z[i] > 0.0 ? 100.0 * 100.0 * z[i] * z[i] : z[i] * z[i];
      return std::pow(oscillate(f), 0.9) + f_shift_;
    case 7: {
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      const double first_coordinate = z[0];
      for (int i = 0; i < n; ++i)
        z[i] = std::fabs(z[i]) > 0.5 ? round_half_up(z[i]) : round_half_up(10.0 * z[i]) / 10.0;
      apply(second_, z.data(), t.data(), n);
      for (int i = 0; i < n; ++i) f += std::pow(100.0, ramp(i, n)) * t[i] * t[i];
      return 0.1 * std::max(std::fabs(first_coordinate) * 1.0e-4, f) + penalty(x, n) + f_shift_;
    }
    case 8: {
      const double factor = std::max(1.0, std::sqrt(static_cast<double>(n)) / 8.0);
      for (int i = 0; i < n; ++i) z[i] = factor * (x[i] - xopt[i]) + 1.0;
      return rosenbrock(z.data(), n) + f_shift_;
    }
    case 9:
      apply(first_, x, z.data(), n, 0.5);
      return rosenbrock(z.data(), n) + f_shift_;
    case 10:
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      oscillate(z.data(), n);
      return ellipsoid(z.data(), n) + f_shift_;
    case 11:
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      oscillate(z.data(), n);
      f = 1.0e6 * z[0] * z[0];
      for (int i = 1; i < n; ++i) f += z[i] * z[i];
      return f + f_shift_;
    case 12:
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      asymmetric(z.data(), n, 0.5);
      apply(first_, z.data(), t.data(), n);
      f = t[0] * t[0];
      for (int i = 1; i < n; ++i) f += 1.0e6 * t[i] * t[i];
      return f + f_shift_;
    case 13:
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      for (int i = 1; i < n; ++i) f += z[i] * z[i];
      f = 100.0 * std::sqrt(f / 1.0);
      f += z[0] * z[0] / 1.0;
      return f + f_shift_;
    case 14:
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      for (int i = 0; i < n; ++i)
        f += std::pow(std::fabs(z[i]), 2.0 + 4.0 * static_cast<double>(i) / (static_cast<double>(n) - 1.0));
      return std::sqrt(f) + f_shift_;
    case 15:
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      oscillate(z.data(), n);
      asymmetric(z.data(), n, 0.2);
      apply(second_, z.data(), t.data(), n);
      return rastrigin(t.data(), n) + f_shift_;
    case 16: {
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      oscillate(z.data(), n);
      apply(second_, z.data(), t.data(), n);
      double f0 = 0.0;
      for (int k = 0; k < 12; ++k) f0 += std::pow(0.5, k) * std::cos(2.0 * std::numbers::pi * std::pow(3.0, k) * 0.5);
      for (int i = 0; i < n; ++i)
        for (int k = 0; k < 12; ++k)
          f += std::cos(2.0 * std::numbers::pi * (t[i] + 0.5) * std::pow(3.0, k)) * std::pow(0.5, k);
      return (10.0 * std::pow(f / static_cast<double>(n) - f0, 3.0) + f_shift_) +
             10.0 / static_cast<double>(n) * penalty(x, n);
    }
    case 17:
    case 18:
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      asymmetric(z.data(), n, 0.5);
      apply(second_, z.data(), t.data(), n);
      for (int i = 0; i + 1 < n; ++i) {
        const double s = t[i] * t[i] + t[i + 1] * t[i + 1];
        f += std::pow(s, 0.25) * (1.0 + std::pow(std::sin(50.0 * std::pow(s, 0.1)), 2.0));
      }
      return (std::pow(f / (static_cast<double>(n) - 1.0), 2.0) + f_shift_) + 10.0 * penalty(x, n);
    case 19:
      apply(first_, x, z.data(), n, 0.5);
      for (int i = 0; i + 1 < n; ++i) {
        const double a = z[i] * z[i] - z[i + 1];
        const double b = 1.0 - z[i];
        const double s = 100.0 * a * a + b * b;
        f += s / 4000.0 - std::cos(s);
      }
      return 10.0 + 10.0 * f / static_cast<double>(n - 1) + f_shift_;
    case 20: {
      for (int i = 0; i < n; ++i) t[i] = 2.0 * (sign_[static_cast<std::size_t>(i)] < 0.0 ? -x[i] : x[i]);
      z[0] = t[0];
      for (int i = 1; i < n; ++i) z[i] = t[i] + 0.25 * (t[i - 1] - kSchwefelOptimum);
      for (int i = 0; i < n; ++i)
        z[i] = 100.0 * ((z[i] - kSchwefelOptimum) * std::pow(std::sqrt(10.0), ramp(i, n)) + kSchwefelOptimum);
      double sum = 0.0;
      for (int i = 0; i < n; ++i) sum += z[i] * std::sin(std::sqrt(std::fabs(z[i])));
      return 0.01 * (penalty(z.data(), n, 500.0) + 418.9828872724339 - sum / static_cast<double>(n)) + f_shift_;
    }
    case 21:
    case 22: {
      apply(first_, x, t.data(), n);
      const auto peaks = static_cast<std::size_t>(peaks_);
      const double factor = -0.5 / static_cast<double>(n);
      double best = 0.0;
      for (std::size_t i = 0; i < peaks; ++i) {
        double sum = 0.0;
        for (int j = 0; j < n; ++j) {
          const double d = t[j] - peak_position_[static_cast<std::size_t>(j) * peaks + i];
          sum += peak_scale_[i * static_cast<std::size_t>(n) + static_cast<std::size_t>(j)] * d * d;
        }
        best = std::max(best, peak_height_[i] * std::exp(factor * sum));
      }
      const double g = oscillate(10.0 - best);
      return (g * g + penalty(x, n)) + f_shift_;
    }
    case 23: {
      shifted(t.data());
      apply(first_, t.data(), z.data(), n);
      double product = 1.0;
      for (int i = 0; i < n; ++i) {
        double sum = 0.0;
        for (int j = 1; j < 33; ++j) {
          const double p = std::pow(2.0, j);
          sum += std::fabs(p * z[i] - round_half_up(p * z[i])) / p;
        }
        product *= 1.0 + (static_cast<double>(i) + 1.0) * sum;
      }
      const double nd = static_cast<double>(n);
      return (10.0 / nd / nd * (-1.0 + std::pow(product, 10.0 / std::pow(nd, 1.2))) + f_shift_) + penalty(x, n);
    }
    case 24: {
      const double mu0 = 2.5;
      const double s = 1.0 - 0.5 / (std::sqrt(static_cast<double>(n + 20)) - 4.1);
      const double mu1 = -std::sqrt((mu0 * mu0 - 1.0) / s);
      for (int i = 0; i < n; ++i) t[i] = sign_[static_cast<std::size_t>(i)] < 0.0 ? -(2.0 * x[i]) : 2.0 * x[i];
      Buffer u{};
      for (int i = 0; i < n; ++i) {
        double sum = 0.0;
        for (int j = 0; j < n; ++j) sum += first_[static_cast<std::size_t>(i * n + j)] * (t[j] - mu0);
        u[i] = sum;
      }
      for (int i = 0; i < n; ++i) {
        double sum = 0.0;
        for (int j = 0; j < n; ++j) sum += second_[static_cast<std::size_t>(i * n + j)] * u[j];
        z[i] = sum;
      }
      double near = 0.0, far = 0.0, cosines = 0.0;
      for (int i = 0; i < n; ++i) {
        near += (t[i] - mu0) * (t[i] - mu0);
        far += (t[i] - mu1) * (t[i] - mu1);
        cosines += std::cos(kTwoPi * z[i]);
      }
      return (std::min(near, static_cast<double>(n) + s * far) + 10.0 * (static_cast<double>(n) - cosines) +
              1e4 * penalty(x, n)) +
             f_shift_;
    }
    default:
      return f;
  }
}

}  // namespace compctl
