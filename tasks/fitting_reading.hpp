#pragma once
/// Named readings of experiment 1's sampling: the paper leaves open how many samples its error sums over, and
/// the answer decides whether its RBM-ES reaches the 0.9 threshold (issue 14; docs in design/function-fitting).
#include <optional>
#include <string>
#include <vector>

#include "fitting_objective.hpp"

namespace compctl {

/// A reading: its name, the samples it stands for and what it means in words.
struct FittingReading {
  std::string name;        ///< "coarse"
  FittingSamples samples;  ///< {20 steps, period 10}
  std::string meaning;     ///< "20 samples over two periods of 10"
};

/// strict (100 samples over two periods of 50: FittingSamples' default), coarse (20 samples over two periods
/// of 10), control-rate (20 samples over one period: experiment 2's 50 ms control rate on a 1 Hz rhythm).
const std::vector<FittingReading>& fitting_readings();
/// The samples of the named reading. Throws ConfigError (field, the name, the known readings).
FittingSamples fitting_reading(const std::string& name, const std::string& field = "reading");
/// The name of the reading whose samples these are; none for custom samples.
std::optional<std::string> reading_name(const FittingSamples& samples);

}  // namespace compctl
