#pragma once
/// Numbers in the studies' tables and messages.
#include <string>

namespace compctl {

/// "%.3g"-style short number for tables; "-" for NaN.
std::string short_number(double x);
/// A value in a figure's data file: "%.10g" (ten significant digits are more than a plot can show).
std::string data_number(double x);
/// x with `decimals` decimals ("%.*f"); "-" for NaN.
std::string fixed_number(double x, int decimals);
/// Epochs, rewards and their ratios in reports: whole numbers from 100 up, three significant digits below (0.0031,
/// never 0.00); "-" for NaN.
std::string report_number(double x);

}  // namespace compctl
