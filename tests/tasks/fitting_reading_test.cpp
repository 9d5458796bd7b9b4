#include <compctl/tasks/fitting_reading.hpp>

#include <gtest/gtest.h>

#include <compctl/core/error.hpp>
#include <compctl/tasks/experiments/fitting_experiment.hpp>
#include <string>

namespace compctl {
namespace {

TEST(FittingReading, NamesTheThreeReadingsOfIssue14) {
  const FittingSamples strict = fitting_reading("strict");
  EXPECT_EQ(strict.steps, 100);
  EXPECT_EQ(strict.period, 50);
  const FittingSamples coarse = fitting_reading("coarse");
  EXPECT_EQ(coarse.steps, 20);
  EXPECT_EQ(coarse.period, 10);
  const FittingSamples control_rate = fitting_reading("control-rate");
  EXPECT_EQ(control_rate.steps, 20);
  EXPECT_EQ(control_rate.period, 20);
  ASSERT_EQ(fitting_readings().size(), 3u);
  for (const auto& reading : fitting_readings()) EXPECT_NO_THROW(reading.samples.validate()) << reading.name;
}

TEST(FittingReading, StrictIsTodaysDefault) {
  // The default is not switched yet: result files stay byte-identical until the command flags say otherwise.
  const FittingSamples defaults;
  EXPECT_EQ(reading_name(defaults), "strict");
  const FittingExperiment experiment;
  EXPECT_EQ(reading_name(experiment.samples), "strict");
}

TEST(FittingReading, SamplesNameTheirReadingAndCustomOnesNone) {
  EXPECT_EQ(reading_name(fitting_reading("coarse")), "coarse");
  EXPECT_EQ(reading_name(fitting_reading("control-rate")), "control-rate");
  EXPECT_EQ(reading_name(FittingSamples{.steps = 20, .period = 50}), std::nullopt);
}

TEST(FittingReading, TheSamplesReachTheObjective) {
  // The reading's phases: x_t = t * 2 pi / period, so coarse ends one step short of two periods.
  const FunctionFitting fitting({"B1"}, fitting_reading("coarse"));
  ASSERT_EQ(fitting.phases().size(), 20);
  EXPECT_DOUBLE_EQ(fitting.phases()[10], 2.0 * 3.141592653589793);
}

TEST(FittingReading, AnUnknownNameIsAConfigErrorListingTheKnownOnes) {
  try {
    fitting_reading("fine");
    FAIL() << "no error for an unknown reading";
  } catch (const ConfigError& e) {
    EXPECT_EQ(e.field(), "reading");
    EXPECT_EQ(e.value(), "'fine'");
    EXPECT_EQ(std::string(e.what()), "'reading' = 'fine': unknown; choose one of strict, coarse, control-rate");
  }
}

}  // namespace
}  // namespace compctl
