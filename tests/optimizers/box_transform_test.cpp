#include <gtest/gtest.h>

#include <cmath>
#include <compctl/core/rng.hpp>
#include <compctl/optimizers/detail/box_transform.hpp>
#include <limits>

namespace compctl {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(BoxTransform, MapsEverythingIntoTheBox) {
  const Eigen::Vector3d lower(-1.0, 0.0, -kInf), upper(1.0, kInf, 5.0);
  const BoxTransform t(lower, upper);
  ASSERT_TRUE(t.active());
  Rng rng(3);
  for (int k = 0; k < 20000; ++k) {
    // From the interior to far beyond the period of the two-sided coordinate.
    const double scale = std::pow(10.0, rng.uniform(-2.0, 6.0));
    const Eigen::Vector3d x(scale * rng.normal(), scale * rng.normal(), scale * rng.normal());
    const Eigen::VectorXd y = t.to_box(x);
    for (int i = 0; i < 3; ++i) {
      EXPECT_GE(y[i], lower[i]) << "x = " << x.transpose();
      EXPECT_LE(y[i], upper[i]) << "x = " << x.transpose();
    }
  }
}

TEST(BoxTransform, IsTheIdentityInsideAndInvertible) {
  const Eigen::Vector2d lower(-1.0, -10.0), upper(1.0, 10.0);
  const BoxTransform t(lower, upper);
  // pycma's margins: min(width / 2, max(1, |bound|) / 20): 0.05 and 0.5 here.
  EXPECT_EQ(t.to_box(Eigen::Vector2d(0.9, -9.4)), Eigen::VectorXd(Eigen::Vector2d(0.9, -9.4)));
  Rng rng(5);
  for (int k = 0; k < 1000; ++k) {
    const Eigen::Vector2d y(rng.uniform(-1.0, 1.0), rng.uniform(-10.0, 10.0));
    const Eigen::VectorXd back = t.to_box(t.from_box(y));
    EXPECT_NEAR(back[0], y[0], 1e-12);
    EXPECT_NEAR(back[1], y[1], 1e-12);
  }
  // The bounds themselves are the images of the vertices of the quadratic parts.
  EXPECT_EQ(t.to_box(Eigen::Vector2d(-1.05, 10.5)), Eigen::VectorXd(Eigen::Vector2d(-1.0, 10.0)));
}

TEST(BoxTransform, IsContinuousAcrossThePieces) {
  const BoxTransform t(Eigen::VectorXd::Constant(1, 0.0), Eigen::VectorXd::Constant(1, 1.0));
  double previous = t.to_box(Eigen::VectorXd::Constant(1, -3.0))[0];
  for (double x = -3.0; x < 4.0; x += 1e-4) {
    const double y = t.to_box(Eigen::VectorXd::Constant(1, x))[0];
    // Lipschitz constant 1: the map is the identity or a parabola of slope at most 1.
    EXPECT_LE(std::abs(y - previous), 1e-4 + 1e-12) << "x = " << x;
    previous = y;
  }
}

TEST(BoxTransform, UnboundedSpaceIsLeftAlone) {
  const BoxTransform t(Eigen::VectorXd::Constant(2, -kInf), Eigen::VectorXd::Constant(2, kInf));
  EXPECT_FALSE(t.active());
  const Eigen::Vector2d x(1e300, -7.0);
  EXPECT_EQ(t.to_box(x), Eigen::VectorXd(x));
  EXPECT_EQ(t.from_box(x), Eigen::VectorXd(x));
}

}  // namespace
}  // namespace compctl
