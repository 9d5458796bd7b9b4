#pragma once
/// Cpg: the snake's central pattern generator (after Ijspeert and Crespi), a chain of coupled phase oscillators,
/// one per joint, integrated by RK4. Equations and the choice of RK4: docs/snake.md.
#include <cstddef>
#include <span>
#include <vector>

namespace compctl {

/// The constants of the oscillator chain; the paper's values by default.
struct CpgSettings {
  double frequency = 1.0;        ///< v_i, Hz, the same for all oscillators
  double coupling = 20.0;        ///< w_ij between neighbours, both directions
  double amplitude_gain = 20.0;  ///< a_i: r converges to R critically damped, time constant 2 / a = 0.1 s
  double body_waves = 1.0;       ///< phi = 2 pi body_waves / N; 1 gives the paper's 2 pi / N

  /// Throws ConfigError naming the bad field ("cpg.coupling") and its value.
  void validate() const;
};

/// The oscillator chain and its state; advance() integrates it. A value type (copyable), no shared state.
class Cpg {
 public:
  /// A chain of oscillators (one per joint) at the travelling wave's phases theta_i = -i phi, with r = 0,
  /// dr/dt = 0 and R = X = 0. Throws ConfigError for bad settings or oscillators < 1.
  Cpg(int oscillators, const CpgSettings& settings);

  /// Oscillators (= joints).
  int size() const { return static_cast<int>(n_); }
  /// The settings it was built with.
  const CpgSettings& settings() const { return settings_; }
  /// phi, the phase bias between neighbours (rad).
  double phase_bias() const { return phase_bias_; }

  /// The table the oscillators converge to: attractor amplitudes R (rad, >= 0) and offsets X (rad), head
  /// first. Throws std::invalid_argument when a size differs from size() or a value is not finite, or an
  /// amplitude is negative.
  void set_table(std::span<const double> amplitudes, std::span<const double> offsets);
  /// Puts the oscillators at the given phases (rad, head first), e.g. to start away from the wave. Throws
  /// std::invalid_argument when the size differs from size() or a phase is not finite.
  void set_phases(std::span<const double> phases);
  /// Integrates the oscillators over dt seconds (one RK4 step). dt must be > 0 (unchecked in this hot path).
  void advance(double dt);

  /// x_i = X_i + r_i cos(theta_i), head first, written into out (size() values; throws
  /// std::invalid_argument otherwise).
  void outputs(std::span<double> out) const;
  std::vector<double> outputs() const;

  /// theta_i (rad, unwrapped: it grows by 2 pi v per second).
  std::span<const double> phases() const { return {state_.data(), n_}; }
  /// r_i (rad).
  std::span<const double> amplitudes() const { return {state_.data() + n_, n_}; }
  /// dr_i/dt (rad/s).
  std::span<const double> amplitude_rates() const { return {state_.data() + 2 * n_, n_}; }
  /// Seconds integrated since construction.
  double time() const { return time_; }

 private:
  // dy/dt at y, y = (theta, r, dr/dt), each block n_ long.
  void derivative(const double* y, double* dydt) const;

  CpgSettings settings_;
  std::size_t n_;
  double phase_bias_;
  double omega_;
  std::vector<double> state_;
  std::vector<double> target_amplitude_, offset_;
  std::vector<double> k1_, k2_, k3_, k4_, stage_;  // reused to keep advance() free of allocations
  double time_ = 0.0;
};

}  // namespace compctl
