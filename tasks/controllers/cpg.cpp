#include "cpg.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <stdexcept>
#include <string>

#include <compctl/core/error.hpp>

namespace compctl {
namespace {

void check_table(const char* what, std::span<const double> values, std::size_t n, bool non_negative) {
  if (values.size() != n) {
    std::string message = "Cpg: ";
    message += std::to_string(values.size());
    message += " ";
    message += what;
    message += " for ";
    message += std::to_string(n);
    message += " oscillators";
    throw std::invalid_argument(message);
  }
  for (std::size_t i = 0; i < n; ++i) {
    if (!std::isfinite(values[i]) || (non_negative && values[i] < 0.0)) {
      std::string message = "Cpg: ";
      message += what;
      message += "[";
      message += std::to_string(i);
      message += "] = ";
      message += value_text(values[i]);
      message += non_negative ? " must be finite and >= 0" : " must be finite";
      throw std::invalid_argument(message);
    }
  }
}

}  // namespace

Cpg::Cpg(int oscillators, const CpgSettings& settings) : settings_(settings) {
  settings_.validate();
  if (oscillators < 1 || oscillators > 1000)
    throw ConfigError("cpg.oscillators", std::to_string(oscillators), "must be between 1 and 1000");
  n_ = static_cast<std::size_t>(oscillators);
  // N, the body segments, is one more than the joints.
  phase_bias_ = 2.0 * std::numbers::pi * settings_.body_waves / static_cast<double>(n_ + 1);
  omega_ = 2.0 * std::numbers::pi * settings_.frequency;
  state_.assign(3 * n_, 0.0);
  for (std::size_t i = 0; i < n_; ++i) state_[i] = -static_cast<double>(i) * phase_bias_;
  target_amplitude_.assign(n_, 0.0);
  offset_.assign(n_, 0.0);
  for (auto* k : {&k1_, &k2_, &k3_, &k4_, &stage_}) k->assign(3 * n_, 0.0);
}

void Cpg::set_table(std::span<const double> amplitudes, std::span<const double> offsets) {
  check_table("amplitudes", amplitudes, n_, true);
  check_table("offsets", offsets, n_, false);
  target_amplitude_.assign(amplitudes.begin(), amplitudes.end());
  offset_.assign(offsets.begin(), offsets.end());
}

void Cpg::set_phases(std::span<const double> phases) {
  check_table("phases", phases, n_, false);
  std::copy(phases.begin(), phases.end(), state_.begin());
}

void Cpg::derivative(const double* y, double* dydt) const {
  const double* theta = y;
  const double* r = y + n_;
  const double* dr = y + 2 * n_;
  const double w = settings_.coupling;
  const double a = settings_.amplitude_gain;
  for (std::size_t i = 0; i < n_; ++i) {
    double dtheta = omega_;
    // phi_ij = +phi from the head-side neighbour, -phi from the tail-side one.
    if (i > 0) dtheta += r[i - 1] * w * std::sin(theta[i - 1] - theta[i] - phase_bias_);
    if (i + 1 < n_) dtheta += r[i + 1] * w * std::sin(theta[i + 1] - theta[i] + phase_bias_);
    dydt[i] = dtheta;
    dydt[n_ + i] = dr[i];
    dydt[2 * n_ + i] = a * ((a / 4.0) * (target_amplitude_[i] - r[i]) - dr[i]);
  }
}

void Cpg::advance(double dt) {
  const std::size_t m = 3 * n_;
  double* y = state_.data();
  derivative(y, k1_.data());
  for (std::size_t k = 0; k < m; ++k) stage_[k] = y[k] + 0.5 * dt * k1_[k];
  derivative(stage_.data(), k2_.data());
  for (std::size_t k = 0; k < m; ++k) stage_[k] = y[k] + 0.5 * dt * k2_[k];
  derivative(stage_.data(), k3_.data());
  for (std::size_t k = 0; k < m; ++k) stage_[k] = y[k] + dt * k3_[k];
  derivative(stage_.data(), k4_.data());
  for (std::size_t k = 0; k < m; ++k) y[k] += dt / 6.0 * (k1_[k] + 2.0 * k2_[k] + 2.0 * k3_[k] + k4_[k]);
  time_ += dt;
}

void Cpg::outputs(std::span<double> out) const {
  if (out.size() != n_) throw std::invalid_argument("Cpg::outputs: the output span must hold one value per oscillator");
  for (std::size_t i = 0; i < n_; ++i) out[i] = offset_[i] + state_[n_ + i] * std::cos(state_[i]);
}

std::vector<double> Cpg::outputs() const {
  std::vector<double> out(n_);
  outputs(out);
  return out;
}

}  // namespace compctl
