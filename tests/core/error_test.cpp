#include <compctl/core/error.hpp>

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

namespace compctl {
namespace {

TEST(ValueText, ReadsBackAsExactlyTheValueGiven) {
  // 0.1 + 0.2 differs from 0.3 in the 17th digit: an error about a bound of 0.3 must not show it as 0.3.
  for (const double v : {0.1 + 0.2, 1.0 / 3.0, 1e-300, -2.5e17, std::nextafter(1.0, 2.0)})
    EXPECT_EQ(std::stod(value_text(v)), v) << value_text(v);
  EXPECT_NE(value_text(0.1 + 0.2), value_text(0.3));
  EXPECT_EQ(value_text(2.0), "2");
  EXPECT_EQ(value_text(std::numeric_limits<double>::infinity()), "inf");
  EXPECT_EQ(value_text(std::nan("")), "nan");
}

TEST(ConfigError, NamesTheFieldAndTheValue) {
  const ConfigError e("cpg.frequency", value_text(-1.5), "must be finite and >= 0");
  EXPECT_STREQ(e.what(), "'cpg.frequency' = -1.5: must be finite and >= 0");
  EXPECT_EQ(e.field(), "cpg.frequency");
  EXPECT_EQ(e.value(), "-1.5");
}

}  // namespace
}  // namespace compctl
