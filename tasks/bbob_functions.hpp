#pragma once
/// The 24 noiseless functions of COCO's bbob suite (Hansen et al., INRIA RR-6829) with COCO's instance
/// scheme: BbobFunction(f, n, i) is the same problem as COCO's bbob_f<f>_i<i>_d<n>. docs/bbob.md says how.
#include <cstdint>
#include <string>
#include <vector>

namespace compctl {

/// One problem of the bbob suite: function 1..24, dimension 2..44 (COCO's rotations stop at 44), instance >= 1.
class BbobFunction {
 public:
  /// Throws std::invalid_argument for a function, dimension or instance out of range.
  BbobFunction(int function, int dimension, int instance);

  /// f(x), x of size dimension() (unchecked).
  double operator()(const double* x) const;
  double operator()(const std::vector<double>& x) const { return (*this)(x.data()); }

  int function() const { return function_; }
  int dimension() const { return n_; }
  int instance() const { return instance_; }
  /// COCO's best value: f at x_opt (the nominal rounded f_opt except in f20, where they differ in ulps).
  double f_opt() const { return f_opt_; }
  /// COCO's best parameter (f5's lies on the +-5 boundary).
  const std::vector<double>& x_opt() const { return x_opt_; }
  /// COCO's problem id, "bbob_f001_i01_d02".
  std::string id() const;

  /// COCO's function group of function f: 1 separable, 2 moderate, 3 ill-conditioned, 4 multi-modal,
  /// 5 weakly structured.
  static int group_of(int function);
  /// The short name of function f ("sphere", "ellipsoid", ...).
  static const char* name_of(int function);

 private:
  using Matrix = std::vector<double>;  // row-major n x n

  int function_, n_, instance_;
  double f_shift_ = 0.0;  // the nominal f_opt added to the raw value
  double f_opt_ = 0.0;
  std::vector<double> x_opt_;  // COCO's best parameter
  std::vector<double> shift_;  // the x shift of the definition (differs from x_opt_ in f8, f9, f19, f20, f24)
  Matrix first_, second_;      // the linear maps of the definition, in the order they are applied
  std::vector<double> sign_;   // f20, f24: the random +-1 vector
  // f21, f22 (Gallagher): peak heights, per-peak scales, local optima (dimension x peaks, row-major).
  std::vector<double> peak_height_, peak_scale_, peak_position_;
  int peaks_ = 0;
};

/// COCO's legacy generator (bbob2009_unif): n uniforms in (0, 1) from seed.
std::vector<double> bbob_uniform(std::size_t n, long seed);
/// COCO's Box-Muller normals (bbob2009_gauss) from 2n uniforms of seed.
std::vector<double> bbob_gauss(std::size_t n, long seed);

}  // namespace compctl
